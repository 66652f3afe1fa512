# diffeomap::runtime — loads .dmap files and drives the search. Eigen and Boost.Serialization
# (checkpoints) only, plus diffeomap::formats: never CGAL (checked by tests/runtime: no_cgal and the CGAL-free link).
add_library(diffeomap_runtime
  src/belief_peak_goal.cpp
  src/box_grid.cpp
  src/centroid_goal.cpp
  src/checkpoint.cpp
  src/composition.cpp
  src/control.cpp
  src/coverage.cpp
  src/elementary.cpp
  src/free_space.cpp
  src/fusion.cpp
  src/goal_source.cpp
  src/greedy_peak_goal.cpp
  src/makespan.cpp
  src/map.cpp
  src/motion_model.cpp
  src/peak_plan.cpp
  src/coverage_pattern.cpp
  src/probability_map.cpp
  src/roadmap.cpp
  src/routing.cpp
  src/sensor.cpp
  src/spiral_goal.cpp
  src/swarm.cpp
  src/transform.cpp
)
add_library(diffeomap::runtime ALIAS diffeomap_runtime)
set_target_properties(diffeomap_runtime PROPERTIES EXPORT_NAME runtime OUTPUT_NAME diffeomap_runtime)
target_include_directories(diffeomap_runtime PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(diffeomap_runtime
  PUBLIC diffeomap::formats Eigen3::Eigen
  PRIVATE Boost::serialization)
target_compile_options(diffeomap_runtime PRIVATE -Wall -Wextra)

install(TARGETS diffeomap_runtime EXPORT diffeomapTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# diffeomap::scenario — a scenario file's search on top of the core runtime: the ground truth it
# draws, its true sensor and ScenarioSearch (searchsim, Python's SearchEnv and the benches use it).
add_library(diffeomap_scenario scenario/src/scenario_search.cpp scenario/src/target_motion.cpp)
add_library(diffeomap::scenario ALIAS diffeomap_scenario)
set_target_properties(diffeomap_scenario PROPERTIES EXPORT_NAME scenario OUTPUT_NAME diffeomap_scenario)
target_include_directories(diffeomap_scenario PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/scenario/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(diffeomap_scenario PUBLIC diffeomap::runtime diffeomap::formats)
target_compile_options(diffeomap_scenario PRIVATE -Wall -Wextra)
install(TARGETS diffeomap_scenario EXPORT diffeomapTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY scenario/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
