// The headline optima (README "Ceres ground truth on the public files"): Ceres from every start on the
// public M3500 and Intel pose graphs reaches chi2* = 137.913 and 215.830, to the digits stated. The files
// live outside the repository (LOOPBENCH_SHARED_DATA_DIR, set by tests/CMakeLists.txt); without them the
// tests skip.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/io/g2o.h"

namespace loopbench {
namespace {

// Half a unit in the last stated digit (137.913, 215.830).
constexpr double kStatedDigits = 5e-4;

// The best final chi2 of Ceres from every start ({file, odometry, tree, chordal}) on `name`, as
// `loopbench solve --engine ceres --init best` computes it; -1 when the file is absent.
double BestOptimum(const std::string& name) {
  const std::string path = std::string(LOOPBENCH_SHARED_DATA_DIR) + "/" + name;
  if (!std::filesystem::exists(path)) return -1.0;
  Problem2D problem = ReadG2oFile(path);
  GroundTruthOptions options;
  options.initialisations = GroundTruthOptions::Best();
  options.num_threads = 1;
  return SolveGroundTruth(options, &problem).best().final_chi2;
}

TEST(Optima, M3500ReachesTheStatedChi2) {
  const double chi2 = BestOptimum("input_M3500_g2o.g2o");
  if (chi2 < 0) GTEST_SKIP() << "input_M3500_g2o.g2o not in " << LOOPBENCH_SHARED_DATA_DIR;
  EXPECT_NEAR(chi2, 137.913, kStatedDigits);
}

TEST(Optima, IntelReachesTheStatedChi2) {
  const double chi2 = BestOptimum("input_INTEL_g2o.g2o");
  if (chi2 < 0) GTEST_SKIP() << "input_INTEL_g2o.g2o not in " << LOOPBENCH_SHARED_DATA_DIR;
  EXPECT_NEAR(chi2, 215.830, kStatedDigits);
}

}  // namespace
}  // namespace loopbench
