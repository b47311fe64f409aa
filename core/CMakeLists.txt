# CHOLMOD for the gn engine (libsuitesparse-dev; cmake/FindCHOLMOD.cmake).
find_package(CHOLMOD REQUIRED)

# The sanitizer build (not the fuzz build) links core as a shared library: its ~60 test executables would
# otherwise each carry their own instrumented copy of it, about 11 GB of build tree in all.
if(LOOPBENCH_SANITIZE AND NOT LOOPBENCH_FUZZ)
  set(LOOPBENCH_CORE_TYPE SHARED)
else()
  set(LOOPBENCH_CORE_TYPE STATIC)
endif()
add_library(loopbench_core ${LOOPBENCH_CORE_TYPE}
  src/geometry/se2.cc
  src/model/input_error.cc
  src/model/problem2d.cc
  src/model/problem2d_builder.cc
  src/model/validate.cc
  src/model/residuals.cc
  src/model/chi2.cc
  src/model/initialise.cc
  src/model/iterative.cc
  src/model/step.cc
  src/model/quality.cc
  src/relax/gauss_seidel.cc
  src/relax/mlr.cc
  src/sgd/olson.cc
  src/sgd/constraint_store.cc
  src/sgd/sgd_common.cc
  src/sgd/state_spaces.cc
  src/sgd/prefix_tree.cc
  src/sgd/lumped.cc
  src/sgd/incremental.cc
  src/sgd/incremental_solve.cc
  src/treemap/backend.cc
  src/treemap/backend_public.cc
  src/treemap/backend_solve.cc
  src/treemap/backend_optimize.cc
  src/treemap/backend_join.cc
  src/treemap/backend_join_search.cc
  src/treemap/rotate_leaf.cc
  src/treemap/backend_memory.cc
  src/treemap/cost_model.cc
  src/treemap/linearize.cc
  src/treemap/slam2d_driver.cc
  src/treemap/slam2d_relinearize.cc
  src/treemap/slam2d_rotation.cc
  src/treemap/slam2d_revisits.cc
  src/treemap/solve.cc
  src/treemap/solve_json.cc
  src/ekf/ekf_slam2d.cc
  src/ekf/ekf_common.cc
  src/ekf/landmark_filter.cc
  src/cekf/cekf_slam2d.cc
  src/cekf/cekf_area.cc
  src/io/text_records.cc
  src/io/g2o.cc
  src/io/toro.cc
  src/io/isam.cc
  src/io/format.cc
  src/ceres/ground_truth.cc
  src/ceres/ground_truth_json.cc
  src/ceres/incremental_start.cc
  src/ceres/linear_solve.cc
  src/ceres/ceres_loader.cc
  src/module/module_loader.cc
  src/engine/registry.cc
  src/gn/cholmod_factor.cc
  src/gn/normal_equations.cc
  src/gn/gauss_newton.cc
  src/gn/auto.cc
)
add_library(loopbench::core ALIAS loopbench_core)
target_include_directories(loopbench_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(loopbench_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE CHOLMOD::CHOLMOD ${CMAKE_DL_LIBS})
loopbench_warnings(loopbench_core)

# Ceres lives in a module, libloopbench_ceres.so, that core dlopen()s on its first Ceres solve
# (src/ceres/ceres_module.h), so that programs and commands that never solve with Ceres (loopbench stats)
# do not load Ceres' dependency tree at start-up. loopbench_ceres_objects is its Ceres code, position-
# independent, also linked by the tests of its internals; the module compiles its own copy of the three
# model files that code calls, since it cannot see the executable's symbols.
add_library(loopbench_ceres_objects OBJECT src/ceres/cost_functions.cc src/ceres/ceres_module.cc)
set_target_properties(loopbench_ceres_objects PROPERTIES POSITION_INDEPENDENT_CODE ON
                                                         CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(loopbench_ceres_objects
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(loopbench_ceres_objects PUBLIC Ceres::ceres Eigen3::Eigen nlohmann_json::nlohmann_json)
loopbench_warnings(loopbench_ceres_objects)
add_library(loopbench_ceres MODULE src/model/residuals.cc src/model/problem2d.cc src/geometry/se2.cc)
set_target_properties(loopbench_ceres PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(loopbench_ceres PRIVATE loopbench_ceres_objects)
if(NOT LOOPBENCH_SANITIZE)
  target_link_options(loopbench_ceres PRIVATE -Wl,-z,defs)  # nothing left for the executable to supply
endif()
loopbench_warnings(loopbench_ceres)
# Where the build tree puts it (only the loader needs the path); every program that links core builds it.
set_source_files_properties(src/ceres/ceres_loader.cc PROPERTIES
  COMPILE_DEFINITIONS LOOPBENCH_CERES_MODULE_PATH="$<TARGET_FILE:loopbench_ceres>")
add_dependencies(loopbench_core loopbench_ceres)

# loopbench::report: provenance (report/*.h). The generated build_info.cc changes with every commit, so it
# lives here, not in core: a new commit recompiles that one file and relinks only the programs that link
# this library (those that record provenance). SHA-256 comes from Debian's libcrypto (libssl-dev), which
# sha256.cc dlopen()s on the first digest instead of linking it (its headers only), to keep it off start-up.
find_package(OpenSSL 3 REQUIRED)
add_library(loopbench_report STATIC src/report/provenance.cc src/report/sha256.cc ${LOOPBENCH_BUILD_INFO_CC})
add_dependencies(loopbench_report loopbench_build_info)
add_library(loopbench::report ALIAS loopbench_report)
target_include_directories(loopbench_report PRIVATE ${OPENSSL_INCLUDE_DIR})
target_link_libraries(loopbench_report PUBLIC loopbench::core PRIVATE ${CMAKE_DL_LIBS})
loopbench_warnings(loopbench_report)
