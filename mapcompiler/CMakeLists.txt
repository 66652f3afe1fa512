# diffeomap::mapcompiler (alias diffeomap::compiler) — the offline compiler, GPL, uses CGAL.
# Keep CGAL-heavy code in few translation units: each one costs ~40 s and ~1.6 GB to compile.
find_package(CGAL REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# prepare (real data): GDAL/OGR reads, GEOS cleans, yaml-cpp reads ROS map_server files.
# Linked here only: the runtime links none of them (tests/runtime checks).
find_package(GDAL REQUIRED)
find_package(GEOS REQUIRED)
find_package(yaml-cpp REQUIRED)

add_library(diffeomap_mapcompiler
  src/normalize.cpp
  src/decomposition.cpp
  src/partition.cpp
  src/render.cpp
  src/render_map.cpp
  src/transformation.cpp
  src/tabulate.cpp
  src/check.cpp
  src/recheck.cpp
  src/check_condition.cpp
  src/compile.cpp
  src/look.cpp
  src/prepare.cpp
  src/prepare_clean.cpp
  src/prepare_height.cpp
  src/prepare_read.cpp
)
add_library(diffeomap::mapcompiler ALIAS diffeomap_mapcompiler)
add_library(diffeomap::compiler ALIAS diffeomap_mapcompiler)
target_include_directories(diffeomap_mapcompiler PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(diffeomap_mapcompiler
  PUBLIC diffeomap::formats diffeomap::runtime
  PRIVATE CGAL::CGAL PkgConfig::CAIRO nlohmann_json::nlohmann_json GDAL::GDAL GEOS::geos_c yaml-cpp)
target_compile_options(diffeomap_mapcompiler PRIVATE -Wall -Wextra)
# CGAL's own checks are compiled out of Release builds; we validate input ourselves.
target_compile_definitions(diffeomap_mapcompiler PRIVATE CGAL_DISABLE_ROUNDING_MATH_CHECK)

# The command-line tool: one file per subcommand, registered in app/main.cpp.
add_executable(mapcompiler
  app/main.cpp
  app/common.cpp
  app/cmd_validate.cpp
  app/cmd_decompose.cpp
  app/cmd_render.cpp
  app/cmd_diff.cpp
  app/cmd_compile.cpp
  app/cmd_inspect.cpp
  app/cmd_check.cpp
  app/cmd_query.cpp
  app/cmd_prepare.cpp
)
target_link_libraries(mapcompiler PRIVATE diffeomap::mapcompiler CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_options(mapcompiler PRIVATE -Wall -Wextra)
install(TARGETS mapcompiler RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
