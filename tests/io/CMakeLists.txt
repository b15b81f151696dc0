# One Check suite per io/ module.
ins_add_check_test(test_io_atomic SOURCES test_atomic.c LIBS ins_io)
ins_add_check_test(test_io_mesh SOURCES test_mesh.c LIBS ins_io)
ins_add_check_test(test_io_exr SOURCES test_exr.c LIBS ins_io ins::openexr)
ins_add_check_test(test_io_png SOURCES test_png.c LIBS ins_io)
ins_add_check_test(test_io_jpeg SOURCES test_jpeg.c LIBS ins_io)
ins_add_check_test(test_io_mesh_clean SOURCES test_mesh_clean.c LIBS ins_io ins_mesher m)
ins_add_check_test(test_io_draco SOURCES test_draco.c LIBS ins_io)
ins_add_check_test(test_io_gltf SOURCES test_gltf.c LIBS ins_io)
ins_add_check_test(test_io_skeleton SOURCES test_skeleton.c LIBS ins_io m)
# The CMU clip comes from Debian's assimp-testmodels (scripts/install-deps.sh); the
# test skips when it is absent.
set(INS_BVH_DIR "/usr/share/assimp/models/BVH" CACHE PATH "Directory of test BVH clips (may be absent)")
ins_add_check_test(test_io_bvh SOURCES test_bvh.c LIBS ins_io m)
set_property(TEST test_io_bvh APPEND PROPERTY ENVIRONMENT "INS_BVH_DIR=${INS_BVH_DIR}")
ins_add_check_test(test_io_gltf_skin SOURCES test_gltf_skin.c LIBS ins_io m)
# glTF writers: read back with TinyGLTF and libdraco (ins::gltf before ins::draco, as in
# io/), and the Khronos validator over one file of each kind (tools/validator, installed
# by scripts/install-deps.sh; the test fails when it is missing).
ins_add_check_test(test_io_gltf_write
  SOURCES test_gltf_write.c gltf_write_fixture.c gltf_write_readback.cpp
  LIBS ins_io ins::gltf ins::draco ins::jansson m)
# The skinned rig writer (rig-glb) read back through the skinned-character reader.
ins_add_check_test(test_io_gltf_rig_write SOURCES test_gltf_rig_write.c LIBS ins_io m)
add_executable(gltf_write_samples gltf_write_samples.c gltf_write_fixture.c)
target_link_libraries(gltf_write_samples PRIVATE ins_io m)
add_test(NAME check_gltf_validator
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_gltf_validator.sh
          $<TARGET_FILE:gltf_write_samples> ${PROJECT_SOURCE_DIR}/tools/validator)
# ins render draws a skinned character standing, with its JPEG texture (CesiumMan).
add_test(NAME render_character
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_render_character.sh $<TARGET_FILE:ins_cli>
          $<TARGET_FILE:png_colours> ${INS_SHARED_DATA_DIR}/CesiumMan.glb)
set_tests_properties(render_character PROPERTIES SKIP_RETURN_CODE 77)
# The static mesh reader in scene space: small .gltf files written by hand (node
# hierarchies, matrices, a mirror, instances, a skin) and the project's own glb.
ins_add_check_test(test_io_gltf_mesh_scene SOURCES test_gltf_mesh_scene.c LIBS ins_io ins::jansson m)
