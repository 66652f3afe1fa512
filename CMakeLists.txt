cmake_minimum_required(VERSION 3.20)
project(diffeomap VERSION 0.1.0 LANGUAGES CXX)

# Release by default: CGAL is unusably slow otherwise, and CI builds Release.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(DIFFEOMAP_BUILD_COMPILER "Build the CGAL-based mapcompiler" ON)
option(DIFFEOMAP_BUILD_TESTS "Build the Catch2 test suite" ON)
option(DIFFEOMAP_BUILD_BENCHMARKS "Build the Google Benchmark executables" ON)
option(DIFFEOMAP_BUILD_SAMPLES "Build the sample simulators" ON)
option(DIFFEOMAP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DIFFEOMAP_FUZZ "Build the libFuzzer targets (clang++ only; ./run fuzz)" OFF)

# Python bindings (python/): ON when pybind11 and a Python with its development files are found.
# Debian: pybind11-dev python3-dev python3-numpy. Pass -DPython_EXECUTABLE=/usr/bin/python3 when
# another interpreter (pyenv, conda) comes first on PATH.
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.8 COMPONENTS Interpreter Development.Module QUIET)
find_package(pybind11 2.6 CONFIG QUIET)
if(Python_FOUND AND pybind11_FOUND)
  set(_diffeomap_python_default ON)
else()
  set(_diffeomap_python_default OFF)
endif()
option(DIFFEOMAP_PYTHON "Build the Python package diffeomap (pybind11) into build/python/"
       ${_diffeomap_python_default})

# vptr is off: CGAL's arrangement DCEL (used by Boolean_set_operations_2) downcasts its base face
# records to the derived Face type by design, which UBSan's vptr check reports in CGAL's headers.
# -O1 (after the build type's -O3, so it wins): instrumented CGAL code compiles 2.6x faster than at
# -O3 (transformation.cpp: 10 s vs 26 s), which keeps CI (normal + sanitized suite) under 30 min.
if(DIFFEOMAP_SANITIZE)
  add_compile_options(-O1 -fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(DIFFEOMAP_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(cereal REQUIRED)
find_package(fmt REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS serialization)
find_package(nlohmann_json 3 REQUIRED)
# GeographicLib (Debian libgeographiclib-dev) ships pkg-config, not a CMake package config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(GeographicLib REQUIRED IMPORTED_TARGET geographiclib)

add_subdirectory(formats)
add_subdirectory(runtime)
if(DIFFEOMAP_BUILD_COMPILER)
  add_subdirectory(mapcompiler)
endif()
if(DIFFEOMAP_BUILD_SAMPLES)
  add_subdirectory(samples)
endif()
if(DIFFEOMAP_PYTHON AND NOT DIFFEOMAP_SANITIZE)  # the sanitizer pass skips it (tests/python)
  add_subdirectory(python)
endif()
if(DIFFEOMAP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()
if(DIFFEOMAP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DIFFEOMAP_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# ---- install and export: find_package(diffeomap) gives diffeomap::runtime and diffeomap::scenario ----
include(CMakePackageConfigHelpers)
install(EXPORT diffeomapTargets NAMESPACE diffeomap::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/diffeomap)
configure_package_config_file(cmake/diffeomapConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/diffeomapConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/diffeomap)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/diffeomapConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/diffeomapConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/diffeomapConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/diffeomap)
