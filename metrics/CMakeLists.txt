# ins_metrics: every measure (IoU, correspondence, jitter, skin agreement, the inside test)
# and the evaluation loop over a dataset's frames (public header ins_metrics.h; README.md).
add_library(ins_metrics STATIC iou.c skin.c surface.c method.c follow.c corr.c jitter.c eval.c)
target_include_directories(ins_metrics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ins_metrics PUBLIC ins ins_train PRIVATE ins_dist_gather ins_baseline ins_atlas ins_sample ins_mesher ins_io m)
set_target_properties(ins_metrics PROPERTIES POSITION_INDEPENDENT_CODE ON)
