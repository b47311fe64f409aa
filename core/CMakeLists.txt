add_library(loopbench_core STATIC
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
  src/sgd/prefix_tree.cc
  src/sgd/lumped.cc
  src/treemap/backend.cc
  src/treemap/backend_public.cc
  src/treemap/backend_solve.cc
  src/treemap/backend_optimize.cc
  src/treemap/backend_join.cc
  src/treemap/backend_memory.cc
  src/treemap/cost_model.cc
  src/treemap/linearize.cc
  src/treemap/slam2d_driver.cc
  src/treemap/solve.cc
  src/treemap/solve_json.cc
  src/ekf/ekf_slam2d.cc
  src/io/text_records.cc
  src/io/g2o.cc
  src/io/toro.cc
  src/io/isam.cc
  src/io/format.cc
  src/ceres/cost_functions.cc
  src/ceres/ground_truth.cc
  src/ceres/ground_truth_json.cc
  src/ceres/linear_solve.cc
  src/engine/registry.cc
)
add_library(loopbench::core ALIAS loopbench_core)
target_include_directories(loopbench_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(loopbench_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE Ceres::ceres)
loopbench_warnings(loopbench_core)

# loopbench::report: provenance (report/*.h). The generated build_info.cc changes with every commit, so it
# lives here, not in core: a new commit recompiles that one file and relinks only the programs that link
# this library (those that record provenance). SHA-256 comes from Debian's libcrypto (libssl-dev).
find_package(OpenSSL 3 REQUIRED)
add_library(loopbench_report STATIC src/report/provenance.cc src/report/sha256.cc ${LOOPBENCH_BUILD_INFO_CC})
add_dependencies(loopbench_report loopbench_build_info)
add_library(loopbench::report ALIAS loopbench_report)
target_link_libraries(loopbench_report PUBLIC loopbench::core PRIVATE OpenSSL::Crypto)
loopbench_warnings(loopbench_report)
