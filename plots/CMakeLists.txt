# loopbench::plots: map images. OSMesa (off-screen Mesa, libosmesa6-dev) draws, FreeType writes the text,
# libpng writes the files. The GL code is a module, libloopbench_osmesa.so, that OsmesaRenderer dlopen()s
# on its first image, so programs that never draw do not load libOSMesa and LLVM at start-up. Only
# libOSMesa is linked for GL, never glvnd's libGL: both export the gl* entry points.
option(LOOPBENCH_WITH_OSMESA "Build the OSMesa map renderer (off: render and --frames report it)" ON)
find_package(PNG REQUIRED)

add_library(loopbench_plots STATIC
  src/renderer.cc
  src/osmesa_renderer.cc
  src/scene.cc
  src/png.cc
  src/floor_plan.cc
  src/frames.cc
  src/growing_map_frames.cc
  src/map_text.cc
  src/text.cc
)
add_library(loopbench::plots ALIAS loopbench_plots)
target_include_directories(loopbench_plots PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(loopbench_plots
  PUBLIC loopbench::core
  PRIVATE PNG::PNG nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
loopbench_warnings(loopbench_plots)

# Text in the pixels: FreeType (libfreetype-dev) in its own module, libloopbench_text.so, loaded on the first
# text drawn; the font is Debian's DejaVu Sans (fonts-dejavu-core), found at run time (text.h).
find_package(Freetype REQUIRED)
add_library(loopbench_text MODULE src/text_module.cc)
set_target_properties(loopbench_text PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(loopbench_text PRIVATE Freetype::Freetype)
if(NOT LOOPBENCH_SANITIZE)
  target_link_options(loopbench_text PRIVATE -Wl,-z,defs)
endif()
loopbench_warnings(loopbench_text)
target_compile_definitions(loopbench_plots PRIVATE LOOPBENCH_TEXT_MODULE_PATH="$<TARGET_FILE:loopbench_text>")
add_dependencies(loopbench_plots loopbench_text)

if(LOOPBENCH_WITH_OSMESA)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
  # Plain C entry points only (src/osmesa_module.h); everything else hidden.
  add_library(loopbench_osmesa MODULE src/osmesa_module.cc)
  set_target_properties(loopbench_osmesa PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  target_link_libraries(loopbench_osmesa PRIVATE PkgConfig::OSMESA)
  if(NOT LOOPBENCH_SANITIZE)
    target_link_options(loopbench_osmesa PRIVATE -Wl,-z,defs)  # nothing left for the executable to supply
  endif()
  loopbench_warnings(loopbench_osmesa)
  # Where the build tree puts it; every program that links plots builds it first.
  target_compile_definitions(loopbench_plots PRIVATE LOOPBENCH_WITH_OSMESA=1
                                                     LOOPBENCH_OSMESA_MODULE_PATH="$<TARGET_FILE:loopbench_osmesa>")
  add_dependencies(loopbench_plots loopbench_osmesa)
else()
  target_compile_definitions(loopbench_plots PRIVATE LOOPBENCH_WITH_OSMESA=0)
endif()
