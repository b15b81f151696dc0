# ins_sample: training points and occupancy labels per frame (SPEC 4), IoU (SPEC 5), and
# the per-frame sample cache. Public header ins_sample.h. Links ins_io only for its
# atomic file writes.
add_library(ins_sample STATIC
  status.c
  mesh_check.c
  bvh.c
  winding.c
  poisson.c
  frame.c
  cache.c
)
target_include_directories(ins_sample PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ins_sample PUBLIC ins::openmp m PRIVATE ins_io ins_util)
set_target_properties(ins_sample PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_library(ins::sample ALIAS ins_sample)
