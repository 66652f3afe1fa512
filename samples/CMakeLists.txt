# Sample programs that embed the runtime. Each lives in its own folder.
# envgen (random environments) comes first: searchsim links it.
add_subdirectory(envgen)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/searchsim/CMakeLists.txt)
  add_subdirectory(searchsim)
endif()
