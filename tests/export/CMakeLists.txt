# ins export from the command line (check_export.sh) and its browser viewer (check_viewer.sh).
add_executable(make_export_fixture make_export_fixture.c)
target_link_libraries(make_export_fixture PRIVATE ins_export_fixture ins_io m)
add_test(NAME cli_export COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_export.sh $<TARGET_FILE:ins_cli>
                                 $<TARGET_FILE:make_export_fixture> ${PROJECT_SOURCE_DIR}/tools/validator)
set_tests_properties(cli_export PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
add_test(NAME cli_export_viewer COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_viewer.sh $<TARGET_FILE:ins_cli>
                                        $<TARGET_FILE:make_export_fixture>)
set_tests_properties(cli_export_viewer PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
add_test(NAME cli_export_rig COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_rig.sh $<TARGET_FILE:ins_cli>
                                     $<TARGET_FILE:make_export_fixture> ${PROJECT_SOURCE_DIR}/tools/validator)
set_tests_properties(cli_export_rig PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
add_test(NAME cli_export_rig_viewer COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_rig_viewer.sh $<TARGET_FILE:ins_cli>
                                            $<TARGET_FILE:make_export_fixture>)
set_tests_properties(cli_export_rig_viewer PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
add_test(NAME cli_export_rig_blender COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_rig_blender.sh $<TARGET_FILE:ins_cli>
                                             $<TARGET_FILE:make_export_fixture>)
set_tests_properties(cli_export_rig_blender PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
# Identity PINs on pure 4-bone LBS data: the rig within 1 mm of the INS repose on every frame.
add_test(NAME cli_export_rig_lbs COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_rig_lbs.sh $<TARGET_FILE:ins_cli>)
set_tests_properties(cli_export_rig_lbs PROPERTIES TIMEOUT 300)
# Correctives on skirt/DQS data: the mean error drops to a quarter or less on the motion.
add_test(NAME cli_export_rig_correctives COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_rig_correctives.sh $<TARGET_FILE:ins_cli>)
set_tests_properties(cli_export_rig_correctives PROPERTIES TIMEOUT 300)
