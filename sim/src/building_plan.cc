// The fixed floor plan of the synthetic DLR-like building (building.h): rooms, closed blocks, corridors,
// doors, and the corridor tour; walls merged per line with the door gaps cut out.

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <utility>
#include <vector>

#include "loopbench/sim/building.h"
#include "sim_common.h"

namespace loopbench {
namespace {

constexpr double kWidth = 60.0, kHeight = 45.0;
constexpr double kBand = 6.0;                     // depth of the outer room bands
constexpr double kCorridor = 2.0;                 // corridor width
constexpr double kDoor = 1.0;                     // door gap width
constexpr double kCross1 = 22.0, kCross2 = 38.0;  // cross-corridor centre lines

BuildingRect Rect(double x0, double y0, double x1, double y1) { return {Vector2(x0, y0), Vector2(x1, y1)}; }

}  // namespace

BuildingPlan MakeBuildingPlan() {
  BuildingPlan plan;
  plan.width = kWidth;
  plan.height = kHeight;
  plan.corridor_width = kCorridor;
  auto room = [&](const BuildingRect& bounds, const Vector2& door, const Vector2& inward) {
    plan.rooms.push_back({bounds, door, inward});
  };
  // Outer bands: 8 rooms along the bottom and the top, 5 on each side.
  const int across = 8, down = 5;
  const double room_w = (kWidth - 2 * kBand) / across, room_h = (kHeight - 2 * kBand) / down;
  for (int i = 0; i < across; ++i) {
    const double x0 = kBand + i * room_w, x1 = x0 + room_w, xc = (x0 + x1) / 2;
    room(Rect(x0, 0, x1, kBand), Vector2(xc, kBand), Vector2(0, -1));
    room(Rect(x0, kHeight - kBand, x1, kHeight), Vector2(xc, kHeight - kBand), Vector2(0, 1));
  }
  for (int j = 0; j < down; ++j) {
    const double y0 = kBand + j * room_h, y1 = y0 + room_h, yc = (y0 + y1) / 2;
    room(Rect(0, y0, kBand, y1), Vector2(kBand, yc), Vector2(-1, 0));
    room(Rect(kWidth - kBand, y0, kWidth, y1), Vector2(kWidth - kBand, yc), Vector2(1, 0));
  }
  // One room in each inner block, its door on a cross corridor.
  const double lo = kBand + kCorridor, hi = kHeight - kBand - kCorridor;  // 8 and 37
  const double c1w = kCross1 - kCorridor / 2, c1e = kCross1 + kCorridor / 2;
  const double c2w = kCross2 - kCorridor / 2, c2e = kCross2 + kCorridor / 2;
  room(Rect(c1w - 6, 20, c1w, 26), Vector2(c1w, 23), Vector2(-1, 0));
  room(Rect(c1e, 12, c1e + 6, 18), Vector2(c1e, 15), Vector2(1, 0));
  room(Rect(c2e, 20, c2e + 6, 26), Vector2(c2e, 23), Vector2(1, 0));

  sim_internal::WallLines b;
  auto add_rect = [&b](const BuildingRect& r) { b.AddRect(r.min.x(), r.min.y(), r.max.x(), r.max.y()); };
  for (const BuildingRoom& r : plan.rooms) {
    add_rect(r.bounds);
    b.AddGap(r.door, r.inward, kDoor);
    plan.floors.push_back(r.bounds);
  }
  // Closed corner squares and inner blocks.
  const double xe = kWidth - kBand, ye = kHeight - kBand;
  for (const BuildingRect& r :
       {Rect(0, 0, kBand, kBand), Rect(xe, 0, kWidth, kBand), Rect(0, ye, kBand, kHeight),
        Rect(xe, ye, kWidth, kHeight), Rect(lo, lo, c1w, hi), Rect(c1e, lo, c2w, hi),
        Rect(c2e, lo, kWidth - lo, hi)}) {
    add_rect(r);
  }
  // Corridor floors, not overlapping.
  for (const BuildingRect& r :
       {Rect(kBand, kBand, xe, lo), Rect(kBand, hi, xe, ye), Rect(kBand, lo, lo, hi),
        Rect(kWidth - lo, lo, xe, hi), Rect(c1w, lo, c1e, hi), Rect(c2w, lo, c2e, hi)}) {
    plan.floors.push_back(r);
  }
  b.Emit(&plan.walls, &plan.doors);

  // The tour: the ring (west from the bottom of the left cross corridor), up the left cross corridor, east
  // along the top middle, down the right cross corridor, west back to the start.
  const double yb = kBand + kCorridor / 2, yt = kHeight - kBand - kCorridor / 2;
  const double xl = kBand + kCorridor / 2, xr = kWidth - kBand - kCorridor / 2;
  const Vector2 b1(kCross1, yb), bl(xl, yb), tl(xl, yt), t1(kCross1, yt), t2(kCross2, yt), tr(xr, yt),
      br(xr, yb), b2(kCross2, yb);
  plan.tour = {b1, bl, tl, t1, t2, tr, br, b2, b1, t1, t2, b2, b1};
  return plan;
}

bool Occluded(const BuildingPlan& plan, const Vector2& p, const Vector2& q) {
  for (const Segment& w : plan.walls) {
    if (sim_internal::SegmentsIntersect(p, q, w.a, w.b)) return true;
  }
  return false;
}

nlohmann::json FloorPlanJson(const BuildingPlan& plan) {
  auto list = [](const std::vector<Segment>& segments) {
    nlohmann::json out = nlohmann::json::array();
    for (const Segment& s : segments) out.push_back({s.a.x(), s.a.y(), s.b.x(), s.b.y()});
    return out;
  };
  return {{"walls", list(plan.walls)}, {"doors", list(plan.doors)}};
}

}  // namespace loopbench
