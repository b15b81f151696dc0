# The CMU clip that the procedural character's skeleton is modelled on (Debian package
# assimp-testmodels); tests that need it skip when it is absent.
set(INS_TEST_CMU_BVH "/usr/share/assimp/models/BVH/01_01.bvh" CACHE FILEPATH
    "CMU motion-capture clip 01_01.bvh for the synth tests (may be absent)")

ins_add_check_test(test_synth SOURCES test_synth.c LIBS ins_synth ins_train ins_mesher ins_io)
target_compile_definitions(test_synth PRIVATE INS_TEST_CMU_BVH="${INS_TEST_CMU_BVH}")

add_test(NAME cli_synth
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_synth.sh $<TARGET_FILE:ins_cli> ${INS_TEST_CMU_BVH})
