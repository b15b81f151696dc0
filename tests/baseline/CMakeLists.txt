# ins snarf-extract and ins compare end to end on a toy dataset with tiny models.
add_test(NAME cli_baseline COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_baseline_cli.sh $<TARGET_FILE:ins_cli>)
# ins compare's report.html: its tables, and its player screenshot in headless Chromium.
add_test(NAME cli_compare_report COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_compare_report.sh $<TARGET_FILE:ins_cli>)
set_tests_properties(cli_compare_report PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
