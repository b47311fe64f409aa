# loopbench_experiment(NAME SOURCES ... [LIBS ...]): the experiment as a library loopbench::NAME (tests call
# its Run() directly) and a thin executable NAME from NAME/main.cc that parses the command line.
function(loopbench_experiment name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_library(loopbench_${name} STATIC ${ARG_SOURCES})
  add_library(loopbench::${name} ALIAS loopbench_${name})
  target_include_directories(loopbench_${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
  target_link_libraries(loopbench_${name} PUBLIC loopbench::core loopbench::report loopbench::sim
                                                 loopbench::experiments_common ${ARG_LIBS})
  loopbench_warnings(loopbench_${name})
  add_executable(${name} main.cc)
  target_link_libraries(${name} PRIVATE loopbench::${name} CLI11::CLI11)
  loopbench_warnings(${name})
endfunction()

add_subdirectory(common)
add_subdirectory(olson2006)
add_subdirectory(olson2007)
add_subdirectory(figures)
add_subdirectory(treemap_building)
add_subdirectory(complexity)
add_subdirectory(million_loop)
