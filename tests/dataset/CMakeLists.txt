# ins dataset from the command line (check_dataset.sh): round trips through exported meshes
# and motions, bad inputs, and the worked example of docs/DATASET.md; the glTF-motion run
# needs ../shared/data/CesiumMan.glb and skips without it.
add_test(NAME cli_dataset
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_dataset.sh $<TARGET_FILE:ins_cli> ${PROJECT_SOURCE_DIR}/docs/DATASET.md)
set_tests_properties(cli_dataset PROPERTIES TIMEOUT 600)
add_test(NAME cli_dataset_gltf
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_dataset.sh $<TARGET_FILE:ins_cli> ${PROJECT_SOURCE_DIR}/docs/DATASET.md
                 gltf ${INS_SHARED_DATA_DIR}/CesiumMan.glb)
set_tests_properties(cli_dataset_gltf PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
# glTF frames whose nodes carry a 0.01 scale and a Z-up turn give the PLY frames' dataset.
add_test(NAME cli_dataset_gltf_nodes
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_dataset.sh $<TARGET_FILE:ins_cli> ${PROJECT_SOURCE_DIR}/docs/DATASET.md nodes)
set_tests_properties(cli_dataset_gltf_nodes PROPERTIES TIMEOUT 600)
