# The fixture (a tiny model on the built-in character's skeleton and a textured canonical
# mesh) is shared with tests/export.
add_library(ins_export_fixture STATIC export_fixture.c)
target_include_directories(ins_export_fixture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ins_export_fixture PUBLIC ins ins_io PRIVATE ins_synth m)

# exr_rgba.cpp reads the vertex-animation textures through OpenEXR's C++ RGBA interface
# (OpenEXR::OpenEXR, from the same libopenexr-dev as the C API io/ uses).
ins_add_check_test(test_texprop SOURCES test_texprop.c exr_rgba.cpp
                   LIBS ins_texprop ins_export_fixture ins_io OpenEXR::OpenEXR ins::jansson)

# rig-glb: the skinned rig read back through io/gltf_skin.cpp and compared to the repose.
ins_add_check_test(test_rig SOURCES test_rig.c LIBS ins_texprop ins_export_fixture ins_io)
