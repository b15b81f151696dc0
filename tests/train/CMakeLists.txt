ins_add_check_test(test_train SOURCES test_train.c LIBS ins_train)
# The command line: a toy dataset, outputs, refusals, SIGKILL and resume.
add_test(NAME cli_train COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_train_cli.sh $<TARGET_FILE:ins_cli>)
# Learning without skin weights on the limb (the bootstrap, skin agreement, unseen IoU, snarf).
add_test(NAME learning_limb COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_learning.sh $<TARGET_FILE:ins_cli>)
# Units: centimetres train as metres do.
add_test(NAME train_units COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_units.sh $<TARGET_FILE:ins_cli>)
