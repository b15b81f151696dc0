# Small header-only helpers shared by parts that do not otherwise depend on one another.
add_library(ins_util INTERFACE)
target_include_directories(ins_util INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
