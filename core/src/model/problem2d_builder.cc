#include "loopbench/model/problem2d_builder.h"

#include <algorithm>
#include <string>
#include <unordered_map>

#include "loopbench/model/input_error.h"
#include "loopbench/model/validate.h"

namespace loopbench {
namespace {

struct Declared {
  bool is_point;
  int index;
  int line;
};

}  // namespace

void Problem2DBuilder::AddPose(VertexId id, const SE2& estimate, int line) {
  poses_.push_back({id, estimate, line});
}

void Problem2DBuilder::AddPoint(VertexId id, const Vector2& estimate, int line) {
  points_.push_back({id, estimate, line});
}

void Problem2DBuilder::AddEdge(VertexId from, VertexId to, const SE2& measurement, const Matrix3& information,
                               int line) {
  edges_.push_back({from, to, measurement, information, line});
}

void Problem2DBuilder::AddObservation(VertexId pose, VertexId point, const Vector2& measurement,
                                      const Matrix2& information, int line) {
  observations_.push_back({pose, point, measurement, information, line});
}

void Problem2DBuilder::Fix(VertexId id, int line) { fixes_.push_back({id, line}); }

Problem2D Problem2DBuilder::Build(const BuildOptions& options) && {
  Problem2D p;
  p.source = source_;
  p.shared_id_space = options.shared_id_space;
  p.poses = std::move(poses_);
  p.points = std::move(points_);

  // Declared ids; with a shared id space a pose and a point may not share an id.
  std::unordered_map<VertexId, Declared> pose_ids, point_ids;
  pose_ids.reserve(p.poses.size());
  point_ids.reserve(p.points.size());
  auto declare = [&](VertexId id, bool is_point, int index, int line) {
    auto& own = is_point ? point_ids : pose_ids;
    const auto& other = is_point ? pose_ids : point_ids;
    const Declared* first = nullptr;
    if (auto it = own.find(id); it != own.end()) first = &it->second;
    if (auto it = other.find(id); !first && options.shared_id_space && it != other.end()) first = &it->second;
    if (first) {
      throw InputError(source_, line,
                       "duplicate vertex id " + std::to_string(id) + ", first declared" +
                           (first->line > 0 ? " at line " + std::to_string(first->line) : " earlier"));
    }
    own.emplace(id, Declared{is_point, index, line});
  };
  for (int i = 0; i < static_cast<int>(p.poses.size()); ++i)
    declare(p.poses[i].id, false, i, p.poses[i].line);
  for (int i = 0; i < static_cast<int>(p.points.size()); ++i) {
    declare(p.points[i].id, true, i, p.points[i].line);
  }

  // `role` is "edge" or "observation"; returns the index of the referenced vertex.
  auto resolve = [&](VertexId id, bool want_point, int line, const char* role) -> int {
    const char* kind = want_point ? "point" : "pose";
    auto& ids = want_point ? point_ids : pose_ids;
    auto it = ids.find(id);
    if (it != ids.end()) return it->second.index;
    if (options.shared_id_space) {
      auto& other = want_point ? pose_ids : point_ids;
      if (other.count(id)) {
        throw InputError(source_, line,
                         std::string(role) + " references " + kind + " " + std::to_string(id) + ", but " +
                             std::to_string(id) + " is a " + (want_point ? "pose" : "point"));
      }
    }
    if (!options.create_missing_vertices) {
      throw InputError(
          source_, line,
          std::string(role) + " references " + kind + " " + std::to_string(id) + ", which does not exist");
    }
    if (want_point) {
      // A created vertex takes the line of its first reference, so later errors can point there.
      p.points.push_back({id, Vector2::Zero(), line});
      ids.emplace(id, Declared{true, static_cast<int>(p.points.size()) - 1, line});
      return static_cast<int>(p.points.size()) - 1;
    }
    p.poses.push_back({id, SE2(), line});
    ids.emplace(id, Declared{false, static_cast<int>(p.poses.size()) - 1, line});
    return static_cast<int>(p.poses.size()) - 1;
  };

  p.edges.reserve(edges_.size());
  for (const RawEdge& e : edges_) {
    const int from = resolve(e.from, false, e.line, "edge");
    const int to = resolve(e.to, false, e.line, "edge");
    p.edges.push_back({from, to, e.z, e.info, e.line});
  }
  p.observations.reserve(observations_.size());
  for (const RawObservation& o : observations_) {
    const int pose = resolve(o.pose, false, o.line, "observation");
    const int point = resolve(o.point, true, o.line, "observation");
    p.observations.push_back({pose, point, o.z, o.info, o.line});
  }
  for (const RawFix& f : fixes_) {
    if (auto it = pose_ids.find(f.id); it != pose_ids.end()) {
      p.fixed_poses.push_back(it->second.index);
    } else if (auto jt = point_ids.find(f.id); jt != point_ids.end()) {
      p.fixed_points.push_back(jt->second.index);
    } else {
      throw InputError(source_, f.line,
                       "FIX names vertex " + std::to_string(f.id) + ", which does not exist");
    }
  }
  // The same vertex fixed twice is harmless: keep it once.
  for (std::vector<int>* fixed : {&p.fixed_poses, &p.fixed_points}) {
    std::sort(fixed->begin(), fixed->end());
    fixed->erase(std::unique(fixed->begin(), fixed->end()), fixed->end());
  }
  p.ReindexVertices();
  if (options.validate) Validate(p);
  return p;
}

}  // namespace loopbench
