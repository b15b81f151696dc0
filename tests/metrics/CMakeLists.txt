# metrics/: IoU per frame and its mean, skin agreement, correspondence, jitter, and the
# evaluation loop on a small synthesised dataset.
ins_add_check_test(test_metrics SOURCES test_metrics.c LIBS ins_metrics m)
ins_add_check_test(test_metrics_eval SOURCES test_metrics_eval.c LIBS ins_metrics ins_synth ins_io m)
