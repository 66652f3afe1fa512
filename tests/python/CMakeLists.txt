# The Python package's pytest suite, one CTest test per file (python:test_map.py, ...). It runs
# the extensions from build/python (PYTHONPATH) and the CLIs it compares them with.
if(DIFFEOMAP_SANITIZE)
  # An ASan-instrumented extension needs the sanitizer runtime preloaded into python3, and
  # CPython's own allocations then drown LeakSanitizer; the sanitizer pass skips the suite and
  # says so (ctest shows it as skipped).
  add_test(NAME python:skipped-under-sanitizer
           COMMAND ${CMAKE_COMMAND} -E echo
             "python: the pytest suite is skipped under DIFFEOMAP_SANITIZE (run it from the normal build)")
  set_tests_properties(python:skipped-under-sanitizer PROPERTIES
    SKIP_REGULAR_EXPRESSION "skipped under DIFFEOMAP_SANITIZE")
  return()
endif()
if(NOT TARGET diffeomap_python)
  return()
endif()

set(_env
  "PYTHONPATH=${CMAKE_BINARY_DIR}/python"
  "DIFFEOMAP_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  "DIFFEOMAP_BUILD_DIR=${CMAKE_BINARY_DIR}"
  "DIFFEOMAP_TEST_OUTPUT=${CMAKE_BINARY_DIR}/test-output/python"
  "PYTHONDONTWRITEBYTECODE=1"
  "${DIFFEOMAP_TEST_CACHE}")
if(TARGET mapcompiler)
  list(APPEND _env "DIFFEOMAP_MAPCOMPILER=$<TARGET_FILE:mapcompiler>")
endif()
if(TARGET searchsim)
  list(APPEND _env "DIFFEOMAP_SEARCHSIM=$<TARGET_FILE:searchsim>")
endif()
file(GLOB _pytests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(_t ${_pytests})
  get_filename_component(_n ${_t} NAME)
  add_test(NAME python:${_n}
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${_t}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python:${_n} PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 300)
endforeach()
# The Dask engine (diffeomap.bench) is one of the cluster tests (tests/cluster, ./run test --cluster).
if(TEST python:test_bench.py)
  set_tests_properties(python:test_bench.py PROPERTIES LABELS cluster)
endif()
