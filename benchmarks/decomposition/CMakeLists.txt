# bench_decomposition: convex decomposition and global partition of one concave obstacle vs its
# vertex count, per method, and of the samples; quick looks (decompose, render) with --method auto
# against paper (docs/performance.md, "Decomposition and partition", "Quick looks").
if(TARGET diffeomap::mapcompiler AND TARGET envgen)
  add_executable(bench_decomposition bench_decomposition.cpp)
  target_link_libraries(bench_decomposition PRIVATE diffeomap::mapcompiler envgen benchmark::benchmark)
  target_compile_options(bench_decomposition PRIVATE -Wall -Wextra)
  target_compile_definitions(bench_decomposition PRIVATE DIFFEOMAP_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples")
endif()
