# Examples: short programs on the public headers, in the order a user meets them. ctest
# runs them as one chain on files in this build folder: train a tiny model, then extract
# its canonical mesh.
add_executable(example_train_tiny train_tiny.c)
target_link_libraries(example_train_tiny PRIVATE ins m)

add_executable(example_extract_mesh extract_mesh.c)
target_link_libraries(example_extract_mesh PRIVATE ins ins_mesher ins_io m)

set(ins_example_dir ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME example_train_tiny
         COMMAND example_train_tiny tiny.safetensors
         WORKING_DIRECTORY ${ins_example_dir})
add_test(NAME example_extract_mesh
         COMMAND example_extract_mesh tiny.safetensors canonical.ply
         WORKING_DIRECTORY ${ins_example_dir})
# Each test needs the files of the one before it: `ctest -R example_extract_mesh` runs
# the training first.
set_tests_properties(example_train_tiny PROPERTIES FIXTURES_SETUP ins_example_model)
set_tests_properties(example_extract_mesh PROPERTIES
  FIXTURES_REQUIRED ins_example_model FIXTURES_SETUP ins_example_mesh)
# One thread each: the results do not depend on it, and the chain stays light beside
# other work.
set_tests_properties(example_train_tiny example_extract_mesh PROPERTIES
  ENVIRONMENT "OMP_NUM_THREADS=1;OPENBLAS_NUM_THREADS=1" TIMEOUT 300)
