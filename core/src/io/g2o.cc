#include "loopbench/io/g2o.h"

#include <deque>
#include <istream>
#include <ostream>
#include <unordered_set>
#include <utility>
#include <vector>

#include "io/text_records.h"
#include "loopbench/model/initialise.h"
#include "loopbench/model/input_error.h"
#include "loopbench/model/problem2d_builder.h"
#include "loopbench/model/validate.h"

namespace loopbench {
namespace {

using internal::ExpectAtLeastValues;
using internal::ExpectValues;
using internal::FormatDouble;
using internal::ParseDouble;
using internal::ParseId;
using internal::Record;

// g2o's readInformationMatrix order: row i, columns j >= i.
Matrix3 UpperRowMajor3(const Record& r, std::size_t first) {
  const double v0 = ParseDouble(r, first, "I11"), v1 = ParseDouble(r, first + 1, "I12");
  const double v2 = ParseDouble(r, first + 2, "I13"), v3 = ParseDouble(r, first + 3, "I22");
  const double v4 = ParseDouble(r, first + 4, "I23"), v5 = ParseDouble(r, first + 5, "I33");
  Matrix3 info;
  info << v0, v1, v2, v1, v3, v4, v2, v4, v5;
  return info;
}

Matrix2 UpperRowMajor2(const Record& r, std::size_t first) {
  const double v0 = ParseDouble(r, first, "I11"), v1 = ParseDouble(r, first + 1, "I12");
  const double v2 = ParseDouble(r, first + 2, "I22");
  Matrix2 info;
  info << v0, v1, v1, v2;
  return info;
}

// An edges-only file's poses are set by composing EDGE_SE2 measurements outwards from the anchor, so every
// pose must be reached through pose edges: one tied in only through landmarks would keep the identity.
void RequirePoseEdgeSpanningTree(const Problem2D& p) {
  std::vector<int> anchors = p.GaugePoses();
  if (anchors.empty()) anchors.push_back(p.PosesById().front());
  std::vector<std::vector<int>> adjacent(p.poses.size());
  for (const PoseEdge& e : p.edges) {
    adjacent[e.from].push_back(e.to);
    adjacent[e.to].push_back(e.from);
  }
  std::vector<bool> reached(p.poses.size(), false);
  std::deque<int> queue(anchors.begin(), anchors.end());
  for (int a : anchors) reached[a] = true;
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop_front();
    for (int w : adjacent[v]) {
      if (!reached[w]) {
        reached[w] = true;
        queue.push_back(w);
      }
    }
  }
  for (std::size_t v = 0; v < p.poses.size(); ++v) {
    if (reached[v]) continue;
    throw InputError(p.source, p.poses[v].line,
                     "file has no VERTEX records, and pose " + std::to_string(p.poses[v].id) +
                         " is not reached from pose " + std::to_string(p.poses[anchors.front()].id) +
                         " through EDGE_SE2 records, so its estimate cannot be initialised");
  }
}

// g2o's other vertex, edge and parameter types (VERTEX_SE3:QUAT, EDGE_PRIOR_SE2, PARAMS_SE2OFFSET, ...) are
// part of the format, but loopbench reads none of them.
std::string IgnoredG2oTag(const std::string& tag) {
  if (tag.rfind("PARAMS_", 0) == 0) return "a g2o parameter block";
  if (tag.rfind("VERTEX_", 0) == 0 || tag.rfind("EDGE_", 0) == 0) return "a g2o type";
  return {};
}

}  // namespace

