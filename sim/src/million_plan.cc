// The story template of the million-landmark world (million.h) and the ground corridor joining the
// towers: rooms, corridor ring, elevators, entrance passage, wall landmarks and the driving routes.
// Layout in metres, landmark placement and the route: docs/worlds.md §million: generator details.

#include <algorithm>
#include <cmath>
#include <map>

#include "million_internal.h"
#include "sim_common.h"

namespace loopbench::million_internal {
namespace {

using sim_internal::Interval;

constexpr double kBand = 6.0;   // depth of the room bands
constexpr double kDoor = 1.0;   // door gap
constexpr double kInset = 0.9;  // distance of the room loop from the room's walls
constexpr double kLandmarkOffset = 0.15, kLandmarkMargin = 0.3;
constexpr double kSpacingMin = 0.5, kSpacingMax = 0.7;
constexpr double kElevatorY0 = 45.0, kElevatorY1 = 47.0;
constexpr double kPassageX0 = 41.5, kPassageX1 = 43.5;
constexpr double kRingLo = kBand + kCorridorWidth / 2;  // 7: ring centre lines
constexpr double kRingX1 = kStoryWidth - kRingLo, kRingY1 = kStoryHeight - kRingLo;
constexpr double kGroundY = -3.0;  // ground corridor centre line (walls at -4 and -2)

struct Rect {
  double x0, y0, x1, y1;
};

struct Room {
  Rect r;
  Vector2 door;    // centre of the gap in the corridor wall
  Vector2 inward;  // unit normal from the corridor into the room
};

// `count` rooms side by side along [lo, hi] of one band; `along_x` when the band runs in x.
void AddBand(double lo, double hi, int count, bool along_x, double band0, double band1, double door_at,
             const Vector2& inward, std::vector<Room>* rooms) {
  const double w = (hi - lo) / count;
  for (int i = 0; i < count; ++i) {
    const double a = lo + i * w, b = a + w, mid = (a + b) / 2;
    if (along_x) {
      rooms->push_back({{a, band0, b, band1}, Vector2(mid, door_at), inward});
    } else {
      rooms->push_back({{band0, a, band1, b}, Vector2(door_at, mid), inward});
    }
  }
}

// Landmarks along p -> q (margins kept at both ends), shifted by `offset`, spacing drawn from rng.
void LandmarkLine(const Vector2& p, const Vector2& q, const Vector2& offset, Random& rng,
                  std::vector<Vector2>* out) {
  const double length = (q - p).norm();
  const Vector2 u = (q - p) / length;
  for (double s = kLandmarkMargin + (kSpacingMax - kSpacingMin) * rng.Uniform();
       s <= length - kLandmarkMargin; s += kSpacingMin + (kSpacingMax - kSpacingMin) * rng.Uniform()) {
    out->push_back(p + s * u + offset);
  }
}

// Waypoints of one room visit from the corridor, for a robot travelling along u; `enter` and `leave`
// add the corridor centre-line point in front of the door.
void VisitRoom(const Room& room, const Vector2& u, bool enter, bool leave, std::vector<Vector2>* w) {
  const Vector2 n = room.inward;
  const double width = std::abs(u.x()) > 0.5 ? room.r.x1 - room.r.x0 : room.r.y1 - room.r.y0;
  const double depth = std::abs(n.x()) > 0.5 ? room.r.x1 - room.r.x0 : room.r.y1 - room.r.y0;
  const Vector2 c = room.door - n * (kCorridorWidth / 2);
  const Vector2 front = room.door + n * kInset;
  const Vector2 side = u * (width / 2 - kInset), deep = n * (depth - 2 * kInset);
  if (enter) w->push_back(c);
  w->insert(w->end(), {front, front - side, front - side + deep, front + side + deep, front + side, front});
  if (leave) w->push_back(c);
}

// The corridor leg a -> b with the visits of every room whose door opens on it. Where the next door is
// nearly opposite, the robot crosses the corridor straight from one room into the other, so that no
// corner is sharper than the rounding radius allows.
void Leg(const Vector2& a, const Vector2& b, const std::vector<Room>& rooms, std::vector<Vector2>* w) {
  constexpr double kCrossDirectly = 1.5;  // m along the corridor between opposite doors
  const double length = (b - a).norm();
  const Vector2 u = (b - a) / length;
  std::vector<std::pair<double, int>> on_leg;
  for (size_t r = 0; r < rooms.size(); ++r) {
    const Vector2 c = rooms[r].door - rooms[r].inward * (kCorridorWidth / 2);
    const double s = (c - a).dot(u);
    if (std::abs(sim_internal::Cross(u, c - a)) < 1e-6 && s > 1e-6 && s < length - 1e-6) {
      on_leg.push_back({s, static_cast<int>(r)});
    }
  }
  std::sort(on_leg.begin(), on_leg.end());
  auto crosses = [&](size_t i) {  // from room i straight into room i + 1
    return i + 1 < on_leg.size() && on_leg[i + 1].first - on_leg[i].first < kCrossDirectly &&
           rooms[on_leg[i].second].inward.dot(rooms[on_leg[i + 1].second].inward) < 0;
  };
  for (size_t i = 0; i < on_leg.size(); ++i) {
    VisitRoom(rooms[on_leg[i].second], u, i == 0 || !crosses(i - 1), !crosses(i), w);
  }
  w->push_back(b);
}

}  // namespace

StoryPlan MakeStoryPlan(Random& rng) {
  const double W = kStoryWidth, H = kStoryHeight, ci = kBand + kCorridorWidth;  // ci = 8
  std::vector<Room> rooms;
  // Outer band.
  AddBand(kBand, kPassageX0, 9, true, 0, kBand, kBand, Vector2(0, -1), &rooms);
  AddBand(kPassageX1, W - kBand, 9, true, 0, kBand, kBand, Vector2(0, -1), &rooms);
  AddBand(kBand, W - kBand, 18, true, H - kBand, H, H - kBand, Vector2(0, 1), &rooms);
  AddBand(kBand, H - kBand, 20, false, 0, kBand, kBand, Vector2(-1, 0), &rooms);
  AddBand(kBand, H - kBand, 20, false, W - kBand, W, W - kBand, Vector2(1, 0), &rooms);
  // Inner band (the elevators interrupt the east and west sides).
  const double core = ci + kBand;  // 14
  AddBand(core, W - core, 14, true, ci, core, ci, Vector2(0, 1), &rooms);
  AddBand(core, W - core, 14, true, H - core, H - ci, H - ci, Vector2(0, -1), &rooms);
  for (const auto& [lo, hi] : {Interval{core, kElevatorY0}, Interval{kElevatorY1, H - core}}) {
    AddBand(lo, hi, 8, false, ci, core, ci, Vector2(1, 0), &rooms);
    AddBand(lo, hi, 8, false, W - core, W - ci, W - ci, Vector2(-1, 0), &rooms);
  }

  StoryPlan plan;
  plan.rooms = static_cast<int>(rooms.size());
  sim_internal::WallLines lines;
  for (const Room& room : rooms) {
    lines.AddRect(room.r.x0, room.r.y0, room.r.x1, room.r.y1);
    lines.AddGap(room.door, room.inward, kDoor);
  }
  const std::vector<Rect> closed = {{0, 0, kBand, kBand},
                                    {W - kBand, 0, W, kBand},
                                    {0, H - kBand, kBand, H},
                                    {W - kBand, H - kBand, W, H},
                                    {ci, ci, core, core},
                                    {W - core, ci, W - ci, core},
                                    {ci, H - core, core, H - ci},
                                    {W - core, H - core, W - ci, H - ci},
                                    {core, core, W - core, H - core},
                                    {ci + 2, kElevatorY0, core, kElevatorY1},
                                    {W - core, kElevatorY0, W - ci - 2, kElevatorY1}};
  for (const Rect& r : closed) lines.AddRect(r.x0, r.y0, r.x1, r.y1);
  lines.Emit(&plan.walls, &plan.doors);
  plan.passage_floor_wall = {Vector2(kPassageX0, 0), Vector2(kPassageX1, 0)};

  // Landmarks: room side walls, corridor faces of the inner corner blocks, passage walls.
  for (const Room& room : rooms) {
    const Vector2 n = room.inward, u(-n.y(), n.x());
    const double depth = std::abs(n.x()) > 0.5 ? room.r.x1 - room.r.x0 : room.r.y1 - room.r.y0;
    const double width = std::abs(n.x()) > 0.5 ? room.r.y1 - room.r.y0 : room.r.x1 - room.r.x0;
    for (const double sign : {-1.0, 1.0}) {
      const Vector2 p = room.door + sign * u * (width / 2);
      LandmarkLine(p, p + n * depth, -sign * u * kLandmarkOffset, rng, &plan.landmarks);
    }
  }
  const double off = kLandmarkOffset;
  LandmarkLine(Vector2(ci, ci), Vector2(ci, core), Vector2(-off, 0), rng, &plan.landmarks);
  LandmarkLine(Vector2(ci, ci), Vector2(core, ci), Vector2(0, -off), rng, &plan.landmarks);
  LandmarkLine(Vector2(W - ci, ci), Vector2(W - ci, core), Vector2(off, 0), rng, &plan.landmarks);
  LandmarkLine(Vector2(W - ci, ci), Vector2(W - core, ci), Vector2(0, -off), rng, &plan.landmarks);
  LandmarkLine(Vector2(ci, H - ci), Vector2(ci, H - core), Vector2(-off, 0), rng, &plan.landmarks);
  LandmarkLine(Vector2(ci, H - ci), Vector2(core, H - ci), Vector2(0, off), rng, &plan.landmarks);
  LandmarkLine(Vector2(W - ci, H - ci), Vector2(W - ci, H - core), Vector2(off, 0), rng, &plan.landmarks);
  LandmarkLine(Vector2(W - ci, H - ci), Vector2(W - core, H - ci), Vector2(0, off), rng, &plan.landmarks);
  LandmarkLine(Vector2(kPassageX0, 0), Vector2(kPassageX0, kBand), Vector2(off, 0), rng, &plan.landmarks);
  LandmarkLine(Vector2(kPassageX1, 0), Vector2(kPassageX1, kBand), Vector2(-off, 0), rng, &plan.landmarks);

  // Routes.
  const double ym = (kElevatorY0 + kElevatorY1) / 2;
  plan.east = Vector2(kRingX1, ym);
  plan.west = Vector2(kRingLo, ym);
  const Vector2 sw(kRingLo, kRingLo), se(kRingX1, kRingLo), ne(kRingX1, kRingY1), nw(kRingLo, kRingY1);
  plan.north_half = {plan.east};
  Leg(plan.east, ne, rooms, &plan.north_half);
  Leg(ne, nw, rooms, &plan.north_half);
  Leg(nw, plan.west, rooms, &plan.north_half);
  plan.south_half = {plan.west};
  Leg(plan.west, sw, rooms, &plan.south_half);
  Leg(sw, se, rooms, &plan.south_half);
  Leg(se, plan.east, rooms, &plan.south_half);
  return plan;
}

std::vector<Vector2> TransferWaypoints(const StoryPlan& story, int from, bool from_east, int to) {
  const Vector2 of(from * kTowerPitch, 0), ot(to * kTowerPitch, 0);
  const Vector2 sw(kRingLo, kRingLo), se(kRingX1, kRingLo);
  const Vector2 junction((kPassageX0 + kPassageX1) / 2, kRingLo), ground(junction.x(), kGroundY);
  std::vector<Vector2> w;
  if (from_east) {
    w = {of + story.east, of + se};
  } else {
    w = {of + story.west, of + sw};
  }
  if (from == to) {  // one tower: round the ring's south side to the east elevator
    if (from_east) return {};
    w.insert(w.end(), {of + se, of + story.east});
    return w;
  }
  w.insert(w.end(), {of + junction, of + ground, ot + ground, ot + junction, ot + se, ot + story.east});
  return w;
}

void MakeGroundCorridor(int towers, Random& rng, std::vector<Segment>* walls, std::vector<Vector2>* landmarks,
                        std::vector<int>* owner) {
  const double y0 = kGroundY - kCorridorWidth / 2, y1 = kGroundY + kCorridorWidth / 2;
  const double x0 = (kPassageX0 + kPassageX1) / 2 - 5;
  const double x1 = (towers - 1) * kTowerPitch + (kPassageX0 + kPassageX1) / 2 + 5;
  const size_t first = landmarks->size();
  walls->push_back({Vector2(x0, y0), Vector2(x1, y0)});
  walls->push_back({Vector2(x0, y0), Vector2(x0, y1)});
  walls->push_back({Vector2(x1, y0), Vector2(x1, y1)});
  LandmarkLine(Vector2(x0, y0), Vector2(x1, y0), Vector2(0, kLandmarkOffset), rng, landmarks);
  double x = x0;
  for (int t = 0; t <= towers; ++t) {
    const double next = t < towers ? t * kTowerPitch + kPassageX0 : x1;
    walls->push_back({Vector2(x, y1), Vector2(next, y1)});
    LandmarkLine(Vector2(x, y1), Vector2(next, y1), Vector2(0, -kLandmarkOffset), rng, landmarks);
    if (t < towers) {  // the link from the corridor up to the tower's passage
      for (const double px : {kPassageX0, kPassageX1}) {
        walls->push_back({Vector2(t * kTowerPitch + px, y1), Vector2(t * kTowerPitch + px, 0)});
      }
      x = t * kTowerPitch + kPassageX1;
    }
  }
  for (size_t i = first; i < landmarks->size(); ++i) owner->push_back(TowerAt((*landmarks)[i].x(), towers));
}

int TowerAt(double x, int towers) {
  const int t = static_cast<int>(std::floor((x - (kStoryWidth - kTowerPitch) / 2) / kTowerPitch));
  return std::clamp(t, 0, towers - 1);
}

}  // namespace loopbench::million_internal
