// Extreme magnitudes: a file whose chi2 at its own estimate is not finite is rejected when it is read (at
// the first record that makes it so); a file with huge information on a satisfied edge is a valid problem
// that every engine solves to a finite chi2.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>

#include "loopbench/io/format.h"
#include "loopbench/engine/registry.h"
#include "loopbench/geometry/se2.h"
#include "loopbench/gn/gauss_newton.h"
#include "loopbench/io/g2o.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/input_error.h"

namespace loopbench {
namespace {

// ReadProblem in one format, called as the per-format readers are.
auto Reader(FileFormat format) {
  return [format](std::istream& in, const std::string& name, const ReadOptions& options, ReadSummary* summary) {
    return ReadProblem(in, name, format, options, summary);
  };
}

// The InputError a reader throws on `text` ("" when it reads).
template <typename Reader>
InputError ReadError(Reader read, const std::string& name, const std::string& text) {
  std::istringstream in(text);
  try {
    read(in, name, ReadOptions{}, nullptr);
  } catch (const InputError& e) {
    return e;
  }
  return InputError(name, -1, "read without error");
}

const char* kHugeMeasurement =
    "VERTEX_SE2 0 0 0 0\n"
    "VERTEX_SE2 1 1 0 0\n"
    "EDGE_SE2 0 1 1e300 0 0 1 0 0 1 0 1\n";

const char* kHugeCoordinates =
    "VERTEX_SE2 0 0 0 0\n"
    "VERTEX_SE2 1 1e155 0 0\n"
    "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n";

// Information 1e200 on edges the estimate satisfies exactly: chi2 0, a valid problem.
const char* kHugeInformation =
    "VERTEX_SE2 0 0 0 0\n"
    "VERTEX_SE2 1 1 0 0\n"
    "VERTEX_SE2 2 2 0 0\n"
    "EDGE_SE2 0 1 1 0 0 1e200 0 0 1e200 0 1e200\n"
    "EDGE_SE2 1 2 1 0 0 1 0 0 1 0 1\n";

// The same with a landmark and odometry only, for the landmark engines (the EKF).
const char* kHugeInformationLandmarks =
    "VERTEX_SE2 0 0 0 0\n"
    "VERTEX_SE2 1 1 0 0\n"
    "VERTEX_XY 10 2 1\n"
    "EDGE_SE2 0 1 1 0 0 1e200 0 0 1e200 0 1e200\n"
    "EDGE_SE2_XY 0 10 2 1 1 0 1\n"
    "EDGE_SE2_XY 1 10 1 1.1 1 0 1\n";

TEST(ExtremeValues, HugeMeasurementIsRejectedAtItsRecord) {
  const InputError e = ReadError(ReadG2o, "m.g2o", kHugeMeasurement);
  EXPECT_EQ(e.line(), 3);
  EXPECT_NE(e.reason().find("chi2 at the file's estimate is not finite"), std::string::npos) << e.what();
}

TEST(ExtremeValues, CoordinatesWhoseSquareOverflowsAreRejectedAtTheEdge) {
  const InputError e = ReadError(ReadG2o, "c.g2o", kHugeCoordinates);
  EXPECT_EQ(e.line(), 3);
  EXPECT_NE(e.reason().find("error (1e+155, 0, 0)"), std::string::npos) << e.what();
}

TEST(ExtremeValues, TotalThatOverflowsIsRejectedWhereItDoes) {
  // Each term is 1e308 (finite); their sum is not, from the second edge on.
  const InputError e = ReadError(ReadG2o, "t.g2o",
                                 "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nVERTEX_SE2 2 2 0 0\n"
                                 "EDGE_SE2 0 1 2 0 0 1e308 0 0 1 0 1\n"
                                 "EDGE_SE2 1 2 2 0 0 1e308 0 0 1 0 1\n");
  EXPECT_EQ(e.line(), 5);
  EXPECT_NE(e.reason().find("overflows at this record"), std::string::npos) << e.what();
}

TEST(ExtremeValues, EveryFormatChecksItsOwnEstimate) {
  EXPECT_EQ(
      ReadError(Reader(FileFormat::kToro), "m.graph", "VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1e300 0 0 1 0 1 1 0 0\n")
          .line(),
      3);
  // iSAM's estimate is its odometry: a huge odometry step is satisfied, a huge loop closure is not.
  EXPECT_EQ(ReadError(Reader(FileFormat::kIsam), "m.isam",
                      "ODOMETRY 0 1 1 0 0 1 0 0 1 0 1\nODOMETRY 1 2 1 0 0 1 0 0 1 0 1\n"
                      "EDGE2 0 2 1e300 0 0 1 0 0 1 0 1\n")
                .line(),
            3);
  // An edges-only g2o file: the estimate is composed along the spanning tree (0-1, 0-2), then checked.
  EXPECT_EQ(ReadError(ReadG2o, "e.g2o",
                      "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\nEDGE_SE2 0 2 1 0 0 1 0 0 1 0 1\n"
                      "EDGE_SE2 1 2 1e300 0 0 1 0 0 1 0 1\n")
                .line(),
            3);
}

TEST(ExtremeValues, HugeInformationOnASatisfiedEdgeIsValid) {
  std::istringstream in(kHugeInformation);
  const Problem2D p = ReadG2o(in, "i.g2o");
  EXPECT_EQ(Chi2(p), 0.0);
}

TEST(ExtremeValues, HugeInformationSolvesToAFiniteChi2WithEveryEngine) {
  int solved = 0;
  for (const EngineInfo& info : Engines()) {
    for (const char* text : {kHugeInformation, kHugeInformationLandmarks}) {
      std::istringstream in(text);
      Problem2D p = ReadG2o(in, "i.g2o");
      if (p.points.empty() ? !info.pose_graphs : !info.landmarks) continue;
      SCOPED_TRACE(info.name + (p.points.empty() ? " on the pose graph" : " on the landmark problem"));
      EngineOptions options;
      StoppingRule stopping;
      stopping.max_iterations = 20;
      options.SetStopping(stopping);
      const EngineSummary s = RunEngine(info.name, options, &p);
      EXPECT_TRUE(std::isfinite(s.initial_chi2));
      EXPECT_TRUE(std::isfinite(s.final_chi2));
      EXPECT_EQ(s.final_chi2, Chi2(p));
      ++solved;
    }
  }
  // At least ceres, sgd, treemap, gn and auto x2, gauss-seidel, mlr, ekf (engines that join the registry add
  // to this).
  EXPECT_GE(solved, 13);
}

// The registry's own check: an engine whose arithmetic overflows ends with an InputError naming the file
// and the engine, never a report with a NaN chi2. Here sgd spreads a step of 1e10 over an increment whose
// weight is 1e-300 (the satisfied edge's information): the step overflows.
TEST(ExtremeValues, NonFiniteResultIsAnErrorNotAReport) {
  std::istringstream in(
      "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\n"
      "EDGE_SE2 0 1 1 0 0 1e300 0 0 1e300 0 1e300\nEDGE_SE2 0 1 1e10 0 0 1 0 0 1 0 1\n");
  Problem2D p = ReadG2o(in, "i.g2o");
  try {
    RunEngine("sgd", EngineOptions{}, &p);
    ADD_FAILURE() << "sgd returned a report";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "i.g2o");
    EXPECT_NE(e.reason().find("engine 'sgd' left pose"), std::string::npos) << e.what();
  }
}

// The same files as the readers reject, given to every engine that takes them as a problem built in
// memory (no reader to stop them): each ends with an InputError naming the file, never a report.
TEST(ExtremeValues, EveryEngineRejectsAProblemWhoseChi2IsNotFinite) {
  int rejected = 0;
  for (const EngineInfo& info : Engines()) {
    if (!info.pose_graphs) continue;
    for (int which = 0; which < 2; ++which) {
      std::istringstream in("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n");
      Problem2D p = ReadG2o(in, "x.g2o");
      if (which == 0) p.edges[0].measurement = SE2(1e300, 0, 0);
      if (which == 1) p.poses[1].estimate = SE2(1e155, 0, 0);
      SCOPED_TRACE(info.name + (which == 0 ? ": measurement 1e300" : ": coordinates 1e155"));
      try {
        RunEngine(info.name, EngineOptions{}, &p);
        ADD_FAILURE() << "returned a report";
      } catch (const InputError& e) {
        EXPECT_EQ(e.file(), "x.g2o");
        ++rejected;
      }
    }
  }
  EXPECT_GE(rejected, 14);
}

// gn checks its start itself, before the registry does: a non-finite chi2 there is bad input at the record
// that makes it so (file:line, as the readers say it), not a refused argument.
TEST(ExtremeValues, GaussNewtonRejectsANonFiniteStartAtItsRecord) {
  std::istringstream in(
      "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nVERTEX_SE2 2 2 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n"
      "EDGE_SE2 1 2 1 0 0 1 0 0 1 0 1\n");
  Problem2D p = ReadG2o(in, "s.g2o");
  p.edges[1].measurement = SE2(1e300, 0, 0);
  try {
    SolveGaussNewton(GaussNewtonOptions{}, &p);
    ADD_FAILURE() << "gn returned a summary";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "s.g2o");
    EXPECT_EQ(e.line(), 5) << e.what();
  }
}

// Observation information 1e200 on one axis, seen twice (tests/corpus/engines): the EKF solves it.
TEST(ExtremeValues, HugeObservationInformationSolvesWithTheEkf) {
  std::istringstream in(
      "EDGE_SE2 0 1 1 0 0 10 2 1 1 0 1\nEDGE_SE2_XY 1 10 1 1 1 0 1e200\nEDGE_SE2_XY 1 10 1 1 1 0 1e200\n");
  Problem2D p = ReadG2o(in, "o.g2o");
  const EngineSummary s = RunEngine("ekf", EngineOptions{}, &p);
  EXPECT_TRUE(std::isfinite(s.final_chi2));
  EXPECT_EQ(s.final_chi2, Chi2(p));
  EXPECT_EQ(s.details.at("floored_blocks"), 1);
}

}  // namespace
}  // namespace loopbench
