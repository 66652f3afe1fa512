# `./run demo` from a long path with a space (issue 18): demo_long_path.sh runs samples/demo.sh,
# with its quick settings, on a copy of the samples and the built tools below test-output/.
if(TARGET mapcompiler AND TARGET searchsim)
  add_test(NAME demo_long_path
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/demo_long_path.sh" "${PROJECT_SOURCE_DIR}"
            "$<TARGET_FILE:mapcompiler>" "$<TARGET_FILE:searchsim>" "${CMAKE_BINARY_DIR}/test-output/demo")
  set(_test_env "${DIFFEOMAP_TEST_CACHE}" ${DIFFEOMAP_TEST_ENVIRONMENT})
  set_tests_properties(demo_long_path PROPERTIES TIMEOUT 600
                       ENVIRONMENT "${_test_env}")
endif()
