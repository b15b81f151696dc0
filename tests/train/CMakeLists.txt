ins_add_check_test(test_train SOURCES test_train.c LIBS ins_train)
# The command line: a toy dataset, outputs, refusals, SIGKILL and resume.
add_test(NAME cli_train COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_train_cli.sh $<TARGET_FILE:ins_cli>)
set_tests_properties(cli_train PROPERTIES SKIP_RETURN_CODE 77)
# Learning without skin weights on the limb (the bootstrap, skin agreement, unseen IoU, snarf).
add_test(NAME learning_limb COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_learning.sh $<TARGET_FILE:ins_cli>)
# Units: centimetres train as metres do.
add_test(NAME train_units COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_units.sh $<TARGET_FILE:ins_cli>)
# Open meshes: a dataset missing faces trains with one warning; a glTF character with a few
# triangles missing synthesises and trains with one, half of it missing is refused.
add_test(NAME open_meshes_dataset COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_open_meshes.sh $<TARGET_FILE:ins_cli> dataset)
add_test(NAME open_meshes_gltf COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_open_meshes.sh $<TARGET_FILE:ins_cli> gltf
         ${INS_SHARED_DATA_DIR}/CesiumMan.glb)
set_tests_properties(open_meshes_gltf PROPERTIES SKIP_RETURN_CODE 77)
# ins demo --until / --resume: a stopped demo goes on to the same model bytes.
add_test(NAME demo_resume COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_demo_resume.sh $<TARGET_FILE:ins_cli>)
# Skinning joints: a weightless leaf joint left out of the learned skinning (by name and
# by auto), model-info, eval and rig-glb on that model, user errors, resume.
add_test(NAME cli_skin_joints COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_skin_joints.sh $<TARGET_FILE:ins_cli>)
