#include "loopbench/io/format.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <sstream>
#include <string>

#include "loopbench/io/g2o.h"
#include "loopbench/model/input_error.h"
#include "loopbench/model/problem2d_builder.h"

namespace loopbench {
namespace {

std::uint64_t Bits(double v) { return std::bit_cast<std::uint64_t>(v); }

::testing::AssertionResult Contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

Problem2D Read(const std::string& text, const ReadOptions& options = {}, ReadSummary* summary = nullptr) {
  std::istringstream in(text);
  return ReadProblem(in, "test.graph", FileFormat::kToro, options, summary);
}

std::string ReadError(const std::string& text, const ReadOptions& options = {}) {
  std::istringstream in(text);
  try {
    ReadProblem(in, "bad.graph", FileFormat::kToro, options);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return "";
}

Matrix3 Anisotropic() {
  Matrix3 info;
  info << 2.0, 0.3, 0.1, 0.3, 5.0, -0.2, 0.1, -0.2, 9.0;
  return info;
}

// Same ids, estimates, measurements and information, bit for bit (pose-only problems).
void ExpectSamePoseGraph(const Problem2D& a, const Problem2D& b) {
  ASSERT_EQ(a.poses.size(), b.poses.size());
  ASSERT_EQ(a.edges.size(), b.edges.size());
  EXPECT_TRUE(b.points.empty());
  EXPECT_TRUE(b.observations.empty());
  for (const PoseVertex& v : a.poses) {
    const int j = b.FindPose(v.id);
    ASSERT_GE(j, 0) << "pose " << v.id;
    EXPECT_EQ(Bits(v.estimate.x()), Bits(b.poses[j].estimate.x()));
    EXPECT_EQ(Bits(v.estimate.y()), Bits(b.poses[j].estimate.y()));
    EXPECT_EQ(Bits(v.estimate.theta()), Bits(b.poses[j].estimate.theta()));
  }
  for (size_t e = 0; e < a.edges.size(); ++e) {
    const PoseEdge &ea = a.edges[e], &eb = b.edges[e];
    EXPECT_EQ(a.poses[ea.from].id, b.poses[eb.from].id);
    EXPECT_EQ(a.poses[ea.to].id, b.poses[eb.to].id);
    EXPECT_EQ(Bits(ea.measurement.x()), Bits(eb.measurement.x()));
    EXPECT_EQ(Bits(ea.measurement.y()), Bits(eb.measurement.y()));
    EXPECT_EQ(Bits(ea.measurement.theta()), Bits(eb.measurement.theta()));
    for (int i = 0; i < 9; ++i) EXPECT_EQ(Bits(ea.information(i)), Bits(eb.information(i))) << "edge " << e;
  }
}

Problem2D AwkwardPoseGraph() {
  Problem2DBuilder builder("awkward");
  builder.AddPose(5, SE2(0.1, 1.0 / 3.0, 7.0 * std::numbers::pi / 3.0), 0);
  builder.AddPose(2, SE2(std::sqrt(2.0), -1e-300, -0.0), 0);
  builder.AddPose(9, SE2(123456.789, std::exp(1.0), -4.0), 0);
  builder.AddEdge(5, 2, SE2(0.7, -0.3, 1.0 / 3.0), Anisotropic(), 0);
  builder.AddEdge(2, 9, SE2(1.1, 2.2, -3.3), Anisotropic() / 7.0, 0);
  builder.AddEdge(9, 5, SE2(-0.5, 0.25, 0.125), Anisotropic() * 3.0, 0);
  return std::move(builder).Build();
}

constexpr const char* kChain =
    "VERTEX2 0 0 0 0\n"
    "VERTEX2 1 1 0 0\n"
    "EDGE2 0 1 1 0 0 1 0 1 1 0 0\n";

TEST(ToroReader, ReadsBothTagSpellings) {
  const Problem2D p = Read(
      "VERTEX2 0 0 0 0\n"
      "VERTEX 1 1.5 -0.5 0.25\n"
      "VERTEX2 2 3 0 0\n"
      "EDGE2 0 1 1.5 -0.5 0.25 1 0 1 1 0 0\n"
      "EDGE 1 2 1 0 0 1 0 1 1 0 0\n");
  ASSERT_EQ(p.poses.size(), 3u);
  ASSERT_EQ(p.edges.size(), 2u);
  EXPECT_TRUE(p.points.empty());
  EXPECT_TRUE(p.fixed_poses.empty());
  const PoseVertex& v1 = p.poses[p.FindPose(1)];
  EXPECT_EQ(v1.estimate.x(), 1.5);
  EXPECT_EQ(v1.estimate.y(), -0.5);
  EXPECT_EQ(v1.estimate.theta(), 0.25);
  EXPECT_EQ(p.edges[0].measurement.theta(), 0.25);
  EXPECT_EQ(p.edges[0].information, Matrix3::Identity());
  EXPECT_EQ(p.poses[p.edges[1].from].id, 1);
  EXPECT_EQ(p.edges[1].line, 5);
}

TEST(ToroReader, ReadsAnisotropicInformationInToroOrder) {
  // I_xx I_xy I_yy I_tt I_xt I_yt = 2 0.3 5 9 0.1 -0.2 -> [v0 v1 v4; v1 v2 v5; v4 v5 v3].
  const Problem2D p = Read("VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 2 0.3 5 9 0.1 -0.2\n");
  const Matrix3& I = p.edges[0].information;
  EXPECT_EQ(I, Anisotropic());
  EXPECT_EQ(I(1, 1), 5.0);   // third value is I_yy, not g2o's I13
  EXPECT_EQ(I(2, 2), 9.0);   // fourth value is I_tt
  EXPECT_EQ(I(0, 2), 0.1);   // fifth value is I_xt
  EXPECT_EQ(I(2, 1), -0.2);  // sixth value is I_yt
}

TEST(ToroReader, RejectsZeroDiagonalAsLikelyG2oOrder) {
  // A g2o-order diagonal information (I11 0 0 I22 0 I33) read as TORO puts 0 into I_yy.
  const std::string msg = ReadError("VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 10 0 0 10 0 20\n");
  EXPECT_TRUE(Contains(msg, "bad.graph:3: EDGE2: information diagonal is zero"));
  EXPECT_TRUE(Contains(msg, "g2o order"));
}

TEST(ToroReader, KeepsEdgeDirectionAsWrittenWhenHigherIdComesFirst) {
  // Olson-style record (GTSAM examples/Data/w100.graph).
  const Problem2D p =
      Read("VERTEX2 0 0 0 0\nVERTEX2 1 -1 0 0\nEDGE2 1 0 -0.99879 0.0417574 -0.00818381 1 0 1 1 0 0\n");
  EXPECT_EQ(p.poses[p.edges[0].from].id, 1);
  EXPECT_EQ(p.poses[p.edges[0].to].id, 0);
  EXPECT_EQ(p.edges[0].measurement.x(), -0.99879);
}

TEST(ToroReader, AcceptsSparseIdsInAnyOrderWithVerticesAfterEdges) {
  const Problem2D p = Read(
      "EDGE2 500 20 1 0 0 1 0 1 1 0 0\n"
      "EDGE2 20 3 1 0 0 1 0 1 1 0 0\n"
      "VERTEX2 3 2 0 0\n"
      "VERTEX2 500 0 0 0\n"
      "VERTEX2 20 1 0 0\n");
  ASSERT_EQ(p.poses.size(), 3u);
  EXPECT_EQ(p.poses[p.FindPose(3)].estimate.x(), 2.0);
  EXPECT_EQ(p.poses[p.FindPose(20)].estimate.x(), 1.0);
  EXPECT_EQ(p.poses[p.edges[0].from].id, 500);
  EXPECT_EQ(p.poses[p.edges[1].to].id, 3);
}

TEST(ToroReader, SkipsCommentsAndCountsUnknownTagsIncludingEquiv) {
  ReadSummary summary;
  const Problem2D p = Read(
      "# TORO file\n"
      "VERTEX2 0 0 0 0 # origin\n"
      "\n"
      "VERTEX2 1 1 0 0\n"
      "EQUIV 0 1\n"
      "EDGE2 0 1 1 0 0 1 0 1 1 0 0   # odometry\n"
      "FIX 0\n",
      {}, &summary);
  EXPECT_EQ(p.edges.size(), 1u);
  EXPECT_TRUE(p.fixed_poses.empty());
  EXPECT_EQ(summary.lines, 7);
  EXPECT_EQ(summary.unknown_records, 2);
  EXPECT_EQ(summary.unknown_tags.at("EQUIV"), 1);
  EXPECT_EQ(summary.unknown_tags.at("FIX"), 1);
}

TEST(ToroReader, StrictModeRejectsUnknownTag) {
  ReadOptions strict;
  strict.strict = true;
  EXPECT_EQ(ReadError(std::string(kChain) + "EQUIV 0 1\n", strict),
            "bad.graph:4: unknown tag 'EQUIV' (strict mode)");
}

TEST(ToroReader, RejectsMalformedRecords) {
  EXPECT_EQ(ReadError(std::string(kChain) + "EDGE2 1 0 1 0 0 1 0\n"),
            "bad.graph:4: truncated EDGE2 record: expected 11 values after the tag, found 7");
  EXPECT_TRUE(Contains(ReadError("VERTEX2 0 0 0 0 7\n"), "bad.graph:1: extra values in VERTEX2 record"));
  EXPECT_EQ(ReadError(std::string(kChain) + "EDGE2 1 0 1 0 0 1 0 one 1 0 0\n"),
            "bad.graph:4: EDGE2: value 8 (I_yy) 'one' is not a number");
  EXPECT_EQ(ReadError(std::string(kChain) + "EDGE2 1 0 1 0 nan 1 0 1 1 0 0\n"),
            "bad.graph:4: EDGE2: value 5 (dtheta) is nan");
  EXPECT_EQ(ReadError("VERTEX2 0 inf 0 0\n"), "bad.graph:1: VERTEX2: value 2 (x) is inf");
  EXPECT_TRUE(Contains(ReadError("VERTEX 0.5 0 0 0\n"), "bad.graph:1: VERTEX: value 1 (id) '0.5' is not"));
}

TEST(ToroReader, RejectsInformationThatIsNotPositiveDefinite) {
  // I_xx=1 I_xy=2 I_yy=1: the x-y block has determinant -3.
  const std::string msg = ReadError("VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 1 2 1 1 0 0\n");
  EXPECT_TRUE(Contains(msg, "bad.graph:3:"));
  EXPECT_TRUE(Contains(msg, "positive definite"));
}

TEST(ToroReader, RejectsGraphErrors) {
  std::string msg = ReadError(std::string(kChain) + "EDGE2 1 7 1 0 0 1 0 1 1 0 0\n");
  EXPECT_TRUE(Contains(msg, "bad.graph:4:"));
  EXPECT_TRUE(Contains(msg, "does not exist"));
  msg = ReadError(std::string(kChain) + "VERTEX 0 1 1 0\n");
  EXPECT_TRUE(Contains(msg, "bad.graph:4:"));
  EXPECT_TRUE(Contains(msg, "duplicate"));
  msg = ReadError(std::string(kChain) + "VERTEX2 8 1 1 0\n");
  EXPECT_TRUE(Contains(msg, "bad.graph:4:"));
  EXPECT_TRUE(Contains(msg, "not connected"));
  msg = ReadError("# nothing here\n");
  EXPECT_TRUE(Contains(msg, "bad.graph: "));
  EXPECT_TRUE(Contains(msg, "no poses"));
}

TEST(ToroWriter, RoundTripIsBitExact) {
  const Problem2D original = AwkwardPoseGraph();
  std::stringstream text;
  WriteProblem(original, text, FileFormat::kToro);
  const Problem2D back = Read(text.str());
  ExpectSamePoseGraph(original, back);
  EXPECT_EQ(back.poses[0].id, 5);  // problem order
  EXPECT_GT(back.poses[0].estimate.theta(), std::numbers::pi);
}

TEST(ToroWriter, WritesInformationInToroOrder) {
  const Problem2D p = Read("VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 2 0.3 5 9 0.1 -0.2\n");
  std::ostringstream out;
  WriteProblem(p, out, FileFormat::kToro);
  EXPECT_EQ(out.str(), "VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 2 0.3 5 9 0.1 -0.2\n");
}

TEST(ToroWriter, FileRoundTrip) {
  const Problem2D original = AwkwardPoseGraph();
  const std::string path = ::testing::TempDir() + "toro_writer_round_trip.graph";
  WriteProblemFile(original, path, FileFormat::kToro);
  ExpectSamePoseGraph(original, ReadProblemFile(path, FileFormat::kToro));
}

TEST(ToroWriter, G2oToToroToG2oKeepsTheGraph) {
  const std::string g2o_text =
      "VERTEX_SE2 10 0 0 0\n"
      "VERTEX_SE2 11 1.0000000000000002 0.1 1.5707963267948966\n"
      "VERTEX_SE2 12 1.1 1.2 3.3\n"
      "EDGE_SE2 10 11 1 0.1 1.5707963267948966 2 0.3 0.1 5 -0.2 9\n"
      "EDGE_SE2 12 11 -1 0.2 -1.7 4 -0.5 0.25 3 0.125 7\n"
      "EDGE_SE2 10 12 0.3 0.4 3.3 1 0 0 1 0 1\n";
  std::istringstream in(g2o_text);
  const Problem2D from_g2o = ReadG2o(in, "original.g2o");
  std::stringstream toro;
  WriteProblem(from_g2o, toro, FileFormat::kToro);
  const Problem2D via_toro = Read(toro.str());
  ExpectSamePoseGraph(from_g2o, via_toro);
  std::ostringstream g2o_again;
  WriteG2o(via_toro, g2o_again);
  EXPECT_EQ(g2o_again.str(), g2o_text);
}

TEST(ToroWriter, RejectsLandmarks) {
  std::istringstream in("VERTEX_SE2 0 0 0 0\nVERTEX_XY 1 1 0\nEDGE_SE2_XY 0 1 1 0 1 0 1\n");
  const Problem2D with_point = ReadG2o(in, "points.g2o");
  std::ostringstream out;
  try {
    WriteProblem(with_point, out, FileFormat::kToro);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_TRUE(Contains(e.what(), "points.g2o: cannot write TORO"));
    EXPECT_TRUE(Contains(e.what(), "poses only"));
  }
}

}  // namespace
}  // namespace loopbench
