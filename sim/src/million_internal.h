#pragma once

// Internals of the million-landmark world (million.h): the story template (million_plan.cc), the ground
// floor joining the towers, and the grid-accelerated sensor (million_sensor.cc).

#include <cstdint>
#include <vector>

#include "loopbench/geometry/se2.h"
#include "loopbench/geometry/segment.h"
#include "loopbench/sim/million.h"
#include "loopbench/sim/random.h"

namespace loopbench::million_internal {

// Fixed geometry (metres): an 85 m x 92 m story, towers side by side every kTowerPitch metres in x.
inline constexpr double kStoryWidth = 85.0, kStoryHeight = 92.0;
inline constexpr double kTowerPitch = 100.0;
inline constexpr double kCorridorWidth = 2.0;

// One story in its own coordinates (the tower's plane offset is added by the caller).
struct StoryPlan {
  std::vector<Segment> walls;  // without passage_floor_wall
  std::vector<Segment> doors;  // the gaps, for drawing
  // Closes the entrance passage on every story but the ground floor.
  Segment passage_floor_wall;
  std::vector<Vector2> landmarks;
  Vector2 east = Vector2::Zero(), west = Vector2::Zero();  // elevator ride points on the corridor
  // The corridor loop counter-clockwise with every room visited: east -> west over the north half and
  // west -> east over the south half.
  std::vector<Vector2> north_half, south_half;
  int rooms = 0;
};

// The story template; the landmark spacing is drawn from `rng`.
StoryPlan MakeStoryPlan(Random& rng);

// Waypoints from an elevator point of tower `from` along the corridor ring (no rooms) to the entrance
// junction, down the passage, along the ground corridor to tower `to`, up its passage and
// counter-clockwise to its east elevator, in plane coordinates. `from_east` picks the start elevator.
std::vector<Vector2> TransferWaypoints(const StoryPlan& story, int from, bool from_east, int to);

// The ground corridor's walls and landmarks (plane coordinates) for `towers` towers, with the openings
// and link walls into every tower's passage; `owner` gets the tower whose x-share holds each landmark.
void MakeGroundCorridor(int towers, Random& rng, std::vector<Segment>* walls, std::vector<Vector2>* landmarks,
                        std::vector<int>* owner);

// The tower whose x-share of the plane holds x.
int TowerAt(double x, int towers);

// Walls and landmarks of one floor with a uniform grid over both, so that sensing looks at the 3 x 3
// cells around the robot only (cells are at least the sensor range wide).
class Floor {
 public:
  Floor() = default;
  Floor(std::vector<Segment> walls, std::vector<Vector2> landmarks, double cell);

  // Indices (ascending) of the landmarks within `range` and +-half_fov of the heading whose line of
  // sight crosses no wall.
  void Sense(const SE2& pose, double range, double half_fov, std::vector<int>* seen) const;

  const std::vector<Segment>& walls() const { return walls_; }
  const std::vector<Vector2>& landmarks() const { return landmarks_; }

 private:
  int CellIndex(const Vector2& p, int* cx, int* cy) const;

  std::vector<Segment> walls_;
  std::vector<Vector2> landmarks_;
  Vector2 origin_ = Vector2::Zero();
  double cell_ = 1;
  int cols_ = 0, rows_ = 0;
  // Compressed rows per cell: landmark and wall indices.
  std::vector<int> landmark_start_, landmark_index_, wall_start_, wall_index_;
  // Per-call scratch (Sense is not reentrant, the world is single-threaded).
  mutable std::vector<std::uint32_t> wall_stamp_;
  mutable std::uint32_t epoch_ = 0;
  mutable std::vector<int> near_walls_;
};

// One scheduled piece of the tour.
struct Event {
  enum Kind { kVisit, kRide, kTransfer } kind = kVisit;
  int tower = 0, story = 0;  // where the piece happens (the target story of a ride)
  int route = 0;             // kVisit: index into Routes (see million_world.cc); kTransfer: transfer index
  bool reversed = false;     // kVisit: drive the route backwards (clockwise)
  int turn_steps = 0;        // steps turning on the spot before the piece
  double turn = 0;           // total turn of those steps, rad
  int steps = 0;             // steps of the piece itself, without the turn
};

}  // namespace loopbench::million_internal

namespace loopbench {

struct MillionWorld::Impl {
  MillionOptions options;
  million_internal::StoryPlan story;
  million_internal::Floor upper;   // stories >= 1, story-local coordinates
  million_internal::Floor ground;  // every tower's ground floor and the corridor, plane coordinates
  std::vector<int> ground_owner;   // tower of each ground-floor landmark
  std::vector<Segment> corridor_walls;
  // Routes in story-local coordinates: [0] north half counter-clockwise (east -> west), [1] south half.
  std::vector<SE2> routes[2];
  std::vector<std::vector<SE2>> transfers;  // plane coordinates
  std::vector<million_internal::Event> events;
  int total_poses = 0;
  SE2 start;

  // Streaming state.
  int event = 0, turn_done = 0, piece_done = 0;
  double heading_shift = 0;  // 2 pi k added to the current route's headings
  bool started = false, finished = false;
  SE2 pose;  // true, heading unwrapped
  int tower = 0, story_index = 0;
  Random odometry_rng, sensor_rng;
  std::vector<std::vector<int>> upper_ids;  // per level (tower * stories + story), local index -> global id
  std::vector<int> ground_ids;
  std::vector<Vector2> true_landmarks;
  std::vector<int> landmark_levels;
  std::vector<int> seen;
  MillionStats stats;

  explicit Impl(const MillionOptions& o);
  void Observe(MillionStep* step);
};

}  // namespace loopbench
