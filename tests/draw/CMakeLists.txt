# draw/: bitmap font, labels, rectangles, rasteriser and charts.
ins_add_check_test(test_draw_font SOURCES test_draw_font.c LIBS ins_draw)
ins_add_check_test(test_draw_label SOURCES test_draw_label.c LIBS ins_draw m)
ins_add_check_test(test_draw_raster SOURCES test_draw_raster.c LIBS ins_draw m)
ins_add_check_test(test_draw_charts SOURCES test_draw_charts.c LIBS ins_draw ins_io m)
ins_add_check_test(test_draw_plot SOURCES test_draw_plot.c LIBS ins_draw ins_io m)
# train/'s loss plot, drawn by draw/.
ins_add_check_test(test_loss_plot SOURCES test_loss_plot.c LIBS ins_train ins_draw ins_io m)
