# city: the benchmarks' own district generator (k buildings on a jittered lattice, issue 13),
# and citygen, which writes one as GeoJSON for the command-line tools.
add_library(city STATIC city.cpp)
target_include_directories(city PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(city PUBLIC diffeomap::formats)
target_compile_options(city PRIVATE -Wall -Wextra)
add_executable(citygen citygen.cpp)
target_link_libraries(citygen PRIVATE city)
