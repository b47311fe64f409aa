#pragma once

// Helpers shared by the simulated worlds (building.cc, million*.cc): path rounding and sampling, the
// docs/treemap.md §2 odometry covariance, segment intersection and interval sets for floor plans.

#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "loopbench/geometry/se2.h"
#include "loopbench/geometry/segment.h"

namespace loopbench::sim_internal {

inline double Cross(const Vector2& a, const Vector2& b) { return a.x() * b.y() - a.y() * b.x(); }

inline bool Positive(double v) { return std::isfinite(v) && v > 0; }

// The checks the two floor-plan worlds share, for their IsValid: sensor_range in (0, max_range] m,
// sensor_fov_degrees in (0, 360], odometry_sigma and robot_radius positive.
bool ValidSensorAndRobot(double sensor_range, double max_range, double sensor_fov_degrees,
                         double odometry_sigma, double robot_radius, std::string* error);

struct PathVertex {
  Vector2 p;
  double heading;  // unwrapped
};

// The waypoints with every corner rounded by an arc (radius `radius`, less where a neighbouring segment is
// shorter than two tangent lengths), as a dense polyline with the tangent heading per vertex. A waypoint
// list must not reverse on itself (a 180 degree corner has no arc).
std::vector<PathVertex> RoundCorners(const std::vector<Vector2>& waypoints, double radius);

// Poses every `step` metres of arc length along the dense path, from its start; the last pose is at the
// largest multiple of `step` not beyond the end.
std::vector<SE2> SamplePath(const std::vector<PathVertex>& path, double step);

// The TmgSimulator odometry covariance of a true step (dx, dy, dtheta) in the old pose's frame
// (docs/treemap.md §2): d = |(dx, dy, radius dtheta)|, sigma_t^2 = sigma^2 d, sigma_theta^2 = sigma_t^2 /
// radius^2, with the x-theta and y-theta terms of a heading error integrated along the step. Singular when d
// = 0.
Matrix3 OdometryCovariance(const SE2& step, double sigma, double radius);

// True when the closed segments p-q and a-b share a point.
bool SegmentsIntersect(const Vector2& p, const Vector2& q, const Vector2& a, const Vector2& b);

using Interval = std::pair<double, double>;
// Sorted union of the intervals (touching ones merged).
std::vector<Interval> MergeIntervals(std::vector<Interval> v);
// Merged intervals minus sorted, merged gaps.
std::vector<Interval> SubtractIntervals(const std::vector<Interval>& walls,
                                        const std::vector<Interval>& gaps);

// A floor plan's walls on axis-parallel lines, keyed by the line's coordinate in millimetres (so that
// 6 + 6.6 * 5 and 39 meet): rectangles' sides and the gaps cut in them, merged per line.
class WallLines {
 public:
  void AddRect(double x0, double y0, double x1, double y1);
  // A gap of `width` centred on `centre` in the wall whose normal is `inward` (axis-parallel).
  void AddGap(const Vector2& centre, const Vector2& inward, double width);
  // The walls with the gaps cut out, and the gaps, horizontal lines first, each in order of its coordinate.
  void Emit(std::vector<Segment>* walls, std::vector<Segment>* gaps) const;

 private:
  using Lines = std::map<long long, std::vector<Interval>>;
  Lines horizontal_, vertical_, horizontal_gaps_, vertical_gaps_;  // y -> x intervals, x -> y intervals
};

}  // namespace loopbench::sim_internal
