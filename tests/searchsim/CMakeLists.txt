# searchsim: determinism, the incursion counter, metrics on hand-built cases, scenario errors,
# the bad scenario corpus (tests/data/bad/scenario).
if(TARGET searchsim_core)
  diffeomap_add_test(test_searchsim SOURCES test_searchsim.cpp test_bad_scenarios.cpp LIBS searchsim_core)
  target_compile_definitions(test_searchsim PRIVATE SEARCHSIM_EXE="$<TARGET_FILE:searchsim>")
  add_dependencies(test_searchsim searchsim)
  if(TARGET mapcompiler)
    add_dependencies(test_searchsim mapcompiler)  # the bad-scenario CLI tests compile a map
  endif()
endif()
