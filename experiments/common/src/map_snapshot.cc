#include "loopbench/experiments/map_snapshot.h"

#include <stdexcept>
#include <string>

namespace loopbench {

Slam2DMapTracker::Slam2DMapTracker(const Problem2D& problem)
    : total_steps_(static_cast<int>(problem.poses.size())) {
  const size_t n = problem.poses.size(), m = problem.points.size();
  edges_of_.resize(n);
  landmarks_of_.resize(n);
  position_.assign(n, -1);
  point_seen_.assign(m, 0);
  odometry_ = problem.OdometryMask();
  for (size_t e = 0; e < problem.edges.size(); ++e) {
    edge_from_.push_back(problem.edges[e].from);
    edge_to_.push_back(problem.edges[e].to);
    edges_of_[static_cast<size_t>(problem.edges[e].from)].push_back(static_cast<int>(e));
    edges_of_[static_cast<size_t>(problem.edges[e].to)].push_back(static_cast<int>(e));
  }
  for (const Observation& obs : problem.observations)
    landmarks_of_[static_cast<size_t>(obs.pose)].push_back(obs.point);
}

void Slam2DMapTracker::Observe(const Slam2DStepRecord& record) {
  const int pose = record.pose;
  if (pose < 0 || pose >= total_steps_ || position_[static_cast<size_t>(pose)] >= 0)
    throw std::invalid_argument("Slam2DMapTracker: step of an unknown or repeated pose " +
                                std::to_string(pose));
  position_[static_cast<size_t>(pose)] = static_cast<int>(poses_.size());
  poses_.push_back(pose);
  for (int e : edges_of_[static_cast<size_t>(pose)]) {
    const size_t k = static_cast<size_t>(e);
    const int other = edge_from_[k] == pose ? edge_to_[k] : edge_from_[k];
    if (position_[static_cast<size_t>(other)] >= 0) edges_.push_back(e);
  }
  for (int j : landmarks_of_[static_cast<size_t>(pose)]) {
    if (!point_seen_[static_cast<size_t>(j)]) points_.push_back(j);
    point_seen_[static_cast<size_t>(j)] = 1;
  }
}

MapSnapshot Slam2DMapTracker::Snapshot(const Slam2DDriver& driver) const {
  if (poses_.empty()) throw std::logic_error("Slam2DMapTracker: a snapshot before the first step");
  MapSnapshot s;
  s.steps = steps();
  s.poses.reserve(poses_.size());
  for (int p : poses_) s.poses.push_back({p, driver.PoseEstimate(p)});
  s.edges.reserve(edges_.size());
  for (int e : edges_) {
    const size_t k = static_cast<size_t>(e);
    s.edges.push_back({position_[static_cast<size_t>(edge_from_[k])],
                       position_[static_cast<size_t>(edge_to_[k])], static_cast<bool>(odometry_[k])});
  }
  s.landmarks.reserve(points_.size());
  for (int j : points_) {
    MapSnapshot::Landmark l;
    l.index = j;
    if (driver.HasLandmark(j)) l.estimate = driver.LandmarkEstimate(j);
    s.landmarks.push_back(l);
  }
  for (int j : landmarks_of_[static_cast<size_t>(poses_.back())])
    if (driver.HasLandmark(j)) s.current_rays.push_back(driver.LandmarkEstimate(j));
  const Slam2DStepRecord& last = driver.last_step();
  s.step_seconds = last.total_seconds();
  s.text["leaves"] = std::to_string(last.leaves);
  return s;
}

TreemapFrameWriter::TreemapFrameWriter(FrameOptions options, const Problem2D& problem, const Problem2D* truth,
                                       const FloorPlan* plan)
    : tracker_(problem), writer_(std::move(options), problem, truth, plan) {}

void TreemapFrameWriter::Observe(const Slam2DDriver& driver, const Slam2DStepRecord& record) {
  tracker_.Observe(record);
  if (writer_.Due(tracker_.steps())) writer_.Write(tracker_.Snapshot(driver));
}

}  // namespace loopbench
