# diffeomap (Python) — pybind11 bindings of the runtime (diffeomap._core) and, in a separate
# extension, of the compiler (diffeomap._compiler). The compiler is GPL through CGAL: _core never
# links it, so `import diffeomap` maps no CGAL, GMP or MPFR (tests/python: test_no_gpl.py).
# The package is assembled in build/python/diffeomap/ (PYTHONPATH=build/python); setup.py at the
# top of the source tree drives this build for `pip install`.
set(DIFFEOMAP_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/diffeomap CACHE INTERNAL "")

pybind11_add_module(diffeomap_python MODULE
  src/module.cpp
  src/arrays.cpp
  src/map_bindings.cpp
  src/swarm_bindings.cpp
)
set_target_properties(diffeomap_python PROPERTIES OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${DIFFEOMAP_PYTHON_DIR})
target_link_libraries(diffeomap_python PRIVATE diffeomap::scenario diffeomap::runtime diffeomap::formats)
target_compile_options(diffeomap_python PRIVATE -Wall -Wextra)

if(TARGET diffeomap::mapcompiler)
  pybind11_add_module(diffeomap_python_compiler MODULE src/compiler_module.cpp)
  set_target_properties(diffeomap_python_compiler PROPERTIES OUTPUT_NAME _compiler
    LIBRARY_OUTPUT_DIRECTORY ${DIFFEOMAP_PYTHON_DIR})
  target_link_libraries(diffeomap_python_compiler PRIVATE diffeomap::mapcompiler diffeomap::formats)
  target_compile_options(diffeomap_python_compiler PRIVATE -Wall -Wextra)
endif()

# The pure-Python part of the package, copied next to the extensions (reconfigured on change).
file(GLOB _diffeomap_py CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/diffeomap/*.py)
foreach(_f ${_diffeomap_py})
  get_filename_component(_n ${_f} NAME)
  configure_file(${_f} ${DIFFEOMAP_PYTHON_DIR}/${_n} COPYONLY)
endforeach()

# Paths recorded by the build that made the package: diffeomap.bench runs the searchsim built beside
# it (docs/cluster.md) before any on PATH. A package built without the samples records none.
if(TARGET searchsim)
  set(_searchsim "\"$<TARGET_FILE:searchsim>\"")
else()
  set(_searchsim "None")
endif()
file(GENERATE OUTPUT ${DIFFEOMAP_PYTHON_DIR}/_build_paths.py
  CONTENT "\"\"\"Written by CMake (python/CMakeLists.txt): executables built beside this package.\"\"\"\nSEARCHSIM = ${_searchsim}\n")
