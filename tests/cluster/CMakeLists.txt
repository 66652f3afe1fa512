# The cluster engines on real tools (docs/cluster.md): GNU parallel (cluster:parallel) and a
# one-node Slurm that the test starts and stops itself (cluster:slurm). Both compare the merged
# shards with an unsharded bench, run for run (same_results.py). The Dask engine is tested from
# Python (tests/python/test_bench.py). All carry the label "cluster": `./run test --cluster` runs
# only them.
if(NOT TARGET searchsim)
  return()
endif()
find_program(DIFFEOMAP_GNU_PARALLEL parallel)
find_program(DIFFEOMAP_SLURMD slurmd PATHS /usr/sbin)
find_program(DIFFEOMAP_MUNGED munged PATHS /usr/sbin)

# cluster:NAME runs test_NAME.sh SEARCHSIM SOURCE_DIR WORK_DIR.
function(diffeomap_cluster_test name)
  add_test(NAME cluster:${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.sh $<TARGET_FILE:searchsim>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/test-output/cluster/${name})
  set(_test_env "${DIFFEOMAP_TEST_CACHE}" ${DIFFEOMAP_TEST_ENVIRONMENT})
  # DIFFEOMAP_TEST_ENVIRONMENT: the sanitizer pass (fontconfig's caches are not leaks)
  set_tests_properties(cluster:${name} PROPERTIES LABELS cluster TIMEOUT 180
                       ENVIRONMENT "${_test_env}")
endfunction()

if(DIFFEOMAP_GNU_PARALLEL)
  diffeomap_cluster_test(parallel)
else()
  message(STATUS "tests/cluster: GNU parallel not found, cluster:parallel not registered (apt-get install parallel)")
endif()

# Slurm's daemons start the jobs as their user: root only. The sanitizer pass skips it (the
# shards are plain `searchsim bench` runs, which its other tests cover; the Slurm plumbing is
# what this tests).
execute_process(COMMAND id -u OUTPUT_VARIABLE _uid OUTPUT_STRIP_TRAILING_WHITESPACE)
if(DIFFEOMAP_SLURMD AND DIFFEOMAP_MUNGED AND _uid STREQUAL "0" AND NOT DIFFEOMAP_SANITIZE)
  diffeomap_cluster_test(slurm)
else()
  message(STATUS "tests/cluster: cluster:slurm not registered (needs slurm-wlm, munge, root, no DIFFEOMAP_SANITIZE)")
endif()
