# ins_draw: text, rectangles, a software rasteriser, bar and line charts into 8-bit images
# (public header ins_draw.h; see README.md here).
add_library(ins_draw STATIC font.c raster.c charts.c plot.c)
target_include_directories(ins_draw PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ins_draw PUBLIC ins_io m)
set_target_properties(ins_draw PROPERTIES POSITION_INDEPENDENT_CODE ON)
