# ins_mesher: marching cubes (public header ins_mesher.h; see README.md here).
add_library(ins_mesher STATIC mc_extract.c mc_extract_dense.c mc_field.c mc_mesh_ops.c mc_status.c)
target_include_directories(ins_mesher PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ins_mesher PUBLIC ins::openmp m PRIVATE ins_util)
set_target_properties(ins_mesher PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The case table (mc_tables.h, committed) is derived by mc_gen_tables from the cube alone;
# tests/mesher checks that the committed file is what the generator prints, and
#   cmake --build build --target mc_tables_regen
# rewrites it after a change to the generator.
add_executable(mc_gen_tables mc_gen_tables.c)
target_include_directories(mc_gen_tables PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mc_gen_tables PRIVATE m)
add_custom_target(mc_tables_regen
  COMMAND mc_gen_tables --write ${CMAKE_CURRENT_SOURCE_DIR}/mc_tables.h
  COMMENT "Regenerating mesher/mc_tables.h"
  VERBATIM)
