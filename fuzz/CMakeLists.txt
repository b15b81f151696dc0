# libFuzzer harnesses, one per reader of outside data (docs/RELIABILITY.md). Built only
# when configured with clang and -DINS_FUZZ=ON (bench/fuzz.sh does it in build-fuzz):
#   CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -DINS_FUZZ=ON -DINS_SANITIZE=ON
# Needs Debian's libclang-rt-14-dev (libFuzzer) and libomp-14-dev (OpenMP for clang).
option(INS_FUZZ "Build the libFuzzer harnesses in fuzz/ (clang only)" OFF)
if(NOT INS_FUZZ)
  return()
endif()
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang" OR NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "INS_FUZZ=ON needs clang (CC=clang-14 CXX=clang++-14): libFuzzer is clang's")
endif()
if(NOT INS_SANITIZE)
  message(WARNING "INS_FUZZ without INS_SANITIZE: the fuzzers find crashes, not memory errors")
endif()

# Coverage feedback for the code under test: the readers' libraries are instrumented, the
# third-party libraries (Debian's builds) are not.
foreach(lib IN ITEMS ins ins_io ins_train ins_sample)
  target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
endforeach()

add_library(ins_fuzz_common STATIC fuzz_common.c)
target_include_directories(ins_fuzz_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# ins_add_fuzzer(NAME LIBS...): fuzz/NAME.c linked with libFuzzer's main.
function(ins_add_fuzzer name)
  add_executable(${name} ${name}.c)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ins_fuzz_common ${ARGN})
  # ins_io holds C++ (the OpenMesh, Draco and TinyGLTF shims): link as C++.
  set_target_properties(${name} PROPERTIES LINKER_LANGUAGE CXX
                                           RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

ins_add_fuzzer(fuzz_bvh ins_io)
ins_add_fuzzer(fuzz_safetensors ins)
ins_add_fuzzer(fuzz_dataset ins_train)
ins_add_fuzzer(fuzz_gltf ins_io)
ins_add_fuzzer(fuzz_mesh ins_io)
ins_add_fuzzer(fuzz_png ins_io)
ins_add_fuzzer(fuzz_jpeg ins_io)
ins_add_fuzzer(fuzz_exr ins_io)

# The seed corpus generator (an ordinary program).
add_executable(make_corpus make_corpus.c)
target_link_libraries(make_corpus PRIVATE ins_fuzz_common ins ins_io m)
set_target_properties(make_corpus PROPERTIES LINKER_LANGUAGE CXX
                                             RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_custom_target(ins_fuzzers DEPENDS fuzz_bvh fuzz_safetensors fuzz_dataset fuzz_gltf fuzz_mesh
                                      fuzz_png fuzz_jpeg fuzz_exr make_corpus)
