# libFuzzer targets (clang only): configured by `./run fuzz`, never part of the normal build.
#   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DDIFFEOMAP_FUZZ=ON
# Every library is instrumented (-fsanitize=fuzzer-no-link,address,undefined at the top level).
function(diffeomap_add_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

diffeomap_add_fuzzer(fuzz_environment fuzz_environment.cpp diffeomap::mapcompiler)
diffeomap_add_fuzzer(fuzz_scenario fuzz_scenario.cpp diffeomap::formats)
# Scenarios name their environment relative to themselves: parse as if beside the samples.
target_compile_definitions(fuzz_scenario PRIVATE DIFFEOMAP_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples")
diffeomap_add_fuzzer(fuzz_dmap fuzz_dmap.cpp diffeomap::formats)
diffeomap_add_fuzzer(fuzz_checkpoint fuzz_checkpoint.cpp diffeomap::runtime)
