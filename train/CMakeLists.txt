# Training: datasets (docs/DATASET.md), frame lists, per-frame samples, the training loop
# and its outputs.
add_library(ins_train STATIC dataset.c frame_samples.c frames.c loss_plot.c skin_joints.c trainer.c)
target_include_directories(ins_train PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ins_train PUBLIC ins ins_sample ins_io PRIVATE ins_draw ins::jansson m)
