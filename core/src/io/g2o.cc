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

using internal::FormatDouble;
using internal::Record;

// g2o's readInformationMatrix order: row i, columns j >= i.
Matrix3 UpperRowMajor3(const Record& r, std::size_t first) {
  return internal::ParseSymmetric<3>(
      r, first, {{"I11", 0, 0}, {"I12", 0, 1}, {"I13", 0, 2}, {"I22", 1, 1}, {"I23", 1, 2}, {"I33", 2, 2}});
}

Matrix2 UpperRowMajor2(const Record& r, std::size_t first) {
  return internal::ParseSymmetric<2>(r, first, {{"I11", 0, 0}, {"I12", 0, 1}, {"I22", 1, 1}});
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
  bool has_vertices = false, has_edges = false;
  Problem2DBuilder builder = internal::ReadRecords(
      in, name, {}, summary, [&](const Record& r, Problem2DBuilder& b, ReadSummary& seen) {
        const std::string& tag = r.tag();
        has_vertices = has_vertices || tag == "VERTEX_SE2" || tag == "VERTEX_XY";
        has_edges = has_edges || tag == "EDGE_SE2" || tag == "EDGE_SE2_XY";
        if (tag == "VERTEX_SE2") {
          internal::AddPoseVertex(r, &b);
        } else if (tag == "VERTEX_XY") {
          internal::ExpectValues(r, 3);
          const VertexId id = internal::ParseId(r, 1, "id");
          const auto [x, y] = internal::ParseDoubles(r, 2, {"x", "y"});
          b.AddPoint(id, Vector2(x, y), r.line);
        } else if (tag == "EDGE_SE2") {
          internal::AddPoseEdge(r, UpperRowMajor3, &b);
        } else if (tag == "EDGE_SE2_XY") {
          internal::AddObservation(r, "point id", UpperRowMajor2, &b);
        } else if (tag == "FIX") {
          internal::ExpectAtLeastValues(r, 1);
          for (std::size_t i = 1; i <= r.num_values(); ++i) b.Fix(internal::ParseId(r, i, "id"), r.line);
        } else {
          internal::HandleUnknownTag(r, options, &seen, IgnoredG2oTag(tag));
        }
      });
  if (has_vertices || !has_edges) {
    Problem2D problem = std::move(builder).Build();
    ValidateChi2(problem);
    return problem;
  }
  // Edges only: create the vertices the edges name, then set them along the pose-edge spanning tree.
  if (summary != nullptr) summary->vertices_from_edges = true;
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
  for (const PoseVertex& pose : problem.poses) internal::WritePoseVertex(out, "VERTEX_SE2", pose);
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
    internal::WritePoseEdgeHead(out, "EDGE_SE2", problem, edge);
    internal::WriteUpperTriangle(out, edge.information);
    out << '\n';
  }
  for (const Observation& obs : problem.observations) {
    internal::WriteObservation(out, "EDGE_SE2_XY", problem, obs, obs.information);
  }
}

void WriteG2oFile(const Problem2D& problem, const std::string& path) {
  internal::WriteOutputFile(path, [&problem](std::ostream& out) { WriteG2o(problem, out); });
}

}  // namespace loopbench
