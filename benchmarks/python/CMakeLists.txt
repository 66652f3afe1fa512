# bench_python: the Python timing script (not a unit test): φ of 10^6 points from numpy against
# bench_runtime's C++ batch call on the same map (docs/performance.md, "Python bindings").
if(TARGET diffeomap_python)  # bench_runtime (benchmarks/runtime) is a dependency by name
  add_custom_target(bench_python
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python
            ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/bench_phi.py
            $<TARGET_FILE:bench_runtime> ${CMAKE_BINARY_DIR}/benchmarks/runtime/scenario1.dmap
    DEPENDS diffeomap_python bench_runtime
    USES_TERMINAL
    COMMENT "bench_python: phi of 10^6 points, Python vs the C++ batch call")
endif()
