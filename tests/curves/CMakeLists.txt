# ins curves: learning curves from hand-written evaluation CSVs, and its refusals.
add_executable(png_colours png_colours.c)
target_link_libraries(png_colours PRIVATE ins_io)
add_test(NAME cli_curves COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_curves_cli.sh
         $<TARGET_FILE:ins_cli> $<TARGET_FILE:png_colours>)
