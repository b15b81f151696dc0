# libins, built twice from the same sources: `ins` (float, the product) and `ins64`
# (double, for the finite-difference gradient tests).
set(INS_SOURCES
  adam.c arena.c bf16_emulation.c bootstrap.c broyden.c checkpoint.c comm.c config.c geometry.c layers.c lbs.c lbs_fit.c mlp.c
  model.c narrow_linear.c occupancy.c pin.c pose.c profile.c query.c repose.c rng.c safetensors.c status.c
  tiles.c)

foreach(lib IN ITEMS ins ins64)
  add_library(${lib} STATIC ${INS_SOURCES})
  target_include_directories(${lib} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${lib} PUBLIC ins::blas ins::openmp ins::jansson ins::zlib m)
  set_target_properties(${lib} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  # Nothing reads libm's errno or traps on floating-point exceptions; without both the
  # elementwise loops (layers.c) cannot call vector math or select branch-free.
  target_compile_options(${lib} PRIVATE -fno-math-errno -fno-trapping-math)
endforeach()
# The kernels' loops: fused multiply-adds in the clones that have them (the default C11 mode
# would not contract). -fno-tree-pre dates from when Softplus called libmvec's expf (PRE
# moved the call out of exp's clamp, onto glibc's scalar fallback); its exp is inline now,
# and the flag stays so that the loops compile as they were measured.
set_source_files_properties(narrow_linear.c PROPERTIES COMPILE_OPTIONS
                            "$<$<C_COMPILER_ID:GNU>:-ffp-contract=fast>")
# small_gemm.c: the same, and its copies of a few floats at a block's edge kept as loops
# (GCC would make them block copies, whose start-up costs more than the copy).
set_source_files_properties(small_gemm.c PROPERTIES COMPILE_OPTIONS
                            "$<$<C_COMPILER_ID:GNU>:-ffp-contract=fast;-fno-tree-loop-distribute-patterns>")
set_source_files_properties(layers.c PROPERTIES COMPILE_OPTIONS
                            "$<$<C_COMPILER_ID:GNU>:-ffp-contract=fast;-fno-tree-pre>")
target_compile_definitions(ins64 PUBLIC INS_DOUBLE)
# The float build's small products (the double build keeps cblas_dgemm), with fused
# multiply-adds in the clones that have them.
target_sources(ins PRIVATE small_gemm.c)
