# Training: datasets (docs/DATASET.md), frame lists, the training loop and its outputs.
add_library(ins_train STATIC dataset.c frames.c loss_plot.c trainer.c)
target_include_directories(ins_train PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ins_train PUBLIC ins PRIVATE ins::jansson ins::png m)
