add_executable(ins_cli main.c cmd_eval.c cmd_export.c cmd_extract.c cmd_model_info.c cmd_synth.c cmd_dataset.c cmd_train.c
  cmd_snarf_extract.c cmd_compare.c cmd_demo.c cmd_render.c cmd_curves.c extract_texture.c)
set_target_properties(ins_cli PROPERTIES OUTPUT_NAME ins RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(ins_cli PRIVATE ins_metrics ins_baseline ins_draw ins_atlas ins ins_texprop ins_train ins_synth ins_mesher ins_io ins_dist ins::jansson)
target_compile_definitions(ins_cli PRIVATE INS_VERSION="${PROJECT_VERSION}")
