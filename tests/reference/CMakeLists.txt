# Cross-check of the C query pass and its gradients against an independent PyTorch
# reference: dump_query writes a model, a batch and the C library's outputs and gradients;
# ins_reference.py rebuilds the model from the checkpoint and compares. It needs Debian's
# python3-torch and python3-numpy (CI installs them); without them the test fails rather
# than skips, since a reference that does not run would hide regressions.

add_executable(reference_dump_query dump_query.c)
target_link_libraries(reference_dump_query PRIVATE ins)
target_include_directories(reference_dump_query PRIVATE ${PROJECT_SOURCE_DIR}/tests/libins)

# Debian's torch is in the system interpreter's dist-packages: look there first, so that a
# pyenv or virtualenv python3 earlier on PATH is not the one picked.
find_program(INS_REFERENCE_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH
             DOC "Python with torch and numpy for the reference_pytorch test")
if(NOT INS_REFERENCE_PYTHON)
  find_program(INS_REFERENCE_PYTHON NAMES python3
               DOC "Python with torch and numpy for the reference_pytorch test")
endif()
if(NOT INS_REFERENCE_PYTHON)
  message(WARNING "ins: no python3 found; the reference_pytorch test will fail")
  set(ins_reference_python python3)
else()
  set(ins_reference_python ${INS_REFERENCE_PYTHON})
endif()
find_program(INS_SH NAMES sh REQUIRED)

add_test(NAME reference_pytorch
         COMMAND ${INS_SH} ${CMAKE_CURRENT_SOURCE_DIR}/run_reference.sh
                 $<TARGET_FILE:reference_dump_query> ${ins_reference_python}
                 ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(reference_pytorch PROPERTIES TIMEOUT 600)

# The bench's PyTorch reference against C on the bench's own model: ins_bench exits 1 when
# a PyTorch row fails to run or its outputs (query logits, reposed points, the first
# training step's loss and gradient norm) part from C's, in both of its 2-core layouts
# (one process of 2 threads; 2 processes of one, whose gradients are summed over
# torch.distributed).
add_test(NAME bench_reference_agrees
         COMMAND $<TARGET_FILE:ins_bench> --quick --preset small --threads 2 --seconds 0.05
                 --python ${ins_reference_python})
set_tests_properties(bench_reference_agrees PROPERTIES TIMEOUT 600)
