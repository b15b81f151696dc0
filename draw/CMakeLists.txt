# ins_draw: labels (cairo + fontconfig), a bitmap font for textures, rectangles, a software
# rasteriser, bar and line charts into 8-bit images (public header ins_draw.h; README.md).
add_library(ins_draw STATIC font.c canvas.c label.c raster.c ticks.c charts.c plot.c)
target_include_directories(ins_draw PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ins_draw PUBLIC ins_io m PRIVATE ins::cairo)
set_target_properties(ins_draw PROPERTIES POSITION_INDEPENDENT_CODE ON)
