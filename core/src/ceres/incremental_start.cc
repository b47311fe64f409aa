#include "loopbench/ceres/incremental_start.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "loopbench/geometry/angles.h"
#include "loopbench/gn/gauss_newton.h"
#include "loopbench/model/invalid.h"
#include "loopbench/report/json_fields.h"

namespace loopbench {
namespace {

// The first `size` poses in id order as a problem of their own, with the maps back to the full problem.
struct Prefix {
  Problem2D problem;
  std::vector<int> pose_of;   // prefix pose index -> full pose index
  std::vector<int> point_of;  // prefix point index -> full point index
};

// Union-find over the prefix's vertices (poses first, then points).
int Root(std::vector<int>* parent, int v) {
  while ((*parent)[v] != v) v = (*parent)[v] = (*parent)[(*parent)[v]];
  return v;
}

// Holds the problem's held vertices that are in the prefix, and the lowest-id pose of every connected part
// of the prefix that holds none (its gauge is otherwise free).
void HoldGauge(const std::vector<bool>& held_pose, const std::vector<bool>& held_point, Prefix* prefix) {
  Problem2D& p = prefix->problem;
  const int np = static_cast<int>(p.poses.size());
  std::vector<int> parent(p.poses.size() + p.points.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (const PoseEdge& e : p.edges) parent[Root(&parent, e.from)] = Root(&parent, e.to);
  for (const Observation& o : p.observations) parent[Root(&parent, o.pose)] = Root(&parent, np + o.point);

  std::vector<bool> anchored(parent.size(), false);
  for (int k = 0; k < np; ++k) {
    if (!held_pose[prefix->pose_of[k]]) continue;
    p.fixed_poses.push_back(k);
    anchored[Root(&parent, k)] = true;
  }
  for (int k = 0; k < static_cast<int>(p.points.size()); ++k) {
    if (!held_point[prefix->point_of[k]]) continue;
    p.fixed_points.push_back(k);
    anchored[Root(&parent, np + k)] = true;
  }
  // Poses are in id order, so the first pose met in a part is its lowest-id one.
  for (int k = 0; k < np; ++k) {
    const int root = Root(&parent, k);
    if (anchored[root]) continue;
    p.fixed_poses.push_back(k);
    anchored[root] = true;
  }
  std::sort(p.fixed_poses.begin(), p.fixed_poses.end());
}

Prefix BuildPrefix(const Problem2D& full, const std::vector<int>& by_id, int size,
                   const std::vector<bool>& held_pose, const std::vector<bool>& held_point) {
  Prefix prefix;
  Problem2D& p = prefix.problem;
  p.source = full.source;  // errors name the file and its records
  p.shared_id_space = full.shared_id_space;
  std::vector<int> pose_index(full.poses.size(), -1), point_index(full.points.size(), -1);
  for (int k = 0; k < size; ++k) {
    pose_index[by_id[k]] = k;
    prefix.pose_of.push_back(by_id[k]);
    p.poses.push_back(full.poses[by_id[k]]);
  }
  for (const PoseEdge& e : full.edges) {
    if (pose_index[e.from] < 0 || pose_index[e.to] < 0) continue;
    PoseEdge copy = e;
    copy.from = pose_index[e.from];
    copy.to = pose_index[e.to];
    p.edges.push_back(copy);
  }
  for (const Observation& o : full.observations) {
    if (pose_index[o.pose] < 0) continue;
    if (point_index[o.point] < 0) {
      point_index[o.point] = static_cast<int>(p.points.size());
      prefix.point_of.push_back(o.point);
      p.points.push_back(full.points[o.point]);
    }
    Observation copy = o;
    copy.pose = pose_index[o.pose];
    copy.point = point_index[o.point];
    p.observations.push_back(copy);
  }
  HoldGauge(held_pose, held_point, &prefix);
  p.ReindexVertices();
  return prefix;
}

// Writes the prefix's solution back and moves the rest rigidly with the prefix's last pose (schedule, 3).
void WriteBack(const Prefix& prefix, const std::vector<int>& by_id, const std::vector<bool>& held_pose,
               const std::vector<bool>& held_point, Problem2D* full) {
  const int size = static_cast<int>(prefix.pose_of.size());
  const int last = by_id[size - 1];
  const SE2 before = full->poses[last].estimate;
  const SE2 after = prefix.problem.poses[size - 1].estimate;
  const SE2 move = after * Inverse(before);
  std::vector<bool> solved_point(full->points.size(), false);
  for (int k = 0; k < size; ++k) full->poses[prefix.pose_of[k]].estimate = prefix.problem.poses[k].estimate;
  for (std::size_t k = 0; k < prefix.point_of.size(); ++k) {
    full->points[prefix.point_of[k]].estimate = prefix.problem.points[k].estimate;
    solved_point[prefix.point_of[k]] = true;
  }
  for (std::size_t k = size; k < by_id.size(); ++k) {
    if (held_pose[by_id[k]]) continue;
    SE2& x = full->poses[by_id[k]].estimate;
    const SE2 moved = move * x;
    x = SE2(moved.translation(), NormalizeAngle(moved.theta()));
  }
  for (std::size_t l = 0; l < full->points.size(); ++l) {
    if (!solved_point[l] && !held_point[l])
      full->points[l].estimate = TransformPoint(move, full->points[l].estimate);
  }
}

// The vertices no start may move: the gauge poses and the fixed points.
void HeldVertices(const Problem2D& problem, std::vector<bool>* pose, std::vector<bool>* point) {
  pose->assign(problem.poses.size(), false);
  point->assign(problem.points.size(), false);
  for (int p : problem.GaugePoses()) (*pose)[p] = true;
  for (int l : problem.fixed_points) (*point)[l] = true;
}

}  // namespace

bool IncrementalStartOptions::IsValid(std::string* error) const {
  if (first_solve_poses < 2) return Invalid(error, "incremental start: first_solve_poses must be at least 2");
  if (!(std::isfinite(growth) && growth > 1.0))
    return Invalid(error, "incremental start: growth must be finite and > 1");
  if (max_iterations < 1) return Invalid(error, "incremental start: max_iterations must be at least 1");
  if (!(std::isfinite(function_tolerance) && function_tolerance >= 0.0)) {
    return Invalid(error, "incremental start: function_tolerance must be finite and >= 0");
  }
  return true;
}

IncrementalStartSummary InitialiseIncremental(const IncrementalStartOptions& options, Problem2D* problem) {
  if (std::string why; !options.IsValid(&why)) throw std::invalid_argument(why);
  const auto start = std::chrono::steady_clock::now();
  Initialise(Initialisation::kOdometry, problem);
  std::vector<bool> held_pose, held_point;
  HeldVertices(*problem, &held_pose, &held_point);
  const std::vector<int> by_id = problem->PosesById();
  const int n = static_cast<int>(by_id.size());

  GaussNewtonOptions gn;
  gn.max_iterations = options.max_iterations;
  gn.function_tolerance = options.function_tolerance;
  IncrementalStartSummary summary;
  for (int size = options.first_solve_poses; size < n;
       size = std::max(size + 1, static_cast<int>(std::ceil(options.growth * size)))) {
    Prefix prefix = BuildPrefix(*problem, by_id, size, held_pose, held_point);
    summary.gn_iterations += SolveGaussNewton(gn, &prefix.problem).iterations;
    summary.prefix_poses.push_back(size);
    WriteBack(prefix, by_id, held_pose, held_point, problem);
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

void InitialiseStart(Initialisation init, const IncrementalStartOptions& options, Problem2D* problem,
                     IncrementalStartSummary* summary) {
  IncrementalStartSummary s;
  if (init == Initialisation::kIncremental) {
    s = InitialiseIncremental(options, problem);
  } else {
    Initialise(init, problem);
  }
  if (summary != nullptr) *summary = std::move(s);
}

LOOPBENCH_JSON_FIELDS(IncrementalStartOptions, first_solve_poses, growth, max_iterations, function_tolerance)

nlohmann::json ToJson(const IncrementalStartOptions& o) { return o; }

LOOPBENCH_JSON_FIELDS(IncrementalStartSummary, prefix_poses, gn_iterations, seconds)

nlohmann::json ToJson(const IncrementalStartSummary& s) { return s; }

}  // namespace loopbench
