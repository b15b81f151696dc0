# Examples: three short programs on the public headers, in the order a user meets them.
# ctest runs them as one chain on files in this build folder: train a tiny model, extract
# its canonical mesh, repose that mesh into a glb sequence.
add_executable(example_train_tiny train_tiny.c)
target_link_libraries(example_train_tiny PRIVATE ins m)

add_executable(example_extract_mesh extract_mesh.c)
target_link_libraries(example_extract_mesh PRIVATE ins ins_mesher ins_io m)

add_executable(example_repose_glb repose_glb.c)
target_link_libraries(example_repose_glb PRIVATE ins ins_texprop ins_io m)

set(ins_example_dir ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME example_train_tiny
         COMMAND example_train_tiny tiny.safetensors
         WORKING_DIRECTORY ${ins_example_dir})
add_test(NAME example_extract_mesh
         COMMAND example_extract_mesh tiny.safetensors canonical.ply
         WORKING_DIRECTORY ${ins_example_dir})
add_test(NAME example_repose_glb
         COMMAND example_repose_glb tiny.safetensors canonical.ply frames
         WORKING_DIRECTORY ${ins_example_dir})
# Each test needs the files of the ones before it; `ctest -R example_repose_glb` runs the
# whole chain.
set_tests_properties(example_train_tiny PROPERTIES FIXTURES_SETUP ins_example_model)
set_tests_properties(example_extract_mesh PROPERTIES
  FIXTURES_REQUIRED ins_example_model FIXTURES_SETUP ins_example_mesh)
set_tests_properties(example_repose_glb PROPERTIES
  FIXTURES_REQUIRED "ins_example_model;ins_example_mesh")
# One thread each: the results do not depend on it, and the chain stays light beside
# other work.
set_tests_properties(example_train_tiny example_extract_mesh example_repose_glb PROPERTIES
  ENVIRONMENT "OMP_NUM_THREADS=1;OPENBLAS_NUM_THREADS=1" TIMEOUT 300)
