# Runtime tests. Nothing here may use CGAL: every executable links diffeomap::runtime only.
diffeomap_add_test(test_runtime_search
  SOURCES test_probability_map.cpp test_fusion.cpp test_coverage.cpp test_control.cpp
          test_swarm.cpp test_checkpoint.cpp test_map.cpp test_scenario_map.cpp test_roadmap.cpp
          test_box_grid.cpp test_peak_plan.cpp test_coverage_pattern.cpp test_goal_sources.cpp
          test_motion_model.cpp
  LIBS diffeomap::scenario diffeomap::runtime)

# The runtime never depends on CGAL: its sources and headers do not mention it and its link
# interface does not contain it (the values are read at configure time and checked by the test).
get_target_property(_rt_libs diffeomap_runtime LINK_LIBRARIES)
get_target_property(_rt_iface diffeomap_runtime INTERFACE_LINK_LIBRARIES)
diffeomap_add_test(test_runtime_no_cgal
  SOURCES test_no_cgal.cpp
  LIBS diffeomap::runtime)
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/runtime_link_libraries.txt" "${_rt_libs}\n${_rt_iface}\n")
target_compile_definitions(test_runtime_no_cgal PRIVATE
  DIFFEOMAP_RUNTIME_LINK_FILE="${CMAKE_CURRENT_BINARY_DIR}/runtime_link_libraries.txt")

# Install + export: samples/embed builds against an installed copy and runs ten control steps.
add_executable(write_fixture_dmap write_fixture_dmap.cpp)
target_link_libraries(write_fixture_dmap PRIVATE diffeomap::runtime)
add_test(NAME runtime_embed_sample
  COMMAND "${CMAKE_COMMAND}"
    "-DSOURCE_DIR=${PROJECT_SOURCE_DIR}"
    "-DWORK_DIR=${CMAKE_BINARY_DIR}/test-output/embed"
    "-DDMAP_WRITER=$<TARGET_FILE:write_fixture_dmap>"
    $<$<TARGET_EXISTS:mapcompiler>:-DMAPCOMPILER=$<TARGET_FILE:mapcompiler>>
    -P "${CMAKE_CURRENT_SOURCE_DIR}/embed_test.cmake")
set_tests_properties(runtime_embed_sample PROPERTIES TIMEOUT 900 ENVIRONMENT "${DIFFEOMAP_TEST_CACHE}")
