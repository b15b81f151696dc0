cmake_minimum_required(VERSION 3.25)
project(ins VERSION 0.1.0 LANGUAGES C CXX)

# C11 everywhere; C++17 only in the io/ shims over C++ libraries.
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# Strict -std=c11 hides POSIX; ask for POSIX.1-2008 + XSI (fsync, mkdtemp, M_PI) by name.
add_compile_definitions($<$<COMPILE_LANGUAGE:C>:_XOPEN_SOURCE=700>)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Release is -O2 -g, without -DNDEBUG: contract checks stay on, and crashes have symbols.
set(CMAKE_C_FLAGS_RELEASE "-O2 -g")
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -g")
add_compile_options(-Wall -Wextra)

option(INS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(INS_SANITIZE)
  set(ins_sanitize_flags -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)
  add_compile_options(${ins_sanitize_flags})
  add_link_options(${ins_sanitize_flags})
endif()

# Every third-party library, found once, as ins::<name> targets (see the file).
include(cmake/ins_dependencies.cmake)

# MPI is optional: with it `ins train`, `export`, `snarf-extract` and `compare` run on several
# processes under mpirun/srun (dist/, docs/SCALING.md); without it everything else works.
option(INS_MPI "Use MPI for multi-process training and export when it is found" ON)
if(INS_MPI)
  find_package(MPI COMPONENTS C)
endif()
if(INS_MPI AND MPI_C_FOUND)
  message(STATUS "MPI: found (MPI ${MPI_C_VERSION}); multi-process train, export, snarf-extract and compare built in")
else()
  message(STATUS "MPI: not found or off (apt-get install libopenmpi-dev openmpi-bin); one process only")
endif()

enable_testing()

# Each part of the tree is added once it has its own CMakeLists.txt.
foreach(dir IN ITEMS util libins dist sample io mesher train synth draw atlas texprop baseline metrics cli tests bench examples fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
