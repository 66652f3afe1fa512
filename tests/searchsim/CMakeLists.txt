# searchsim: determinism, the incursion counter, metrics on hand-built cases, scenario errors,
# the bad scenario corpus (tests/data/bad/scenario), the search-quality guard, the exported files
# (GeoJSON, KML, QGroundControl plans, the --video GIF); test_safety: the random environments of
# `searchsim safety` and a small safety suite.
if(TARGET searchsim_core)
  diffeomap_add_test(test_searchsim SOURCES test_searchsim.cpp test_bad_scenarios.cpp test_search_quality.cpp
                     test_outputs.cpp test_study.cpp test_bounds.cpp LIBS searchsim_core PkgConfig::SEARCHSIM_GIF)
  target_compile_definitions(test_searchsim PRIVATE SEARCHSIM_EXE="$<TARGET_FILE:searchsim>")
  # test_outputs reads the KML back with Python's XML parser (kml_summary.py), a reader that is
  # not the writer; without a python3 that test case is left out.
  find_package(Python3 COMPONENTS Interpreter QUIET)
  if(Python3_Interpreter_FOUND)
    target_compile_definitions(test_searchsim PRIVATE DIFFEOMAP_PYTHON3="${Python3_EXECUTABLE}")
  endif()
  add_dependencies(test_searchsim searchsim)
  if(TARGET mapcompiler)
    add_dependencies(test_searchsim mapcompiler)  # the bad-scenario CLI tests compile a map
  endif()
  # Safety at scale, small: random environments compiled by mapcompiler, every algorithm.
  if(TARGET mapcompiler)
    diffeomap_add_test(test_safety SOURCES test_safety.cpp LIBS searchsim_core)
    add_dependencies(test_safety mapcompiler)
  endif()
endif()
