#include "loopbench/io/g2o.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <string>

#include "loopbench/model/chi2.h"
#include "loopbench/model/initialise.h"
#include "loopbench/model/input_error.h"
#include "loopbench/model/problem2d_builder.h"
#include "loopbench/sim/small_world.h"

namespace loopbench {
namespace {

std::uint64_t Bits(double v) { return std::bit_cast<std::uint64_t>(v); }

::testing::AssertionResult Contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

Problem2D Read(const std::string& text, const ReadOptions& options = {}, ReadSummary* summary = nullptr) {
  std::istringstream in(text);
  return ReadG2o(in, "test.g2o", options, summary);
}

// The what() of the InputError that reading `text` as "bad.g2o" throws ("" and a failure if none).
std::string ReadError(const std::string& text, const ReadOptions& options = {}) {
  std::istringstream in(text);
  try {
    ReadG2o(in, "bad.g2o", options);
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

// Same ids, estimates, measurements and information, bit for bit.
void ExpectSameGraph(const Problem2D& a, const Problem2D& b) {
  ASSERT_EQ(a.poses.size(), b.poses.size());
  ASSERT_EQ(a.points.size(), b.points.size());
  ASSERT_EQ(a.edges.size(), b.edges.size());
  ASSERT_EQ(a.observations.size(), b.observations.size());
  for (const PoseVertex& v : a.poses) {
    const int j = b.FindPose(v.id);
    ASSERT_GE(j, 0) << "pose " << v.id;
    EXPECT_EQ(Bits(v.estimate.x()), Bits(b.poses[j].estimate.x()));
    EXPECT_EQ(Bits(v.estimate.y()), Bits(b.poses[j].estimate.y()));
    EXPECT_EQ(Bits(v.estimate.theta()), Bits(b.poses[j].estimate.theta()));
  }
  for (const PointVertex& v : a.points) {
    const int j = b.FindPoint(v.id);
    ASSERT_GE(j, 0) << "point " << v.id;
    EXPECT_EQ(Bits(v.estimate.x()), Bits(b.points[j].estimate.x()));
    EXPECT_EQ(Bits(v.estimate.y()), Bits(b.points[j].estimate.y()));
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
  for (size_t o = 0; o < a.observations.size(); ++o) {
    const Observation &oa = a.observations[o], &ob = b.observations[o];
    EXPECT_EQ(a.poses[oa.pose].id, b.poses[ob.pose].id);
    EXPECT_EQ(a.points[oa.point].id, b.points[ob.point].id);
    EXPECT_EQ(Bits(oa.measurement.x()), Bits(ob.measurement.x()));
    EXPECT_EQ(Bits(oa.measurement.y()), Bits(ob.measurement.y()));
    for (int i = 0; i < 4; ++i) EXPECT_EQ(Bits(oa.information(i)), Bits(ob.information(i)));
  }
  std::set<VertexId> fixed_a, fixed_b;
  for (int i : a.fixed_poses) fixed_a.insert(a.poses[i].id);
  for (int i : a.fixed_points) fixed_a.insert(a.points[i].id);
  for (int i : b.fixed_poses) fixed_b.insert(b.poses[i].id);
  for (int i : b.fixed_points) fixed_b.insert(b.points[i].id);
  EXPECT_EQ(fixed_a, fixed_b);
}

// Values that only a 17-digit (or shortest round-trip) writer preserves; theta beyond pi stays unwrapped.
Problem2D AwkwardProblem() {
  Problem2DBuilder builder("awkward");
  builder.AddPose(40, SE2(0.1, 1.0 / 3.0, 7.0 * std::numbers::pi / 3.0), 0);
  builder.AddPose(7, SE2(std::sqrt(2.0), -1e-300, -0.0), 0);
  builder.AddPose(12, SE2(123456.789, std::exp(1.0), -4.0), 0);
  builder.AddPoint(100, Vector2(std::numbers::pi, -2.0 / 7.0), 0);
  builder.AddEdge(40, 7, SE2(0.7, -0.3, 1.0 / 3.0), Anisotropic(), 0);
  builder.AddEdge(7, 12, SE2(1.1, 2.2, -3.3), Anisotropic() * 1.0 / 7.0, 0);
  Matrix2 info2;
  info2 << 3.0, -0.4, -0.4, 1.0 / 3.0;
  builder.AddObservation(12, 100, Vector2(0.01, 5e-7), info2, 0);
  builder.Fix(40, 0);
  return std::move(builder).Build();
}

constexpr const char* kAnisotropicChain =
    "VERTEX_SE2 0 0 0 0\n"
    "VERTEX_SE2 1 1 0 0\n"
    "EDGE_SE2 0 1 1 0 0 2 0.3 0.1 5 -0.2 9\n";

constexpr const char* kChain =
    "VERTEX_SE2 0 0 0 0\n"
    "VERTEX_SE2 1 1 0 0\n"
    "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n";

TEST(G2oReader, ReadsEveryTag) {
  const Problem2D p = Read(
      "VERTEX_SE2 0 0 0 0\n"
      "VERTEX_SE2 1 1.5 -0.5 0.25\n"
      "VERTEX_XY 2 3 4\n"
      "EDGE_SE2 0 1 1.5 -0.5 0.25 2 0.3 0.1 5 -0.2 9\n"
      "EDGE_SE2_XY 1 2 0.5 0.75 4 0.5 3\n"
      "FIX 0\n");
  EXPECT_EQ(p.source, "test.g2o");
  ASSERT_EQ(p.poses.size(), 2u);
  ASSERT_EQ(p.points.size(), 1u);
  ASSERT_EQ(p.edges.size(), 1u);
  ASSERT_EQ(p.observations.size(), 1u);
  const PoseVertex& v1 = p.poses[p.FindPose(1)];
  EXPECT_EQ(v1.estimate.x(), 1.5);
  EXPECT_EQ(v1.estimate.y(), -0.5);
  EXPECT_EQ(v1.estimate.theta(), 0.25);
  EXPECT_EQ(v1.line, 2);
  EXPECT_EQ(p.points[0].id, 2);
  EXPECT_EQ(p.points[0].estimate, Vector2(3, 4));
  const PoseEdge& e = p.edges[0];
  EXPECT_EQ(p.poses[e.from].id, 0);
  EXPECT_EQ(p.poses[e.to].id, 1);
  EXPECT_EQ(e.measurement.x(), 1.5);
  EXPECT_EQ(e.measurement.theta(), 0.25);
  EXPECT_EQ(e.information, Anisotropic());
  EXPECT_EQ(e.line, 4);
  const Observation& o = p.observations[0];
  EXPECT_EQ(p.poses[o.pose].id, 1);
  EXPECT_EQ(p.points[o.point].id, 2);
  EXPECT_EQ(o.measurement, Vector2(0.5, 0.75));
  Matrix2 info2;
  info2 << 4, 0.5, 0.5, 3;
  EXPECT_EQ(o.information, info2);
  ASSERT_EQ(p.fixed_poses.size(), 1u);
  EXPECT_EQ(p.poses[p.fixed_poses[0]].id, 0);
  EXPECT_TRUE(p.fixed_points.empty());
  EXPECT_TRUE(p.shared_id_space);
}

TEST(G2oReader, ReadsAnisotropicInformationInRowMajorOrder) {
  // I11 I12 I13 I22 I23 I33 = 2 0.3 0.1 5 -0.2 9: I13 (x-theta) is 0.1, I22 (y-y) is 5.
  const Problem2D p = Read(kAnisotropicChain);
  const Matrix3& I = p.edges[0].information;
  EXPECT_EQ(I(0, 0), 2.0);
  EXPECT_EQ(I(0, 1), 0.3);
  EXPECT_EQ(I(0, 2), 0.1);
  EXPECT_EQ(I(2, 0), 0.1);
  EXPECT_EQ(I(1, 1), 5.0);
  EXPECT_EQ(I(1, 2), -0.2);
  EXPECT_EQ(I(2, 1), -0.2);
  EXPECT_EQ(I(2, 2), 9.0);
}

TEST(G2oReader, KeepsEdgeDirectionAsWrittenWhenHigherIdComesFirst) {
  const Problem2D p = Read("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 1 0 -1 0 0 1 0 0 1 0 1\n");
  EXPECT_EQ(p.poses[p.edges[0].from].id, 1);
  EXPECT_EQ(p.poses[p.edges[0].to].id, 0);
  EXPECT_EQ(p.edges[0].measurement.x(), -1.0);
}

TEST(G2oReader, AcceptsSparseIdsInAnyOrderWithVerticesAfterEdges) {
  const Problem2D p = Read(
      "EDGE_SE2 1000 3 1 0 0 1 0 0 1 0 1\n"
      "EDGE_SE2 3 77 1 0 0 1 0 0 1 0 1\n"
      "EDGE_SE2_XY 77 5 1 1 1 0 1\n"
      "VERTEX_SE2 77 2 0 0\n"
      "VERTEX_XY 5 3 1\n"
      "VERTEX_SE2 1000 0 0 0\n"
      "VERTEX_SE2 3 1 0 0\n");
  ASSERT_EQ(p.poses.size(), 3u);
  EXPECT_EQ(p.poses[p.FindPose(77)].estimate.x(), 2.0);
  EXPECT_EQ(p.poses[p.FindPose(3)].estimate.x(), 1.0);
  EXPECT_EQ(p.points[p.FindPoint(5)].estimate, Vector2(3, 1));
  EXPECT_EQ(p.poses[p.edges[0].from].id, 1000);
  EXPECT_EQ(p.poses[p.edges[1].to].id, 77);
  EXPECT_EQ(p.FindPose(4), -1);
}

TEST(G2oReader, SkipsCommentsBlankLinesAndTrailingComments) {
  ReadSummary summary;
  const Problem2D p = Read(
      "# header\n"
      "\n"
      "   # indented comment\n"
      "VERTEX_SE2 0 0 0 0   # the origin\n"
      "\t\r\n"
      "VERTEX_SE2 1 1 0 0\r\n"
      "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1 #odometry 1 2 3\n"
      "#EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n",
      {}, &summary);
  EXPECT_EQ(p.poses.size(), 2u);
  EXPECT_EQ(p.edges.size(), 1u);
  EXPECT_EQ(p.edges[0].line, 7);
  EXPECT_EQ(summary.lines, 8);
  EXPECT_EQ(summary.unknown_records, 0);
}

TEST(G2oReader, AcceptsByteOrderMarkLeadingPlusAndExponents) {
  const Problem2D p = Read(
      "\xEF\xBB\xBFVERTEX_SE2 +0 0 0 0\nVERTEX_SE2 1 +1.5e0 -2E-1 .5\n"
      "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n");
  EXPECT_EQ(p.poses[p.FindPose(1)].estimate.x(), 1.5);
  EXPECT_EQ(p.poses[p.FindPose(1)].estimate.y(), -0.2);
  EXPECT_EQ(p.poses[p.FindPose(1)].estimate.theta(), 0.5);
  EXPECT_TRUE(Contains(ReadError("VERTEX_SE2 0 0x10 0 0\n"), "'0x10' is not a number"));
  EXPECT_TRUE(Contains(ReadError("VERTEX_SE2 0 +-1 0 0\n"), "'+-1' is not a number"));
}

TEST(G2oReader, CountsUnknownTags) {
  ReadSummary summary;
  const Problem2D p = Read(std::string(kChain) +
                               "EDGE_PRIOR_SE2 0 0 0 0 1 0 0 1 0 1\n"
                               "PARAMS_SE2OFFSET 0 0 0 0\n"
                               "EDGE_PRIOR_SE2 1 0 0 0 1 0 0 1 0 1\n",
                           {}, &summary);
  EXPECT_EQ(p.edges.size(), 1u);
  EXPECT_EQ(summary.lines, 6);
  EXPECT_EQ(summary.unknown_records, 3);
  EXPECT_EQ(summary.unknown_tags.at("EDGE_PRIOR_SE2"), 2);
  EXPECT_EQ(summary.unknown_tags.at("PARAMS_SE2OFFSET"), 1);
}

TEST(G2oReader, StrictModeRejectsUnknownTag) {
  ReadOptions strict;
  strict.strict = true;
  EXPECT_EQ(ReadError(std::string(kChain) + "EDGE_FOO 1 2\n", strict),
            "bad.g2o:4: unknown tag 'EDGE_FOO' (strict mode)");
}

TEST(G2oReader, RejectsTruncatedRecord) {
  EXPECT_EQ(ReadError(std::string(kChain) + "EDGE_SE2 1 0 1 0 0 1 0\n"),
            "bad.g2o:4: truncated EDGE_SE2 record: expected 11 values after the tag, found 7");
}

TEST(G2oReader, RejectsExtraValues) {
  const std::string msg = ReadError("VERTEX_SE2 0 0 0 0 0\n");
  EXPECT_TRUE(Contains(msg, "bad.g2o:1: extra values in VERTEX_SE2 record: expected 4"));
}

TEST(G2oReader, RejectsNonNumber) {
  EXPECT_EQ(ReadError(std::string(kChain) + "EDGE_SE2 1 0 1 abc 0 1 0 0 1 0 1\n"),
            "bad.g2o:4: EDGE_SE2: value 4 (dy) 'abc' is not a number");
  EXPECT_TRUE(Contains(ReadError("VERTEX_SE2 0 1.5x 0 0\n"), "bad.g2o:1: VERTEX_SE2: value 2 (x) '1.5x'"));
}

TEST(G2oReader, RejectsNanAndInfinity) {
  EXPECT_EQ(ReadError(std::string(kChain) + "EDGE_SE2 1 0 1 0 0 nan 0 0 1 0 1\n"),
            "bad.g2o:4: EDGE_SE2: value 6 (I11) is nan");
  EXPECT_TRUE(Contains(ReadError("VERTEX_SE2 0 0 -inf 0\n"), "bad.g2o:1: VERTEX_SE2: value 3 (y) is -inf"));
  EXPECT_TRUE(Contains(ReadError("VERTEX_XY 0 1e400 0\n"), "bad.g2o:1: VERTEX_XY: value 2 (x) '1e400'"));
}

TEST(G2oReader, RejectsBadIds) {
  EXPECT_TRUE(
      Contains(ReadError("VERTEX_SE2 1.5 0 0 0\n"), "bad.g2o:1: VERTEX_SE2: value 1 (id) '1.5' is not"));
  EXPECT_TRUE(Contains(ReadError("VERTEX_SE2 99999999999999999999 0 0 0\n"), "out of range"));
  EXPECT_TRUE(Contains(ReadError(std::string(kChain) + "FIX\n"), "bad.g2o:4: truncated FIX record"));
  EXPECT_TRUE(Contains(ReadError(std::string(kChain) + "FIX 0 x\n"), "bad.g2o:4: FIX: value 2 (id) 'x'"));
}

TEST(G2oReader, RejectsInformationThatIsNotPositiveDefinite) {
  const std::string msg = ReadError(std::string(kChain) + "VERTEX_XY 5 0 0\nEDGE_SE2_XY 0 5 1 1 1 2 1\n");
  EXPECT_TRUE(Contains(msg, "bad.g2o:5:"));
  EXPECT_TRUE(Contains(msg, "positive definite"));
}

TEST(G2oReader, RejectsEdgeToMissingVertex) {
  const std::string msg = ReadError(std::string(kChain) + "EDGE_SE2 1 9 1 0 0 1 0 0 1 0 1\n");
  EXPECT_TRUE(Contains(msg, "bad.g2o:4:"));
  EXPECT_TRUE(Contains(msg, "does not exist"));
}

TEST(G2oReader, RejectsDuplicatePoseId) {
  const std::string msg = ReadError(std::string(kChain) + "VERTEX_SE2 1 5 5 0\n");
  EXPECT_TRUE(Contains(msg, "bad.g2o:4:"));
  EXPECT_TRUE(Contains(msg, "duplicate"));
}

TEST(G2oReader, RejectsPointIdThatIsAlsoAPoseId) {
  const std::string msg = ReadError(std::string(kChain) + "VERTEX_XY 1 5 5\n");
  EXPECT_TRUE(Contains(msg, "bad.g2o:4:"));
  EXPECT_TRUE(Contains(msg, "duplicate"));
}

TEST(G2oReader, RejectsDisconnectedPose) {
  const std::string msg = ReadError(std::string(kChain) + "VERTEX_SE2 2 5 5 0\n");
  EXPECT_TRUE(Contains(msg, "bad.g2o:4:"));
  EXPECT_TRUE(Contains(msg, "not connected"));
}

TEST(G2oReader, RejectsFixOfUnknownId) {
  const std::string msg = ReadError(std::string(kChain) + "FIX 0 42\n");
  EXPECT_TRUE(Contains(msg, "bad.g2o:4:"));
  EXPECT_TRUE(Contains(msg, "does not exist"));
}

TEST(G2oReader, RejectsFileWithoutPoses) {
  EXPECT_TRUE(Contains(ReadError(""), "bad.g2o: "));
  EXPECT_TRUE(Contains(ReadError(""), "no poses"));
  EXPECT_TRUE(Contains(ReadError("# only a comment\n\n"), "no poses"));
}

TEST(G2oReader, FileReaderNamesThePath) {
  const std::string path = ::testing::TempDir() + "g2o_reader_names_path.g2o";
  {
    std::ofstream out(path);
    out << kChain << "VERTEX_SE2 1 0 0 0\n";
  }
  try {
    ReadG2oFile(path);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 4);
    EXPECT_TRUE(Contains(e.what(), path + ":4:"));
  }
  try {
    ReadG2oFile(path + ".missing");
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_TRUE(Contains(e.what(), "cannot open file: No such file or directory"));
  }
}

// Edges only (SE-Sync's layout): a loop 0-1-2-0 with one edge written backwards, a pose 3 hanging off 2 by
// an edge written from 3, and a landmark 10 seen from 1 and 3.
constexpr const char* kEdgesOnly =
    "EDGE_SE2 0 1 1 0 0.5 1 0 0 1 0 1\n"
    "EDGE_SE2 2 1 -0.4 0.9 -0.6 1 0 0 1 0 1\n"
    "EDGE_SE2 2 0 0.1 -1.2 2.0 1 0 0 1 0 1\n"
    "EDGE_SE2 3 2 0.5 0.2 -0.1 2 0.3 0.1 5 -0.2 9\n"
    "EDGE_SE2_XY 1 10 2 1 1 0 1\n"
    "EDGE_SE2_XY 3 10 1 -1 1 0 1\n";

TEST(G2oReader, CreatesVerticesOfEdgesOnlyFileAlongSpanningTree) {
  ReadSummary summary;
  const Problem2D p = Read(kEdgesOnly, {}, &summary);
  EXPECT_TRUE(summary.vertices_from_edges);
  ASSERT_EQ(p.poses.size(), 4u);
  ASSERT_EQ(p.points.size(), 1u);
  EXPECT_EQ(p.poses[p.FindPose(3)].line, 4);  // a created vertex takes the line of its first reference
  // Breadth first from pose 0 in edge order: 1 over the first edge, 2 over the third (backwards), then 3.
  const SE2 x0 = p.poses[p.FindPose(0)].estimate;
  EXPECT_EQ(x0.translation(), Vector2::Zero());
  EXPECT_EQ(x0.theta(), 0.0);
  const SE2 x1 = SE2(1, 0, 0.5);
  const SE2 x2 = Inverse(SE2(0.1, -1.2, 2.0));
  const SE2 x3 = x2 * Inverse(SE2(0.5, 0.2, -0.1));
  for (const auto& [id, expected] : {std::pair<VertexId, SE2>{1, x1}, {2, x2}, {3, x3}}) {
    const SE2& x = p.poses[p.FindPose(id)].estimate;
    EXPECT_NEAR(x.x(), expected.x(), 1e-12) << "pose " << id;
    EXPECT_NEAR(x.y(), expected.y(), 1e-12) << "pose " << id;
    EXPECT_NEAR(x.theta(), expected.theta(), 1e-12) << "pose " << id;
  }
  const Vector2 l = p.points[p.FindPoint(10)].estimate;  // from its first observation, by pose 1
  EXPECT_NEAR(l.x(), (x1 * SE2(2, 1, 0)).x(), 1e-12);
  EXPECT_NEAR(l.y(), (x1 * SE2(2, 1, 0)).y(), 1e-12);
}

TEST(G2oReader, EdgesOnlyFileRoundTripsAsFileWithTreeVertices) {
  const Problem2D edges_only = Read(kEdgesOnly);
  std::stringstream with_vertices;
  WriteG2o(edges_only, with_vertices);
  EXPECT_TRUE(Contains(with_vertices.str(), "VERTEX_SE2 3 "));
  EXPECT_TRUE(Contains(with_vertices.str(), "VERTEX_XY 10 "));
  ReadSummary summary;
  const Problem2D back = Read(with_vertices.str(), {}, &summary);
  EXPECT_FALSE(summary.vertices_from_edges);
  ExpectSameGraph(edges_only, back);
}

// Drops every VERTEX_SE2 / VERTEX_XY line of a g2o text.
std::string WithoutVertices(const std::string& text) {
  std::istringstream in(text);
  std::string out, line;
  while (std::getline(in, line)) {
    if (line.rfind("VERTEX_", 0) != 0) out += line + "\n";
  }
  return out;
}

TEST(G2oReader, EdgesOnlyWorldMatchesTreeInitialisationWithFiniteChi2) {
  SmallWorldOptions options;
  options.poses = 300;
  options.landmarks = 40;
  Problem2D world = GenerateSmallWorld(options).problem;
  std::stringstream text;
  WriteG2o(world, text);
  const Problem2D edges_only = Read(WithoutVertices(text.str()));
  Problem2D tree = Read(text.str());
  ASSERT_EQ(tree.poses[tree.PosesById().front()].estimate.translation(), Vector2::Zero());
  ASSERT_EQ(tree.poses[tree.PosesById().front()].estimate.theta(), 0.0);
  Initialise(Initialisation::kTree, &tree);
  ExpectSameGraph(tree, edges_only);
  const double chi2 = Chi2(edges_only);
  EXPECT_TRUE(std::isfinite(chi2)) << chi2;
  EXPECT_GT(chi2, 0.0);
}

TEST(G2oReader, RejectsDisconnectedEdgesOnlyFile) {
  const std::string msg = ReadError(
      "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n"
      "EDGE_SE2 2 3 1 0 0 1 0 0 1 0 1\n");
  EXPECT_TRUE(Contains(msg, "bad.g2o:2:"));
  EXPECT_TRUE(Contains(msg, "pose 2 is not connected to the anchor (pose 0)"));
}

TEST(G2oReader, RejectsEdgesOnlyPoseReachedOnlyThroughLandmarks) {
  const std::string msg = ReadError(
      "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n"
      "EDGE_SE2_XY 1 10 1 1 1 0 1\n"
      "EDGE_SE2_XY 7 10 1 1 1 0 1\n");
  EXPECT_TRUE(Contains(msg, "bad.g2o:3:"));
  EXPECT_TRUE(Contains(msg, "pose 7 is not reached from pose 0 through EDGE_SE2 records"));
}

TEST(G2oReader, RejectsEdgesOnlyLandmarkIdThatIsAPoseId) {
  const std::string msg = ReadError("EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\nEDGE_SE2_XY 0 1 1 1 1 0 1\n");
  EXPECT_TRUE(Contains(msg, "bad.g2o:2:"));
  EXPECT_TRUE(Contains(msg, "1 is a pose"));
}

TEST(G2oReader, RejectsUndeclaredPoseWhenFileHasOnlyPointVertices) {
  const std::string msg = ReadError("VERTEX_XY 5 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n");
  EXPECT_TRUE(Contains(msg, "bad.g2o:2:"));
  EXPECT_TRUE(Contains(msg, "does not exist"));
}

TEST(G2oWriter, RoundTripIsBitExact) {
  const Problem2D original = AwkwardProblem();
  std::stringstream text;
  WriteG2o(original, text);
  const Problem2D back = Read(text.str());
  ExpectSameGraph(original, back);
  // Written in problem order, theta not wrapped.
  EXPECT_EQ(back.poses[0].id, 40);
  EXPECT_GT(back.poses[0].estimate.theta(), std::numbers::pi);
}

TEST(G2oWriter, WritesInformationInRowMajorUpperTriangleOrder) {
  const Problem2D p = Read(kAnisotropicChain);
  std::ostringstream out;
  WriteG2o(p, out);
  EXPECT_TRUE(Contains(out.str(), "EDGE_SE2 0 1 1 0 0 2 0.3 0.1 5 -0.2 9\n")) << out.str();
  EXPECT_EQ(out.str().find("FIX"), std::string::npos);  // nothing fixed: no FIX record
}

TEST(G2oWriter, FileRoundTrip) {
  const Problem2D original = AwkwardProblem();
  const std::string path = ::testing::TempDir() + "g2o_writer_round_trip.g2o";
  WriteG2oFile(original, path);
  ExpectSameGraph(original, ReadG2oFile(path));
}

TEST(G2oWriter, RejectsPointIdCollidingWithPoseIdInSeparateIdSpaces) {
  Problem2D p;
  p.source = "landmarks.isam";
  p.shared_id_space = false;
  p.poses.push_back({3, SE2(), 0});
  p.points.push_back({3, Vector2::Zero(), 0});
  p.observations.push_back({0, 0, Vector2(1, 0), Matrix2::Identity(), 0});
  p.ReindexVertices();
  std::ostringstream out;
  try {
    WriteG2o(p, out);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "landmarks.isam: cannot write g2o: point id 3 collides with pose id 3");
  }
}

}  // namespace
}  // namespace loopbench
