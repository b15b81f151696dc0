# Benchmarks: programs that print tables (never run as tests).
add_executable(ins_bench ins_bench.c)
target_link_libraries(ins_bench PRIVATE ins)
target_compile_definitions(ins_bench PRIVATE INS_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
add_executable(mc_bench mc_bench.c)
target_link_libraries(mc_bench PRIVATE ins_mesher)
add_executable(sample_bench sample_bench.c)
target_link_libraries(sample_bench PRIVATE ins_sample)
