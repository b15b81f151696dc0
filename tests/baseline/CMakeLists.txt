# ins snarf-extract and ins compare end to end on a toy dataset with tiny models.
add_test(NAME cli_baseline COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_baseline_cli.sh $<TARGET_FILE:ins_cli>)
