# decomposition_tests: holding decompositions to reviewed ones in a CTest suite with
# `mapcompiler diff`, which exits 0 when two decompositions are the same, 1 when they differ and
# 2 on an error (docs/cli.md, "diff"). Each test compares an environment with a reviewed map
# compiled from it (its METHODS and cells), or with itself under the paper's method.
#
# In this tree (samples/CMakeLists.txt adds it) the tests use the mapcompiler just built. As a
# project of its own, point it at an installed mapcompiler:
#   cmake -S samples/decomposition_tests -B /tmp/dt && ctest --test-dir /tmp/dt
cmake_minimum_required(VERSION 3.16)
if(NOT DEFINED PROJECT_NAME)
  project(decomposition_tests NONE)
  enable_testing()
endif()
if(TARGET mapcompiler)
  set(_mapcompiler $<TARGET_FILE:mapcompiler>)
else()
  find_program(_mapcompiler mapcompiler REQUIRED)
endif()
get_filename_component(_samples "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)

# The reviewed map: compile still decomposes the environment the way the shipped map says.
add_test(NAME decomposition:scenario1-as-shipped
         COMMAND ${_mapcompiler} diff ${_samples}/scenario1.geojson ${_samples}/scenario1.dmap)
# Environments that the paper's method decomposes as compile does: no obstacle needs another.
foreach(_env scenario1 scenario2 bled)
  add_test(NAME decomposition:${_env}-is-the-papers
           COMMAND ${_mapcompiler} diff ${_samples}/${_env}.geojson ${_samples}/${_env}.geojson --method-b paper)
endforeach()
# And one that must differ: triangulation cuts scenario1's U into more pieces than the paper's
# method. The summary line says so (exit status 1; an error, exit 2, prints no summary).
add_test(NAME decomposition:scenario1-triangulation-differs
         COMMAND ${_mapcompiler} diff ${_samples}/scenario1.geojson ${_samples}/scenario1.geojson --method-b triangulation)
set_tests_properties(decomposition:scenario1-triangulation-differs PROPERTIES
                     PASS_REGULAR_EXPRESSION "differ: [0-9]+ piece\\(s\\) added")

# In Diffeomap's own tree: the build tree's choice cache, not the developer's (what they compiled
# must not decide these tests).
if(DEFINED DIFFEOMAP_TEST_CACHE)
  get_property(_tests DIRECTORY PROPERTY TESTS)
  set_tests_properties(${_tests} PROPERTIES ENVIRONMENT "${DIFFEOMAP_TEST_CACHE}")
endif()
