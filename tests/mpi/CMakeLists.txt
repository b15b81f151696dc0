# Several MPI ranks against one process (docs/SCALING.md); each test skips (77) without
# mpirun or when ins is built without MPI.
set(toy ${PROJECT_SOURCE_DIR}/tests/train/make_toy_dataset.py)
add_test(NAME mpi_train COMMAND /bin/bash ${CMAKE_CURRENT_SOURCE_DIR}/check_mpi_train.sh $<TARGET_FILE:ins_cli> ${toy})
add_test(NAME mpi_export COMMAND /bin/bash ${CMAKE_CURRENT_SOURCE_DIR}/check_mpi_export.sh $<TARGET_FILE:ins_cli>
                                 $<TARGET_FILE:make_export_fixture> ${toy})
add_test(NAME mpi_compare COMMAND /bin/bash ${CMAKE_CURRENT_SOURCE_DIR}/check_mpi_compare.sh $<TARGET_FILE:ins_cli> ${toy})
add_test(NAME mpi_faults COMMAND /bin/bash ${CMAKE_CURRENT_SOURCE_DIR}/check_mpi_faults.sh $<TARGET_FILE:ins_cli> ${toy})
set_tests_properties(mpi_train mpi_export mpi_compare mpi_faults PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS mpi)
# the gathers behind them, in one process with a stand-in exchange (no mpirun needed)
ins_add_check_test(test_dist_gather SOURCES test_dist_gather.c LIBS ins_dist_gather ins)
