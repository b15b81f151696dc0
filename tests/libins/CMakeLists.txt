# libins suites. Gradient checks link the double-precision build (ins64).
ins_add_check_test(test_layer_grads SOURCES test_layer_grads.c LIBS ins64)
ins_add_check_test(test_query_grads SOURCES test_query_grads.c LIBS ins64)
ins_add_check_test(test_pin SOURCES test_pin.c LIBS ins)
ins_add_check_test(test_roots SOURCES test_roots.c LIBS ins)
ins_add_check_test(test_distinct_roots SOURCES test_distinct_roots.c LIBS ins)
ins_add_check_test(test_checkpoint SOURCES test_checkpoint.c LIBS ins)
ins_add_check_test(test_training SOURCES test_training.c LIBS ins)
ins_add_check_test(test_skin_joints SOURCES test_skin_joints.c LIBS ins)
ins_add_check_test(test_profile SOURCES test_profile.c LIBS ins)

# The command line's model-info contract (CLI.md) and the paper preset's sizes (Table 1).
add_test(NAME cli_model_info
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_model_info.sh $<TARGET_FILE:ins_cli>)
ins_add_check_test(test_frame SOURCES test_frame.c LIBS ins)
ins_add_check_test(test_kernels SOURCES test_kernels.c LIBS ins)
ins_add_check_test(test_small_gemm SOURCES test_small_gemm.c LIBS ins)
