# Malformed inputs for every reader of outside data, made at test time from valid files
# (make_bad_inputs.py), each run through the ins command line (run_bad_inputs.py): exit 2,
# one line on stderr naming the problem, no crash (the suite runs under ASan+UBSan in CI
# too), and no output created or changed.
add_executable(make_checkpoint make_checkpoint.c)
target_link_libraries(make_checkpoint PRIVATE ins)
add_test(NAME bad_input
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/run_bad_inputs.py
                 $<TARGET_FILE:ins_cli> $<TARGET_FILE:make_checkpoint>
                 ${PROJECT_SOURCE_DIR}/tests/train/make_toy_dataset.py)
set_tests_properties(bad_input PROPERTIES TIMEOUT 600)

# The inputs the fuzzers found (tests/bad-input/fuzz/), read by the readers they broke.
ins_add_check_test(test_fuzz_regressions SOURCES test_fuzz_regressions.c LIBS ins_io)
target_compile_definitions(test_fuzz_regressions PRIVATE INS_BAD_INPUT_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
