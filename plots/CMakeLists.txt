# loopbench::plots: map images. OSMesa (off-screen Mesa, libosmesa6-dev) draws, libpng writes. Only
# libOSMesa is linked for GL, never glvnd's libGL: both export the gl* entry points.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(PNG REQUIRED)

add_library(loopbench_plots STATIC
  src/renderer.cc
  src/osmesa_renderer.cc
  src/scene.cc
  src/png.cc
  src/floor_plan.cc
  src/frames.cc
  src/growing_map_frames.cc
)
add_library(loopbench::plots ALIAS loopbench_plots)
target_include_directories(loopbench_plots PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(loopbench_plots
  PUBLIC loopbench::core
  PRIVATE PkgConfig::OSMESA PNG::PNG nlohmann_json::nlohmann_json)
loopbench_warnings(loopbench_plots)
