# One Check suite per atlas/ module.
ins_add_check_test(test_atlas_surface SOURCES test_surface.c LIBS ins_atlas m)
add_library(atlas_test_shapes STATIC atlas_test_shapes.c)
target_include_directories(atlas_test_shapes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(atlas_test_shapes PUBLIC ins_io ins_mesher ins_test_common m)
ins_add_check_test(test_atlas SOURCES test_atlas.c LIBS ins_atlas atlas_test_shapes m)
ins_add_check_test(test_atlas_bake SOURCES test_bake.c LIBS ins_atlas atlas_test_shapes m)
