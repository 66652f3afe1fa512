# Installs formats + runtime (configured alone: no compiler, no CGAL) into a temporary prefix,
# builds samples/embed against it with find_package(diffeomap), and runs it on a .dmap.
# Variables: SOURCE_DIR, WORK_DIR, DMAP_WRITER (write_fixture_dmap), optional MAPCOMPILER.
foreach(v SOURCE_DIR WORK_DIR DMAP_WRITER)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "embed_test.cmake: ${v} not set")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

run("${CMAKE_COMMAND}" -S "${SOURCE_DIR}" -B "${WORK_DIR}/lib" -DCMAKE_BUILD_TYPE=Release
    -DDIFFEOMAP_BUILD_COMPILER=OFF -DDIFFEOMAP_BUILD_TESTS=OFF -DDIFFEOMAP_BUILD_BENCHMARKS=OFF
    -DDIFFEOMAP_BUILD_SAMPLES=OFF "-DCMAKE_INSTALL_PREFIX=${prefix}")
run("${CMAKE_COMMAND}" --build "${WORK_DIR}/lib" -j2)
run("${CMAKE_COMMAND}" --install "${WORK_DIR}/lib")
file(GLOB_RECURSE cgal_headers "${prefix}/*CGAL*")
if(cgal_headers)
  message(FATAL_ERROR "the installed runtime ships CGAL files: ${cgal_headers}")
endif()
run("${CMAKE_COMMAND}" -S "${SOURCE_DIR}/samples/embed" -B "${WORK_DIR}/embed" -DCMAKE_BUILD_TYPE=Release
    "-DCMAKE_PREFIX_PATH=${prefix}")
run("${CMAKE_COMMAND}" --build "${WORK_DIR}/embed")

set(dmap "${WORK_DIR}/map.dmap")
if(DEFINED MAPCOMPILER AND EXISTS "${MAPCOMPILER}")
  execute_process(COMMAND "${MAPCOMPILER}" compile "${SOURCE_DIR}/samples/scenario1.geojson" -o "${dmap}"
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT rc EQUAL 0)
    file(REMOVE "${dmap}")
  endif()
endif()
if(NOT EXISTS "${dmap}")
  run("${DMAP_WRITER}" "${dmap}")
endif()
run("${WORK_DIR}/embed/embed_search" "${dmap}" 10)
if(NOT last_output MATCHES "ok: 10 steps")
  message(FATAL_ERROR "embed_search did not finish ten steps:\n${last_output}")
endif()
message(STATUS "${last_output}")
