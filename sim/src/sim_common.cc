#include "sim_common.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "loopbench/model/invalid.h"

namespace loopbench::sim_internal {

bool ValidSensorAndRobot(double sensor_range, double max_range, double sensor_fov_degrees,
                         double odometry_sigma, double robot_radius, std::string* error) {
  if (!(Positive(sensor_range) && sensor_range <= max_range)) {
    std::ostringstream why;
    why << "sensor_range must be in (0, " << max_range << "] m";
    return Invalid(error, why.str());
  }
  if (!(sensor_fov_degrees > 0 && sensor_fov_degrees <= 360))
    return Invalid(error, "sensor_fov_degrees must be in (0, 360]");
  if (!(Positive(odometry_sigma) && Positive(robot_radius)))
    return Invalid(error, "odometry_sigma and robot_radius must be positive");
  return true;
}

std::vector<PathVertex> RoundCorners(const std::vector<Vector2>& w, double radius) {
  std::vector<PathVertex> out;
  auto push = [&](const Vector2& p, double h) {
    if (out.empty() || (out.back().p - p).norm() > 1e-12) out.push_back({p, h});
  };
  const Vector2 d0 = w[1] - w[0];
  double h = std::atan2(d0.y(), d0.x());
  push(w[0], h);
  for (size_t i = 1; i + 1 < w.size(); ++i) {
    const Vector2 in = w[i] - w[i - 1], outv = w[i + 1] - w[i];
    const Vector2 u = in.normalized(), v = outv.normalized();
    const double phi = std::atan2(Cross(u, v), u.dot(v));
    if (std::abs(phi) < 1e-9) continue;
    const double half_tan = std::tan(std::abs(phi) / 2);
    const double t = std::min(radius * half_tan, 0.5 * std::min(in.norm(), outv.norm()));
    const double r = t / half_tan;
    const Vector2 start = w[i] - t * u;
    push(start, h);
    const double sign = phi > 0 ? 1.0 : -1.0;
    const Vector2 centre = start + sign * r * Vector2(-u.y(), u.x());
    const int pieces = std::max(1, static_cast<int>(std::ceil(std::abs(phi) / (std::numbers::pi / 60))));
    for (int k = 1; k <= pieces; ++k) {
      const double hk = h + phi * k / pieces;
      push(centre - sign * r * Vector2(-std::sin(hk), std::cos(hk)), hk);
    }
    h += phi;
  }
  push(w.back(), h);
  return out;
}

std::vector<SE2> SamplePath(const std::vector<PathVertex>& path, double step) {
  std::vector<double> s(path.size(), 0.0);
  for (size_t j = 1; j < path.size(); ++j) s[j] = s[j - 1] + (path[j].p - path[j - 1].p).norm();
  const int steps = static_cast<int>(std::floor(s.back() / step + 1e-9));
  std::vector<SE2> poses;
  poses.reserve(steps + 1);
  size_t j = 0;
  for (int k = 0; k <= steps; ++k) {
    const double sk = k * step;
    while (j + 2 < path.size() && s[j + 1] <= sk) ++j;
    const double a = std::clamp((sk - s[j]) / (s[j + 1] - s[j]), 0.0, 1.0);
    poses.emplace_back(path[j].p + a * (path[j + 1].p - path[j].p),
                       path[j].heading + a * (path[j + 1].heading - path[j].heading));
  }
  return poses;
}

Matrix3 OdometryCovariance(const SE2& step, double sigma, double radius) {
  const double dx = step.x(), dy = step.y(), dt = step.theta();
  const double d = std::sqrt(dx * dx + dy * dy + std::pow(radius * dt, 2));
  const double var_t = sigma * sigma * d;
  const double st = var_t / (radius * radius);
  Matrix3 c;
  c << st * dy * dy / 3 + var_t, -st * dx * dy / 3, -st * dy / 2,  //
      -st * dx * dy / 3, st * dx * dx / 3 + var_t, st * dx / 2,    //
      -st * dy / 2, st * dx / 2, st;
  return c;
}

namespace {
double Orient(const Vector2& a, const Vector2& b, const Vector2& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}
}  // namespace

bool SegmentsIntersect(const Vector2& p, const Vector2& q, const Vector2& a, const Vector2& b) {
  const double o1 = Orient(p, q, a), o2 = Orient(p, q, b), o3 = Orient(a, b, p), o4 = Orient(a, b, q);
  if (o1 == 0 && o2 == 0) {  // collinear: overlap of the projections
    const Vector2 d = q - p;
    const double ta = (a - p).dot(d), tb = (b - p).dot(d), dd = d.dot(d);
    return std::max(ta, tb) >= 0 && std::min(ta, tb) <= dd;
  }
  return o1 * o2 <= 0 && o3 * o4 <= 0;
}

std::vector<Interval> MergeIntervals(std::vector<Interval> v) {
  std::sort(v.begin(), v.end());
  std::vector<Interval> out;
  for (const Interval& i : v) {
    if (!out.empty() && i.first <= out.back().second + 1e-9) {
      out.back().second = std::max(out.back().second, i.second);
    } else {
      out.push_back(i);
    }
  }
  return out;
}

std::vector<Interval> SubtractIntervals(const std::vector<Interval>& walls,
                                        const std::vector<Interval>& gaps) {
  std::vector<Interval> out;
  for (Interval w : walls) {
    for (const Interval& g : gaps) {
      if (g.second <= w.first || g.first >= w.second) continue;
      if (g.first > w.first) out.push_back({w.first, g.first});
      w.first = g.second;
    }
    if (w.second > w.first + 1e-9) out.push_back(w);
  }
  return out;
}

namespace {
long long Key(double v) { return std::llround(v * 1000.0); }
}  // namespace

void WallLines::AddRect(double x0, double y0, double x1, double y1) {
  horizontal_[Key(y0)].push_back({x0, x1});
  horizontal_[Key(y1)].push_back({x0, x1});
  vertical_[Key(x0)].push_back({y0, y1});
  vertical_[Key(x1)].push_back({y0, y1});
}

void WallLines::AddGap(const Vector2& centre, const Vector2& inward, double width) {
  if (inward.y() != 0) {  // the wall is horizontal
    horizontal_gaps_[Key(centre.y())].push_back({centre.x() - width / 2, centre.x() + width / 2});
  } else {
    vertical_gaps_[Key(centre.x())].push_back({centre.y() - width / 2, centre.y() + width / 2});
  }
}

void WallLines::Emit(std::vector<Segment>* walls, std::vector<Segment>* gaps) const {
  auto emit = [&](const Lines& lines, const Lines& gaps_by_line, bool horizontal) {
    for (const auto& [key, intervals] : lines) {
      const double c = static_cast<double>(key) / 1000.0;
      std::vector<Interval> cut;
      if (const auto it = gaps_by_line.find(key); it != gaps_by_line.end()) cut = MergeIntervals(it->second);
      auto segment = [&](const Interval& i) {
        return horizontal ? Segment{Vector2(i.first, c), Vector2(i.second, c)}
                          : Segment{Vector2(c, i.first), Vector2(c, i.second)};
      };
      for (const Interval& i : SubtractIntervals(MergeIntervals(intervals), cut))
        walls->push_back(segment(i));
      for (const Interval& g : cut) gaps->push_back(segment(g));
    }
  };
  emit(horizontal_, horizontal_gaps_, true);
  emit(vertical_, vertical_gaps_, false);
}

}  // namespace loopbench::sim_internal
