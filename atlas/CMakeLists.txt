# ins_atlas: UV atlases, texture bakes and closest-point queries (ins_atlas.h; README.md).
add_library(ins_atlas STATIC
  surface.c
  charts.c
  lscm.c
  pack.c
  atlas.c
  bake.c
  bake_checker.c
  bake_transfer.c
)
target_include_directories(ins_atlas PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ins_atlas PUBLIC ins ins_io PRIVATE ins_draw ins_util ins::openmp m)
set_target_properties(ins_atlas PROPERTIES POSITION_INDEPENDENT_CODE ON)
