# ins_synth: synthetic datasets from a procedural or glTF character (see README.md here).
add_library(ins_synth STATIC character.c cloth.c dataset_write.c dataset_from_meshes.c gltf_character.c limb.c motion.c skin.c
            texture.c)
target_include_directories(ins_synth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ins_synth PUBLIC ins ins_io ins_sample PRIVATE ins_mesher ins_draw ins::jansson m)
