# mapcompiler tests. One diffeomap_add_test call per test executable; each area adds its own.

# decomposition, partition, rendering (issue 3)
diffeomap_add_test(test_decomposition
  SOURCES test_decomposition.cpp test_decomposition_render.cpp test_look.cpp
  LIBS diffeomap::mapcompiler CGAL::CGAL nlohmann_json::nlohmann_json)

# transformation φ: elementary maps, construction, tabulation, check (issue 4)
diffeomap_add_test(test_transformation_elementary
  SOURCES test_transformation_elementary.cpp
  LIBS diffeomap::runtime)

# environment validation and normalisation, `mapcompiler validate` (issue 2)
diffeomap_add_test(test_normalize
  SOURCES test_normalize.cpp test_normalize_property.cpp test_bad_variants.cpp
  LIBS diffeomap::mapcompiler CGAL::CGAL nlohmann_json::nlohmann_json)
add_dependencies(test_normalize mapcompiler)  # the cli tests run the built tool
diffeomap_add_test(test_transformation
  SOURCES test_transformation.cpp test_check_condition.cpp test_quantiles.cpp test_table_pinning.cpp
          test_recheck.cpp
  LIBS diffeomap::mapcompiler)
diffeomap_add_test(test_transformation_cli
  SOURCES test_transformation_cli.cpp
  LIBS diffeomap::runtime nlohmann_json::nlohmann_json)
# geographic environments through the CLI (issue 16): validate --json / -o, query --lonlat, Map::geo()
diffeomap_add_test(test_geo_cli
  SOURCES test_geo_cli.cpp
  LIBS diffeomap::runtime nlohmann_json::nlohmann_json)
if(TARGET mapcompiler)
  add_dependencies(test_transformation_cli mapcompiler)
  add_dependencies(test_geo_cli mapcompiler)
endif()

# the contract's limits: docs/transformation.md's table against diffeomap/contract.hpp (issue 17)
diffeomap_add_test(test_contract_limits
  SOURCES test_contract_limits.cpp
  LIBS diffeomap::formats)

# pictures of compiled maps: warped grid, points, cond(Jφ) (issue 4 item 5)
diffeomap_add_test(test_render_map
  SOURCES test_render_map.cpp
  LIBS diffeomap::mapcompiler)

# numerical robustness: nearly degenerate environments compile and pass check, or are rejected
# with one clear line (issue 7 item 5)
diffeomap_add_test(test_degenerate
  SOURCES test_degenerate.cpp
  LIBS diffeomap::mapcompiler nlohmann_json::nlohmann_json)
add_dependencies(test_degenerate mapcompiler)

# acceptance property suite (issue 12): envgen's random environments of both tiers (suite seed 3)
# compile at grid 129 with the default method and pass check, at the issue's rates; the named
# cases l-in-l and square-spiral; --method paper still refuses what auto accepts (library, CLI).
# Under DIFFEOMAP_SANITIZE only 5 environments per tier (DIFFEOMAP_TEST_SANITIZED).
if(TARGET envgen)
  find_package(Threads REQUIRED)
  diffeomap_add_test(test_acceptance
    SOURCES test_acceptance.cpp
    LIBS diffeomap::mapcompiler envgen nlohmann_json::nlohmann_json Threads::Threads)
  add_dependencies(test_acceptance mapcompiler)  # the cli case runs the built tool
  if(DIFFEOMAP_SANITIZE)
    target_compile_definitions(test_acceptance PRIVATE DIFFEOMAP_TEST_SANITIZED)
  endif()
endif()

# prepare: real data to a compilable environment (issue 31, heights issue 38)
diffeomap_add_test(test_prepare
  SOURCES test_prepare.cpp
  LIBS diffeomap::mapcompiler nlohmann_json::nlohmann_json)
add_dependencies(test_prepare mapcompiler)
if(DIFFEOMAP_SANITIZE)
  target_compile_definitions(test_prepare PRIVATE DIFFEOMAP_TEST_SANITIZED)
endif()
