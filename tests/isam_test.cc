#include "loopbench/io/format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "loopbench/geometry/angles.h"
#include "loopbench/io/g2o.h"
#include "loopbench/model/input_error.h"

namespace loopbench {
namespace {

::testing::AssertionResult Contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

Problem2D Read(const std::string& text, const ReadOptions& options = {}, ReadSummary* summary = nullptr) {
  std::istringstream in(text);
  return ReadProblem(in, "test.isam", FileFormat::kIsam, options, summary);
}

std::string ReadError(const std::string& text, const ReadOptions& options = {}) {
  std::istringstream in(text);
  try {
    ReadProblem(in, "bad.isam", FileFormat::kIsam, options);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return "";
}

void ExpectPose(const Problem2D& p, VertexId id, double x, double y, double theta) {
  const int i = p.FindPose(id);
  ASSERT_GE(i, 0) << "pose " << id;
  const SE2& e = p.poses[i].estimate;
  EXPECT_NEAR(e.x(), x, 1e-12) << "pose " << id;
  EXPECT_NEAR(e.y(), y, 1e-12) << "pose " << id;
  EXPECT_NEAR(NormalizeAngle(e.theta() - theta), 0.0, 1e-12) << "pose " << id;
}

constexpr const char* kOdometry = "ODOMETRY 0 1 1 0 0 1 0 0 1 0 1\n";

TEST(IsamReader, ReadsSquareRootInformationAsRtR) {
  // R = [1 2 3; 0 4 5; 0 0 6] -> R^T R = [1 2 3; 2 20 26; 3 26 70].
  const Problem2D p = Read("ODOMETRY 0 1 1 0 0.5 1 2 3 4 5 6\n");
  ASSERT_EQ(p.edges.size(), 1u);
  Matrix3 expected;
  expected << 1, 2, 3, 2, 20, 26, 3, 26, 70;
  EXPECT_EQ(p.edges[0].information, expected);
  EXPECT_EQ(p.edges[0].information(1, 2), 26.0);
  EXPECT_EQ(p.edges[0].measurement.x(), 1.0);
  EXPECT_EQ(p.edges[0].measurement.theta(), 0.5);
  EXPECT_EQ(p.edges[0].line, 1);
}

TEST(IsamReader, ReadsLandmarksInTheirOwnIdSpace) {
  // R = [2 1; 0 3] -> R^T R = [4 2; 2 10]. Landmark 0 and pose 0 are different vertices.
  const Problem2D p = Read(std::string(kOdometry) + "LANDMARK 1 0 2 0.5 2 1 3\n");
  EXPECT_FALSE(p.shared_id_space);
  ASSERT_EQ(p.poses.size(), 2u);
  ASSERT_EQ(p.points.size(), 1u);
  ASSERT_EQ(p.observations.size(), 1u);
  const Observation& o = p.observations[0];
  EXPECT_EQ(p.poses[o.pose].id, 1);
  EXPECT_EQ(p.points[o.point].id, 0);
  EXPECT_EQ(o.measurement, Vector2(2, 0.5));
  Matrix2 expected;
  expected << 4, 2, 2, 10;
  EXPECT_EQ(o.information, expected);
  EXPECT_EQ(o.line, 2);
}

TEST(IsamReader, InitialisesPosesFromOdometryAndPointsFromFirstObservation) {
  // Three steps of (1, 0, pi/2) walk three corners of the unit square.
  const std::string step = " 1 0 1.5707963267948966 10 0 0 10 0 20\n";
  const Problem2D p = Read("ODOMETRY 0 1" + step + "ODOMETRY 1 2" + step + "ODOMETRY 2 3" + step +
                           "EDGE2 3 0 0 1 1.5707963267948966 10 0 0 10 0 20\n"
                           "LANDMARK 2 7 1 0 1 0 1\n");
  ASSERT_EQ(p.poses.size(), 4u);
  ExpectPose(p, 0, 0, 0, 0);
  ExpectPose(p, 1, 1, 0, std::numbers::pi / 2);
  ExpectPose(p, 2, 1, 1, std::numbers::pi);
  ExpectPose(p, 3, 0, 1, -std::numbers::pi / 2);
  // Pose 2 at (1, 1) facing -x sees the landmark 1 ahead: (0, 1).
  const Vector2& l = p.points[p.FindPoint(7)].estimate;
  EXPECT_NEAR(l.x(), 0.0, 1e-12);
  EXPECT_NEAR(l.y(), 1.0, 1e-12);
}

TEST(IsamReader, ToleratesParenthesesBracesAndCommas) {
  const Problem2D p = Read(
      "ODOMETRY 0 1 (1, 0, 0.5) {1, 2, 3, 4, 5, 6}\n"
      "LANDMARK 1 3 (2,0.5) {2,1,3}\n");
  ASSERT_EQ(p.edges.size(), 1u);
  EXPECT_EQ(p.edges[0].measurement.theta(), 0.5);
  EXPECT_EQ(p.edges[0].information(2, 2), 70.0);
  EXPECT_EQ(p.observations[0].information(1, 1), 10.0);
}

TEST(IsamReader, KeepsEdgeDirectionAsWrittenWhenHigherIdComesFirst) {
  const Problem2D p = Read("ODOMETRY 1 0 -1 0 0 1 0 0 1 0 1\n");
  EXPECT_EQ(p.poses[p.edges[0].from].id, 1);
  EXPECT_EQ(p.poses[p.edges[0].to].id, 0);
  ExpectPose(p, 1, 1, 0, 0);  // pose 0 is the gauge; pose 1 = pose 0 * z^-1
}

TEST(IsamReader, AcceptsSparseIdsInAnyOrder) {
  const Problem2D p = Read(
      "EDGE2 30 10 0 0 0 1 0 0 1 0 1\n"
      "ODOMETRY 10 20 1 0 0 1 0 0 1 0 1\n"
      "ODOMETRY 20 30 1 0 0 1 0 0 1 0 1\n");
  ASSERT_EQ(p.poses.size(), 3u);
  EXPECT_EQ(p.FindPose(0), -1);
  ExpectPose(p, 10, 0, 0, 0);
  ExpectPose(p, 20, 1, 0, 0);
  ExpectPose(p, 30, 2, 0, 0);
}

TEST(IsamReader, SkipsCommentsAndCountsUnknownTags) {
  ReadSummary summary;
  const Problem2D p = Read(
      "# iSAM file\n"
      "ODOMETRY 0 1 1 0 0 1 0 0 1 0 1 # first step\n"
      "\n"
      "POINT3 0 1 1 2 3\n"
      "EDGE3 0 1 1 2 3 0 0 0\n"
      "POINT3 0 2 1 2 3\n",
      {}, &summary);
  EXPECT_EQ(p.edges.size(), 1u);
  EXPECT_EQ(summary.lines, 6);
  EXPECT_EQ(summary.unknown_records, 3);
  EXPECT_EQ(summary.unknown_tags.at("POINT3"), 2);
  EXPECT_EQ(summary.unknown_tags.at("EDGE3"), 1);
  ReadOptions strict;
  strict.strict = true;
  EXPECT_EQ(ReadError(std::string(kOdometry) + "POINT3 0 1 1 2 3\n", strict),
            "bad.isam:2: unknown tag 'POINT3' (strict mode)");
}

TEST(IsamReader, RejectsMalformedRecords) {
  EXPECT_EQ(ReadError(std::string(kOdometry) + "ODOMETRY 1 2 1 0 0 1 0 0 1 0\n"),
            "bad.isam:2: truncated ODOMETRY record: expected 11 values after the tag, found 10");
  EXPECT_TRUE(Contains(ReadError(std::string(kOdometry) + "LANDMARK 1 2 1 0 1 0 1 1\n"),
                       "bad.isam:2: extra values in LANDMARK record: expected 7"));
  EXPECT_EQ(ReadError(std::string(kOdometry) + "LANDMARK 1 2 1 0 1 zero 1\n"),
            "bad.isam:2: LANDMARK: value 6 (sxy) 'zero' is not a number");
  EXPECT_EQ(ReadError("ODOMETRY 0 1 nan 0 0 1 0 0 1 0 1\n"), "bad.isam:1: ODOMETRY: value 3 (dx) is nan");
  EXPECT_EQ(ReadError("EDGE2 0 1 0 0 0 1 0 0 1 0 -inf\n"), "bad.isam:1: EDGE2: value 11 (stt) is -inf");
  EXPECT_TRUE(Contains(ReadError("ODOMETRY 0 1e3 1 0 0 1 0 0 1 0 1\n"), "bad.isam:1: ODOMETRY: value 2"));
}

TEST(IsamReader, RejectsSingularSquareRootInformation) {
  // syy = 0 makes R^T R singular.
  const std::string msg = ReadError(std::string(kOdometry) + "ODOMETRY 1 2 1 0 0 1 0 0 0 0 1\n");
  EXPECT_TRUE(Contains(msg, "bad.isam:2:"));
  EXPECT_TRUE(Contains(msg, "positive definite"));
}

TEST(IsamReader, RejectsGraphErrors) {
  // Pose 5 only sees landmark 0, which no other pose sees.
  // The created pose 5 takes the line of its first reference.
  std::string msg = ReadError(std::string(kOdometry) + "LANDMARK 5 0 1 0 1 0 1\n");
  EXPECT_TRUE(Contains(msg, "bad.isam:2: pose 5"));
  EXPECT_TRUE(Contains(msg, "not connected"));
  msg = ReadError("# no records\n");
  EXPECT_TRUE(Contains(msg, "bad.isam: "));
  EXPECT_TRUE(Contains(msg, "no poses"));
  msg = ReadError("ODOMETRY 4 4 1 0 0 1 0 0 1 0 1\n");
  EXPECT_TRUE(Contains(msg, "bad.isam:1:"));
}

TEST(IsamWriter, RoundTripKeepsTheGraph) {
  std::istringstream in(
      "VERTEX_SE2 0 0 0 0\n"
      "VERTEX_SE2 1 1 0 0\n"
      "VERTEX_SE2 2 2 0 0\n"
      "VERTEX_XY 3 2 1\n"
      "EDGE_SE2 0 1 1 0 0.25 2 0.3 0.1 5 -0.2 9\n"
      "EDGE_SE2 2 1 -1 0.1 0 4 -0.5 0.25 3 0.125 7\n"
      "EDGE_SE2 0 2 2 0 0.3 1 0 0 1 0 1\n"
      "EDGE_SE2_XY 2 3 0 1 3 -0.4 0.5\n");
  const Problem2D original = ReadG2o(in, "original.g2o");
  std::stringstream text;
  WriteProblem(original, text, FileFormat::kIsam);
  const std::string written = text.str();
  EXPECT_EQ(written.rfind("ODOMETRY 0 1 1 0 0.25 ", 0), 0u) << written;
  EXPECT_TRUE(Contains(written, "\nODOMETRY 2 1 -1 0.1 0 "));
  EXPECT_TRUE(Contains(written, "\nEDGE2 0 2 2 0 0.3 1 0 0 1 0 1\n"));
  EXPECT_TRUE(Contains(written, "\nLANDMARK 2 3 0 1 "));

  const Problem2D back = Read(written);
  ASSERT_EQ(back.poses.size(), original.poses.size());
  ASSERT_EQ(back.points.size(), 1u);
  ASSERT_EQ(back.edges.size(), original.edges.size());
  ASSERT_EQ(back.observations.size(), 1u);
  for (size_t e = 0; e < original.edges.size(); ++e) {
    const PoseEdge &a = original.edges[e], &b = back.edges[e];
    EXPECT_EQ(original.poses[a.from].id, back.poses[b.from].id);
    EXPECT_EQ(original.poses[a.to].id, back.poses[b.to].id);
    EXPECT_EQ(a.measurement.x(), b.measurement.x());
    EXPECT_EQ(a.measurement.y(), b.measurement.y());
    EXPECT_EQ(a.measurement.theta(), b.measurement.theta());
    EXPECT_LT((a.information - b.information).cwiseAbs().maxCoeff(), 1e-12) << "edge " << e;
  }
  const Observation &a = original.observations[0], &b = back.observations[0];
  EXPECT_EQ(original.points[a.point].id, back.points[b.point].id);
  EXPECT_EQ(a.measurement, b.measurement);
  EXPECT_LT((a.information - b.information).cwiseAbs().maxCoeff(), 1e-12);
  // iSAM has no vertex records: the poses are re-initialised by composing the odometry.
  ExpectPose(back, 1, 1, 0, 0.25);
}

TEST(IsamWriter, FileRoundTrip) {
  const Problem2D original = Read("ODOMETRY 0 1 1 0 0.5 1 2 3 4 5 6\nLANDMARK 1 0 2 0.5 2 1 3\n");
  const std::string path = ::testing::TempDir() + "isam_writer_round_trip.isam";
  WriteProblemFile(original, path, FileFormat::kIsam);
  const Problem2D back = ReadProblemFile(path, FileFormat::kIsam);
  EXPECT_LT((back.edges[0].information - original.edges[0].information).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((back.observations[0].information - original.observations[0].information).cwiseAbs().maxCoeff(),
            1e-12);
  ExpectPose(back, 1, 1, 0, 0.5);
}

}  // namespace
}  // namespace loopbench
