# ins_baseline: the SNARF-style per-frame baseline (public header ins_baseline.h; see
# README.md here).
add_library(ins_baseline STATIC canonical.c frame.c texture.c source.c folder.c)
target_include_directories(ins_baseline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ins_baseline PUBLIC ins ins_io ins_mesher PRIVATE ins_atlas ins_draw m)
set_target_properties(ins_baseline PROPERTIES POSITION_INDEPENDENT_CODE ON)
