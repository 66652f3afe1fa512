# envgen — random environments (issue 12's acceptance tiers, `searchsim safety`'s suite) and the
# plain polygon geometry they share with searchsim's referee. No CGAL.
add_library(envgen STATIC
  shapes.cpp
  envgen.cpp
)
target_include_directories(envgen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(envgen PUBLIC diffeomap::formats PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(envgen PRIVATE -Wall -Wextra)

# acceptance — compiles a suite of random environments in-process and reports how many the
# compiler accepts (it links the CGAL-based compiler library, so only when that is built).
if(TARGET diffeomap::mapcompiler)
  find_package(CLI11 REQUIRED)
  find_package(Threads REQUIRED)
  add_executable(acceptance acceptance.cpp)
  target_link_libraries(acceptance PRIVATE envgen diffeomap::mapcompiler CLI11::CLI11
                        nlohmann_json::nlohmann_json Threads::Threads)
  target_compile_options(acceptance PRIVATE -Wall -Wextra)

  # cond_ratio — cond(Jφ) p99 against the puncture estimate on the samples and a fixed subset of
  # the acceptance tiers (issue 20; samples/envgen/cond_ratio.sh runs it on the fixed list).
  add_executable(cond_ratio cond_ratio.cpp)
  target_link_libraries(cond_ratio PRIVATE envgen diffeomap::mapcompiler CLI11::CLI11 Threads::Threads)
  target_compile_options(cond_ratio PRIVATE -Wall -Wextra)
endif()
