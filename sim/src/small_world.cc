#include "loopbench/sim/small_world.h"

#include <cmath>
#include <map>
#include <numbers>
#include <string>
#include <utility>

#include "loopbench/model/invalid.h"
#include "loopbench/model/problem2d_builder.h"
#include "loopbench/sim/random.h"

namespace loopbench {

bool SmallWorldOptions::IsValid(std::string* error) const {
  if (poses < 2) return Invalid(error, "poses must be at least 2");
  if (landmarks < 0) return Invalid(error, "landmarks must be non-negative");
  if (!(turn_probability >= 0 && u_turn_probability >= 0 && turn_probability + u_turn_probability <= 1)) {
    return Invalid(error, "turn probabilities must be in [0, 1] and sum to at most 1");
  }
  if (!(closure_probability >= 0 && closure_probability <= 1))
    return Invalid(error, "closure_probability must be in [0, 1]");
  if (!(sigma_xy > 0 && sigma_theta > 0 && sigma_point > 0))
    return Invalid(error, "noise sigmas must be positive");
  if (!(sensor_range > 0 && closure_radius >= 0)) return Invalid(error, "ranges must be positive");
  return true;
}

SmallWorld GenerateSmallWorld(const SmallWorldOptions& o) {
  Random rng(o.seed);
  SmallWorld world;

  // Ground-truth walk on a 1 m grid inside a box sized so that the path crosses itself.
  const int half = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(o.poses)) / 2.0)) + 1;
  int cx = 0, cy = 0, dir = 0;
  const int dx[4] = {1, 0, -1, 0}, dy[4] = {0, 1, 0, -1};
  world.true_poses.reserve(o.poses);
  world.true_poses.emplace_back(0.0, 0.0, 0.0);
  for (int k = 1; k < o.poses; ++k) {
    const double u = rng.Uniform();
    if (u < o.turn_probability / 2) {
      dir = (dir + 1) % 4;
    } else if (u < o.turn_probability) {
      dir = (dir + 3) % 4;
    } else if (u < o.turn_probability + o.u_turn_probability) {
      dir = (dir + 2) % 4;
    }
    for (int tries = 0; tries < 4 && std::max(std::abs(cx + dx[dir]), std::abs(cy + dy[dir])) > half;
         ++tries) {
      dir = (dir + 1) % 4;  // turn away from the wall of the box
    }
    cx += dx[dir];
    cy += dy[dir];
    // Headings stay continuous (unwrapped) along the path, as a robot integrating its turns would have.
    double theta = world.true_poses.back().theta();
    theta += std::remainder(dir * std::numbers::pi / 2 - theta, 2 * std::numbers::pi);
    world.true_poses.emplace_back(cx, cy, theta);
  }

  Problem2DBuilder builder("small-world seed " + std::to_string(o.seed));
  Matrix3 pose_info = Matrix3::Zero();
  pose_info.diagonal() << 1 / (o.sigma_xy * o.sigma_xy), 1 / (o.sigma_xy * o.sigma_xy),
      1 / (o.sigma_theta * o.sigma_theta);
  auto noisy_between = [&](int i, int j) {
    const SE2 d = Between(world.true_poses[i], world.true_poses[j]);
    return SE2(d.x() + rng.Normal(o.sigma_xy), d.y() + rng.Normal(o.sigma_xy),
               d.theta() + rng.Normal(o.sigma_theta));
  };

  // Odometry, dead reckoning, and loop closures found through a grid hash of visited cells.
  std::vector<SE2> dead_reckoning{world.true_poses[0]};
  std::map<std::pair<long, long>, std::vector<int>> cells;
  const int reach = static_cast<int>(std::ceil(o.closure_radius));
  for (int k = 0; k < o.poses; ++k) {
    const SE2& xk = world.true_poses[k];
    if (k > 0) {
      const SE2 z = noisy_between(k - 1, k);
      builder.AddEdge(k - 1, k, z, pose_info, 0);
      dead_reckoning.push_back(dead_reckoning.back() * z);
    }
    const long gx = std::lround(xk.x()), gy = std::lround(xk.y());
    for (long ix = gx - reach; ix <= gx + reach; ++ix) {
      for (long iy = gy - reach; iy <= gy + reach; ++iy) {
        auto it = cells.find({ix, iy});
        if (it == cells.end()) continue;
        for (int j : it->second) {
          if (k - j < o.closure_min_separation) continue;
          if ((world.true_poses[j].translation() - xk.translation()).norm() > o.closure_radius) continue;
          if (rng.Uniform() >= o.closure_probability) continue;
          builder.AddEdge(k, j, noisy_between(k, j), pose_info, 0);  // higher id first: exercises inversion
        }
      }
    }
    cells[{gx, gy}].push_back(k);
  }
  for (int k = 0; k < o.poses; ++k) builder.AddPose(k, dead_reckoning[k], 0);

  // Landmarks over the box; those never seen are dropped so that every vertex is connected.
  const Matrix2 point_info = Matrix2::Identity() / (o.sigma_point * o.sigma_point);
  for (int l = 0; l < o.landmarks; ++l) {
    const Vector2 p((2 * rng.Uniform() - 1) * (half + 1), (2 * rng.Uniform() - 1) * (half + 1));
    bool seen = false;
    for (int k = 0; k < o.poses; ++k) {
      const SE2& xk = world.true_poses[k];
      if ((p - xk.translation()).norm() > o.sensor_range) continue;
      const Vector2 z =
          InverseTransformPoint(xk, p) + Vector2(rng.Normal(o.sigma_point), rng.Normal(o.sigma_point));
      const VertexId id = o.poses + static_cast<VertexId>(world.true_points.size());
      if (!seen) builder.AddPoint(id, TransformPoint(dead_reckoning[k], z), 0);
      builder.AddObservation(k, id, z, point_info, 0);
      seen = true;
    }
    if (seen) world.true_points.push_back(p);
  }

  world.problem = std::move(builder).Build();
  // The builder keeps insertion order: poses were added by index, points in id order, so true_* line up.
  return world;
}

}  // namespace loopbench
