// The million-landmark world's sensor (million.h): landmarks and walls bucketed in a uniform grid whose
// cells are at least the sensor range wide, so a step looks at the 3 x 3 cells around the robot and tests
// the lines of sight against the walls of those cells only (a wall crossing a line of sight shorter than
// the range must touch one of them).

#include <algorithm>
#include <cmath>

#include "million_internal.h"
#include "sim_common.h"

namespace loopbench::million_internal {

Floor::Floor(std::vector<Segment> walls, std::vector<Vector2> landmarks, double cell)
    : walls_(std::move(walls)), landmarks_(std::move(landmarks)), cell_(cell) {
  Vector2 lo = Vector2::Constant(1e300), hi = Vector2::Constant(-1e300);
  for (const Segment& s : walls_) {
    lo = lo.cwiseMin(s.a).cwiseMin(s.b);
    hi = hi.cwiseMax(s.a).cwiseMax(s.b);
  }
  for (const Vector2& p : landmarks_) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  origin_ = lo - Vector2::Constant(cell_);
  cols_ = static_cast<int>(std::ceil((hi.x() - origin_.x()) / cell_)) + 2;
  rows_ = static_cast<int>(std::ceil((hi.y() - origin_.y()) / cell_)) + 2;
  const size_t cells = static_cast<size_t>(cols_) * rows_;

  // Landmarks: counting sort into compressed rows.
  std::vector<int> cell_of(landmarks_.size());
  landmark_start_.assign(cells + 1, 0);
  for (size_t i = 0; i < landmarks_.size(); ++i) {
    int cx, cy;
    cell_of[i] = CellIndex(landmarks_[i], &cx, &cy);
    ++landmark_start_[cell_of[i] + 1];
  }
  for (size_t c = 0; c < cells; ++c) landmark_start_[c + 1] += landmark_start_[c];
  landmark_index_.resize(landmarks_.size());
  std::vector<int> fill(landmark_start_.begin(), landmark_start_.end() - 1);
  for (size_t i = 0; i < landmarks_.size(); ++i) landmark_index_[fill[cell_of[i]]++] = static_cast<int>(i);

  // Walls: every cell their bounding box overlaps.
  std::vector<std::vector<int>> buckets(cells);
  for (size_t w = 0; w < walls_.size(); ++w) {
    int x0, y0, x1, y1;
    CellIndex(walls_[w].a.cwiseMin(walls_[w].b), &x0, &y0);
    CellIndex(walls_[w].a.cwiseMax(walls_[w].b), &x1, &y1);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x)
        buckets[static_cast<size_t>(y) * cols_ + x].push_back(static_cast<int>(w));
    }
  }
  wall_start_.assign(cells + 1, 0);
  for (size_t c = 0; c < cells; ++c) {
    wall_start_[c + 1] = wall_start_[c] + static_cast<int>(buckets[c].size());
    wall_index_.insert(wall_index_.end(), buckets[c].begin(), buckets[c].end());
  }
  wall_stamp_.assign(walls_.size(), 0);
}

int Floor::CellIndex(const Vector2& p, int* cx, int* cy) const {
  *cx = std::clamp(static_cast<int>(std::floor((p.x() - origin_.x()) / cell_)), 0, cols_ - 1);
  *cy = std::clamp(static_cast<int>(std::floor((p.y() - origin_.y()) / cell_)), 0, rows_ - 1);
  return *cy * cols_ + *cx;
}

void Floor::Sense(const SE2& pose, double range, double half_fov, std::vector<int>* seen) const {
  seen->clear();
  int cx, cy;
  CellIndex(pose.translation(), &cx, &cy);
  if (++epoch_ == 0) {  // wrapped: forget every stamp
    std::fill(wall_stamp_.begin(), wall_stamp_.end(), 0);
    epoch_ = 1;
  }
  near_walls_.clear();
  const int x0 = std::max(0, cx - 1), x1 = std::min(cols_ - 1, cx + 1);
  const int y0 = std::max(0, cy - 1), y1 = std::min(rows_ - 1, cy + 1);
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const int c = y * cols_ + x;
      for (int k = wall_start_[c]; k < wall_start_[c + 1]; ++k) {
        const int w = wall_index_[k];
        if (wall_stamp_[w] == epoch_) continue;
        wall_stamp_[w] = epoch_;
        near_walls_.push_back(w);
      }
    }
  }
  const Vector2 t = pose.translation();
  const double c = std::cos(pose.theta()), s = std::sin(pose.theta());
  const double cos_half = std::cos(half_fov), range2 = range * range;
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const int cell = y * cols_ + x;
      for (int k = landmark_start_[cell]; k < landmark_start_[cell + 1]; ++k) {
        const int i = landmark_index_[k];
        const Vector2 d = landmarks_[i] - t;
        const double d2 = d.squaredNorm();
        if (d2 > range2 || d2 < 1e-12) continue;
        // Within the field of view: the angle to the heading is at most half_fov.
        const double forward = c * d.x() + s * d.y();
        if (half_fov < M_PI && forward < cos_half * std::sqrt(d2)) continue;
        bool blocked = false;
        for (const int w : near_walls_) {
          if (sim_internal::SegmentsIntersect(t, landmarks_[i], walls_[w].a, walls_[w].b)) {
            blocked = true;
            break;
          }
        }
        if (!blocked) seen->push_back(i);
      }
    }
  }
  std::sort(seen->begin(), seen->end());
}

}  // namespace loopbench::million_internal
