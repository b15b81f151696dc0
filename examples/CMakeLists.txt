# Examples: short programs on the public headers, in the order a user meets them. ctest
# runs them as one chain on files in this build folder.
add_executable(example_train_tiny train_tiny.c)
target_link_libraries(example_train_tiny PRIVATE ins m)

set(ins_example_dir ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME example_train_tiny
         COMMAND example_train_tiny tiny.safetensors
         WORKING_DIRECTORY ${ins_example_dir})
set_tests_properties(example_train_tiny PROPERTIES FIXTURES_SETUP ins_example_model)
# One thread each: the results do not depend on it, and the chain stays light beside
# other work.
set_tests_properties(example_train_tiny PROPERTIES
  ENVIRONMENT "OMP_NUM_THREADS=1;OPENBLAS_NUM_THREADS=1" TIMEOUT 300)
