# diffeomap::formats — every on-disk format (environment, scenario, .dmap). No CGAL.
add_library(diffeomap_formats
  src/environment.cpp
  src/environment_geojson.cpp
  src/environment_wkt.cpp
  src/geo.cpp
  src/io.cpp
  src/json_text.cpp
  src/scenario.cpp
  src/dmap.cpp
)
add_library(diffeomap::formats ALIAS diffeomap_formats)
set_target_properties(diffeomap_formats PROPERTIES EXPORT_NAME formats OUTPUT_NAME diffeomap_formats)
target_include_directories(diffeomap_formats PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(diffeomap_formats
  PUBLIC Eigen3::Eigen
  PRIVATE cereal::cereal fmt::fmt nlohmann_json::nlohmann_json PkgConfig::GeographicLib)
target_compile_options(diffeomap_formats PRIVATE -Wall -Wextra)

install(TARGETS diffeomap_formats EXPORT diffeomapTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
