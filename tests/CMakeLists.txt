# Unit tests: Check suites, one executable and one ctest test each.

# Real third-party data lives beside the project, not in it (../shared/data); tests
# that need it read INS_SHARED_DATA and skip when the file is absent.
get_filename_component(INS_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
set(INS_SHARED_DATA_DIR "${INS_SHARED_DATA_DIR}" CACHE PATH "Shared test data (may be absent)")

# Check forks each test case and kills it after CK_DEFAULT_TIMEOUT seconds (4 by
# default); give slow cases room, more under the sanitizers.
set(ins_check_timeout 60)
if(INS_SANITIZE)
  set(ins_check_timeout 240)
endif()

add_library(ins_test_common STATIC common/ins_test.c)
target_include_directories(ins_test_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(ins_test_common PUBLIC ins::check m)

# ins_add_check_test(NAME SOURCES file.c... [LIBS target...])
# Builds NAME from SOURCES with Check and tests/common, links LIBS, and registers
# it with ctest (run from the build directory, INS_SHARED_DATA set).
function(ins_add_check_test name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "SOURCES;LIBS")
  if(NOT arg_SOURCES)
    message(FATAL_ERROR "ins_add_check_test(${name}): no SOURCES")
  endif()
  add_executable(${name} ${arg_SOURCES})
  target_link_libraries(${name} PRIVATE ${arg_LIBS} ins_test_common)
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "INS_SHARED_DATA=${INS_SHARED_DATA_DIR};CK_DEFAULT_TIMEOUT=${ins_check_timeout}"
    TIMEOUT 1200 SKIP_RETURN_CODE 77)
endfunction()

foreach(dir IN ITEMS io libins mesher train sample synth dataset reference draw curves atlas texprop export baseline metrics bad-input faults mpi)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
