# Catch2 v2 test suite. Every TEST_CASE is its own CTest test (catch_discover_tests).
find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(diffeomap_catch_main OBJECT catch_main.cpp)
target_link_libraries(diffeomap_catch_main PUBLIC Catch2::Catch2)
# test::output_dir() (tests/common/test_output.hpp): a folder per test case below this root
target_compile_definitions(diffeomap_catch_main PRIVATE DIFFEOMAP_TEST_OUTPUT_ROOT="${CMAKE_BINARY_DIR}/test-output")

set(DIFFEOMAP_TESTS_ROOT ${CMAKE_CURRENT_SOURCE_DIR})

# ENVIRONMENT of every test: third-party caches LeakSanitizer would report (tests/lsan.supp), the
# path in quotes because the sanitizers split their options at spaces and colons.
set(DIFFEOMAP_TEST_ENVIRONMENT "")
if(DIFFEOMAP_SANITIZE)
  set(DIFFEOMAP_TEST_ENVIRONMENT
      "LSAN_OPTIONS=suppressions='${DIFFEOMAP_TESTS_ROOT}/lsan.supp':print_suppressions=0")
endif()
# compile's choice cache (mapcompiler/look.hpp) of the tests that are not Catch2 cases: in the build
# tree, not in the user's home. catch_main.cpp gives each Catch2 test case a folder of its own.
set(DIFFEOMAP_TEST_CACHE "DIFFEOMAP_CACHE_DIR=${CMAKE_BINARY_DIR}/test-output/choice-cache")

# diffeomap_add_test(NAME SOURCES ... LIBS ...): one Catch2 executable, discovered into CTest.
# Test data paths are passed in as absolute compile definitions, never relative to the cwd.
function(diffeomap_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES} $<TARGET_OBJECTS:diffeomap_catch_main>)
  target_link_libraries(${name} PRIVATE Catch2::Catch2 ${T_LIBS})
  target_compile_definitions(${name} PRIVATE
    DIFFEOMAP_TEST_DATA="${DIFFEOMAP_TESTS_ROOT}/data"
    DIFFEOMAP_BAD_DATA="${DIFFEOMAP_TESTS_ROOT}/data/bad"
    DIFFEOMAP_TESTS_DIR="${DIFFEOMAP_TESTS_ROOT}"
    DIFFEOMAP_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples"
    DIFFEOMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    $<$<TARGET_EXISTS:mapcompiler>:DIFFEOMAP_MAPCOMPILER="$<TARGET_FILE:mapcompiler>">)
  set(_env "")
  if(DIFFEOMAP_TEST_ENVIRONMENT)
    set(_env ENVIRONMENT "${DIFFEOMAP_TEST_ENVIRONMENT}")
  endif()
  catch_discover_tests(${name} TEST_PREFIX "${name}:" PROPERTIES TIMEOUT 600 ${_env})
endfunction()

file(MAKE_DIRECTORY "${CMAKE_BINARY_DIR}/test-output")

file(GLOB _test_lists CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
foreach(_list ${_test_lists})
  get_filename_component(_dir ${_list} DIRECTORY)
  get_filename_component(_name ${_dir} NAME)
  if(NOT _name STREQUAL "fuzz")  # fuzz/ is built only by ./run fuzz (clang, DIFFEOMAP_FUZZ)
    add_subdirectory(${_dir})
  endif()
endforeach()

# samples/decomposition_tests: the CTest example of docs/cli.md ("diff"), run on the mapcompiler built here
if(TARGET mapcompiler)
  add_subdirectory(${PROJECT_SOURCE_DIR}/samples/decomposition_tests ${CMAKE_BINARY_DIR}/samples/decomposition_tests)
endif()
