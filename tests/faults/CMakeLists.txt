# Faults: numerical (hard poses, non-finite gradients and inputs, roots that do not
# converge), process/disk faults of training (SIGKILL at random moments, a full disk) and
# of export (SIGKILL at random moments, every format).
ins_add_check_test(test_faults_numeric SOURCES test_numeric.c LIBS ins)
target_include_directories(test_faults_numeric PRIVATE ${PROJECT_SOURCE_DIR}/tests/libins)
add_test(NAME faults_train
         COMMAND /bin/bash ${CMAKE_CURRENT_SOURCE_DIR}/check_train_faults.sh $<TARGET_FILE:ins_cli>
                 ${PROJECT_SOURCE_DIR}/tests/train/make_toy_dataset.py)
set_tests_properties(faults_train PROPERTIES TIMEOUT 900)
add_test(NAME faults_export
         COMMAND /bin/bash ${CMAKE_CURRENT_SOURCE_DIR}/check_export_faults.sh $<TARGET_FILE:ins_cli>
                 $<TARGET_FILE:make_export_fixture>)
set_tests_properties(faults_export PROPERTIES TIMEOUT 900)
