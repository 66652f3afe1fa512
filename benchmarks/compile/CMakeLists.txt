# bench_compile: compiling the samples (decomposition, phi, tables, verification) vs grid size,
# and the .dmap file size per grid (docs/performance.md, "Compilation and tabulation").
if(TARGET diffeomap::mapcompiler)
  add_executable(bench_compile bench_compile.cpp)
  target_link_libraries(bench_compile PRIVATE diffeomap::mapcompiler city benchmark::benchmark)
  target_compile_options(bench_compile PRIVATE -Wall -Wextra)
  target_compile_definitions(bench_compile PRIVATE DIFFEOMAP_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples")
endif()
