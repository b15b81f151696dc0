add_executable(ins_cli main.c cmd_eval.c cmd_export.c cmd_extract.c cmd_model_info.c cmd_synth.c cmd_dataset.c cmd_train.c
  cmd_snarf_extract.c cmd_compare.c compare_player.c compare_report_html.c cmd_demo.c cmd_render.c cmd_curves.c
  extract_texture.c)
set_target_properties(ins_cli PROPERTIES OUTPUT_NAME ins RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(ins_cli PRIVATE ins_metrics ins_baseline ins_draw ins_atlas ins ins_texprop ins_train ins_synth ins_mesher ins_io ins_dist ins_dist_gather ins::jansson ins::cmark_gfm)
target_compile_definitions(ins_cli PRIVATE INS_VERSION="${PROJECT_VERSION}")
target_include_directories(ins_cli PRIVATE ${CMAKE_CURRENT_BINARY_DIR})

# compare's report page, built in as a C array as texprop/ builds in viewer.html
# (rewritten only when the template changes).
set(ins_compare_template ${PROJECT_SOURCE_DIR}/tools/viewer/compare.html)
file(READ ${ins_compare_template} ins_compare_hex HEX)
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," ins_compare_bytes "${ins_compare_hex}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/compare_template.h.new
     "/* Generated from tools/viewer/compare.html by cli/CMakeLists.txt. */\n"
     "static const unsigned char compare_template[] = {${ins_compare_bytes}0x00};\n")
configure_file(${CMAKE_CURRENT_BINARY_DIR}/compare_template.h.new
               ${CMAKE_CURRENT_BINARY_DIR}/compare_template.h COPYONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${ins_compare_template})
