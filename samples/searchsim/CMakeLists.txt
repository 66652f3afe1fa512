# searchsim — the paper's Section 5 experiments on the runtime. Embeds diffeomap::runtime only:
# no CGAL (the compiled map is produced by calling the mapcompiler executable). Its random
# environments and plain polygon geometry come from envgen (samples/envgen).
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SEARCHSIM_CAIRO REQUIRED IMPORTED_TARGET cairo)
# giflib (Debian libgif-dev) writes the animations of `run --video`.
pkg_check_modules(SEARCHSIM_GIF REQUIRED IMPORTED_TARGET GLOBAL libgif)  # GLOBAL: tests/searchsim reads GIFs back

add_library(searchsim_core STATIC
  geometry.cpp
  world.cpp
  motion.cpp
  sim.cpp
  algorithms.cpp
  report.cpp
  render.cpp
  outputs.cpp
  video.cpp
  mapcache.cpp
  safety.cpp
  load.cpp
  bench.cpp
  study.cpp
  bounds.cpp
  oracle.cpp
  explain.cpp
  scenario_sets.cpp
)
target_include_directories(searchsim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(searchsim_core
  PUBLIC envgen diffeomap::scenario diffeomap::runtime diffeomap::formats nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE PkgConfig::SEARCHSIM_CAIRO PkgConfig::SEARCHSIM_GIF)
target_compile_options(searchsim_core PRIVATE -Wall -Wextra)
if(TARGET mapcompiler)
  target_compile_definitions(searchsim_core PRIVATE SEARCHSIM_MAPCOMPILER="$<TARGET_FILE:mapcompiler>")
endif()

add_executable(searchsim main.cpp commands.cpp)
target_link_libraries(searchsim PRIVATE searchsim_core CLI11::CLI11)
target_compile_options(searchsim PRIVATE -Wall -Wextra)
install(TARGETS searchsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
