# bench_runtime: lookups and control steps on scenario1's compiled map (docs/performance.md).
add_executable(bench_runtime bench_runtime.cpp)
target_link_libraries(bench_runtime PRIVATE diffeomap::scenario diffeomap::runtime city benchmark::benchmark)
target_compile_options(bench_runtime PRIVATE -Wall -Wextra)
# The map is compiled on first use with the mapcompiler CLI (no CGAL in this executable).
target_compile_definitions(bench_runtime PRIVATE
  DIFFEOMAP_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples"
  DIFFEOMAP_BENCH_MAP="${CMAKE_CURRENT_BINARY_DIR}/scenario1.dmap"
  DIFFEOMAP_BENCH_DIR="${CMAKE_CURRENT_BINARY_DIR}"
  $<$<TARGET_EXISTS:mapcompiler>:DIFFEOMAP_MAPCOMPILER="$<TARGET_FILE:mapcompiler>">)
