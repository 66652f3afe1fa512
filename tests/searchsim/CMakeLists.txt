# searchsim: determinism, the incursion counter, metrics on hand-built cases, scenario errors,
# the bad scenario corpus (tests/data/bad/scenario), the search-quality guard; test_safety: the random environments of
# `searchsim safety` and a small safety suite.
if(TARGET searchsim_core)
  diffeomap_add_test(test_searchsim SOURCES test_searchsim.cpp test_bad_scenarios.cpp test_search_quality.cpp test_study.cpp LIBS searchsim_core)
  target_compile_definitions(test_searchsim PRIVATE SEARCHSIM_EXE="$<TARGET_FILE:searchsim>")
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