Problem2D ReadG2o(std::istream& in, const std::string& name, const ReadOptions& options,
                  ReadSummary* summary) {
  ReadSummary local;
  ReadSummary& seen = summary != nullptr ? *summary : local;
  seen = ReadSummary{};
  internal::RecordReader reader(in, name);
  Problem2DBuilder builder(name);
  Record r;
  bool has_vertices = false, has_edges = false;
  while (reader.Next(&r)) {
    const std::string& tag = r.tag();
    has_vertices = has_vertices || tag == "VERTEX_SE2" || tag == "VERTEX_XY";
    has_edges = has_edges || tag == "EDGE_SE2" || tag == "EDGE_SE2_XY";
    if (tag == "VERTEX_SE2") {
      ExpectValues(r, 4);
      builder.AddPose(ParseId(r, 1, "id"),
                      SE2(ParseDouble(r, 2, "x"), ParseDouble(r, 3, "y"), ParseDouble(r, 4, "theta")),
                      r.line);
    } else if (tag == "VERTEX_XY") {
      ExpectValues(r, 3);
      builder.AddPoint(ParseId(r, 1, "id"), Vector2(ParseDouble(r, 2, "x"), ParseDouble(r, 3, "y")), r.line);
    } else if (tag == "EDGE_SE2") {
      ExpectValues(r, 11);
      const VertexId from = ParseId(r, 1, "from id"), to = ParseId(r, 2, "to id");
      const SE2 z(ParseDouble(r, 3, "dx"), ParseDouble(r, 4, "dy"), ParseDouble(r, 5, "dtheta"));
      builder.AddEdge(from, to, z, UpperRowMajor3(r, 6), r.line);
    } else if (tag == "EDGE_SE2_XY") {
      ExpectValues(r, 7);
      const VertexId pose = ParseId(r, 1, "pose id"), point = ParseId(r, 2, "point id");
      const Vector2 z(ParseDouble(r, 3, "dx"), ParseDouble(r, 4, "dy"));
      builder.AddObservation(pose, point, z, UpperRowMajor2(r, 5), r.line);
    } else if (tag == "FIX") {
      ExpectAtLeastValues(r, 1);
      for (std::size_t i = 1; i <= r.num_values(); ++i) builder.Fix(ParseId(r, i, "id"), r.line);
    } else {
      internal::HandleUnknownTag(r, options, &seen, IgnoredG2oTag(tag));
    }
  }
  seen.lines = reader.lines();
  if (has_vertices || !has_edges) {
    Problem2D problem = std::move(builder).Build();
    ValidateChi2(problem);
    return problem;
  }
  // Edges only: create the vertices the edges name, then set them along the pose-edge spanning tree.
  seen.vertices_from_edges = true;
  BuildOptions build;
  build.create_missing_vertices = true;
  Problem2D problem = std::move(builder).Build(build);
  RequirePoseEdgeSpanningTree(problem);
  Initialise(Initialisation::kTree, &problem);
  ValidateChi2(problem);  // at the estimate the file implies
  return problem;
}

Problem2D ReadG2oFile(const std::string& path, const ReadOptions& options, ReadSummary* summary) {
  std::ifstream in = internal::OpenInputFile(path);
  return ReadG2o(in, path, options, summary);
}

void WriteG2o(const Problem2D& problem, std::ostream& out) {
  if (!problem.shared_id_space) {
    std::unordered_set<VertexId> pose_ids;
    for (const PoseVertex& pose : problem.poses) pose_ids.insert(pose.id);
    for (const PointVertex& point : problem.points) {
      if (pose_ids.count(point.id) != 0) {
        const std::string id = std::to_string(point.id);
        throw InputError(problem.source, 0,
                         "cannot write g2o: point id " + id + " collides with pose id " + id);
      }
    }
  }
  for (const PoseVertex& pose : problem.poses) {
    out << "VERTEX_SE2 " << pose.id << ' ' << FormatDouble(pose.estimate.x()) << ' '
        << FormatDouble(pose.estimate.y()) << ' ' << FormatDouble(pose.estimate.theta()) << '\n';
  }
  for (const PointVertex& point : problem.points) {
    out << "VERTEX_XY " << point.id << ' ' << FormatDouble(point.estimate.x()) << ' '
        << FormatDouble(point.estimate.y()) << '\n';
  }
  if (!problem.fixed_poses.empty() || !problem.fixed_points.empty()) {
    out << "FIX";
    for (int index : problem.fixed_poses) out << ' ' << problem.poses[index].id;
    for (int index : problem.fixed_points) out << ' ' << problem.points[index].id;
    out << '\n';
  }
  for (const PoseEdge& edge : problem.edges) {
    const Matrix3& I = edge.information;
    out << "EDGE_SE2 " << problem.poses[edge.from].id << ' ' << problem.poses[edge.to].id << ' '
        << FormatDouble(edge.measurement.x()) << ' ' << FormatDouble(edge.measurement.y()) << ' '
        << FormatDouble(edge.measurement.theta());
    for (int row = 0; row < 3; ++row) {
      for (int col = row; col < 3; ++col) out << ' ' << FormatDouble(I(row, col));
    }
    out << '\n';
  }
  for (const Observation& obs : problem.observations) {
    const Matrix2& I = obs.information;
    out << "EDGE_SE2_XY " << problem.poses[obs.pose].id << ' ' << problem.points[obs.point].id << ' '
        << FormatDouble(obs.measurement.x()) << ' ' << FormatDouble(obs.measurement.y()) << ' '
        << FormatDouble(I(0, 0)) << ' ' << FormatDouble(I(0, 1)) << ' ' << FormatDouble(I(1, 1)) << '\n';
  }
}

void WriteG2oFile(const Problem2D& problem, const std::string& path) {
  internal::WriteOutputFile(path, [&problem](std::ostream& out) { WriteG2o(problem, out); });
}

}  // namespace loopbench
