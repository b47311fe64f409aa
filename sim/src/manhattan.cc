#include "loopbench/sim/manhattan.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include "loopbench/geometry/angles.h"
#include "loopbench/model/invalid.h"
#include "loopbench/model/validate.h"
#include "loopbench/report/json_fields.h"
#include "loopbench/sim/random.h"

// Calibration (the defaults in manhattan.h). The walk constants are counts on M3500's true path (rebuilt by
// rounding the noisy odometry of manhattanOlson3500.g2o): block 4 m, intersection choices 45 straight / 273
// left / 276 right / 280 U-turn of 874. The closure constants were fitted by simulating the closure model on
// that same true path (so the fit does not depend on our walk), 20 replicates per setting, until its
// histogram by distance, the saturation of closures per pose and the number of poses emitting 0, 1, 2, ...
// closures matched M3500:
//   w(d) = 1 / (1 + (d / 0.9 m)^4) follows M3500's per-candidate closure rate relative to 0 m
//     (data: 1 m 0.38, 1.41 m 0.17, 2 m 0.05, 3 m 0.01, 4 m 0.004; w: 0.40, 0.14, 0.04, 0.008, 0.003);
//   closure_miss_weight = 2 gives the saturation (M3500 / model on its path: a lone same-cell candidate
//     closes 0.275 / 0.268 of the time; d = 0 closures per pose with 6 same-cell candidates 0.50 / 0.49);
//   closure_attempts sets the total: on M3500's own path 1.16 gives 2088 and 1.2 gives 2169 (M3500: 2099);
//     our walk is on average a little less compact than that one draw, and 1.2 gives 2105 for seed 1 and
//     mean 2034, sd 211 over seeds 1..50 (the walk itself varies from seed to seed).
// Not reproduced: M3500 has 145 duplicate closures, the model about 95-115 (M3500's are more clustered than
// independent attempts make them), and M3500 has no closure at 3.61 m or 4.24 m where the model puts a few.

namespace loopbench {
namespace {

// Knuth's product-of-uniforms method: exact, platform-independent, fine for small means.
int Poisson(Random& rng, double mean) {
  const double limit = std::exp(-mean);
  int k = 0;
  for (double p = rng.Uniform(); p > limit; p *= rng.Uniform()) ++k;
  return k;
}

int FloorMod(int a, int b) { return ((a % b) + b) % b; }

std::uint64_t CellKey(int x, int y) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(x)) << 32) | static_cast<std::uint32_t>(y);
}

// Heading of direction d (0: +x, 1: +y, 2: -x, 3: -y), wrapped to [-pi, pi) as NormalizeAngle would.
constexpr double kHeading[4] = {0.0, std::numbers::pi / 2, -std::numbers::pi, -std::numbers::pi / 2};
constexpr int kDx[4] = {1, 0, -1, 0}, kDy[4] = {0, 1, 0, -1};

struct Cell {
  int x, y, dir;
};

// The exact relative pose of b in a's frame (integer rotation, so that the truth has no rounding).
SE2 TrueBetween(const Cell& a, const Cell& b, double step) {
  int dx = b.x - a.x, dy = b.y - a.y;
  for (int r = 0; r < a.dir; ++r) {  // rotate by -90 degrees
    std::swap(dx, dy);
    dy = -dy;
  }
  return SE2(step * dx, step * dy, kHeading[FloorMod(b.dir - a.dir, 4)]);
}

struct Closure {
  int newer, older;
};

}  // namespace

bool ManhattanOptions::IsValid(std::string* error) const {
  auto finite = [](double v) { return std::isfinite(v); };
  if (poses < 2) return Invalid(error, "poses must be at least 2");
  if (poses > 100000000) return Invalid(error, "poses must be at most 100000000");
  if (!(grid_step > 0 && finite(grid_step))) return Invalid(error, "grid_step must be positive");
  if (block < 1 || block > 1000) return Invalid(error, "block must be in [1, 1000]");
  if (!(straight_probability >= 0 && left_probability >= 0 && right_probability >= 0 &&
        straight_probability + left_probability + right_probability <= 1 + 1e-12)) {
    return Invalid(error, "straight/left/right probabilities must be non-negative and sum to at most 1");
  }
  if (closure_min_separation < 1) return Invalid(error, "closure_min_separation must be at least 1");
  if (!(max_closure_distance >= 0 && max_closure_distance <= 20 * grid_step))
    return Invalid(error, "max_closure_distance must be in [0, 20 grid steps]");
  if (!(closure_attempts >= 0 && closure_attempts <= 50))
    return Invalid(error, "closure_attempts must be in [0, 50]");
  if (!(closure_miss_weight >= 0 && finite(closure_miss_weight)))
    return Invalid(error, "closure_miss_weight must be non-negative");
  if (!(closure_falloff_distance > 0 && finite(closure_falloff_distance) && closure_falloff_power > 0 &&
        finite(closure_falloff_power))) {
    return Invalid(error, "closure falloff distance and power must be positive");
  }
  if (!(noise_sigma > 0 && finite(noise_sigma))) return Invalid(error, "noise_sigma must be positive");
  if (!(extra_rotation_sigma >= 0 && finite(extra_rotation_sigma)))
    return Invalid(error, "extra_rotation_sigma must be non-negative");
  return true;
}

LOOPBENCH_JSON_FIELDS(ManhattanOptions, poses, seed, grid_step, block, straight_probability, left_probability,
                      right_probability, closure_min_separation, max_closure_distance, closure_attempts,
                      closure_miss_weight, closure_falloff_distance, closure_falloff_power, newer_first,
                      noise_sigma, extra_rotation_sigma)

nlohmann::json ManhattanOptions::ToJson() const {
  nlohmann::json j = *this;
  j["u_turn_probability"] = 1 - straight_probability - left_probability - right_probability;
  return j;
}

nlohmann::json ManhattanStats::ToJson() const {
  nlohmann::json histogram = nlohmann::json::array();
  for (const auto& [d2, count] : closures_by_squared_distance) {
    histogram.push_back({{"squared_steps", d2},
                         {"distance_steps", std::round(std::sqrt(static_cast<double>(d2)) * 100) / 100},
                         {"count", count}});
  }
  return {{"poses", poses},
          {"odometry_edges", odometry_edges},
          {"loop_closures", loop_closures},
          {"duplicate_closures", duplicate_closures},
          {"repeated_pairs", repeated_pairs},
          {"closure_distance_histogram", histogram},
          {"closures_per_pose", closures_per_pose},
          {"separation", {{"min", min_separation}, {"median", median_separation}, {"max", max_separation}}},
          {"steps", {{"straight", straight}, {"left", left}, {"right", right}, {"u_turn", u_turn}}},
          {"span", {{"x_min", x_min}, {"x_max", x_max}, {"y_min", y_min}, {"y_max", y_max}}},
          {"distinct_cells", distinct_cells},
          {"busiest_cell_visits", busiest_cell_visits}};
}

nlohmann::json M3500ReferenceStats() {
  return {{"source",
           "manhattanOlson3500.g2o and its true path, numbers from docs/sgd.md §2.1; "
           "intersection choices counted on the true path rebuilt from the file's odometry"},
          {"poses", 3500},
          {"odometry_edges", 3499},
          {"loop_closures", 2099},
          {"loop_closures_paper", 2100},
          {"duplicate_closures", 145},
          {"repeated_pairs", 136},
          {"closure_distance_histogram",
           {{{"distance_steps", 0}, {"count", 944}},
            {{"distance_steps", 1}, {"count", 812}},
            {{"distance_steps", 1.41}, {"count", 115}},
            {{"distance_steps", 2}, {"count", 103}},
            {{"distance_steps", 2.24}, {"count", 33}},
            {{"distance_steps", 2.83}, {"count", 13}},
            {{"distance_steps", 3}, {"count", 20}},
            {{"distance_steps", 3.16}, {"count", 34}},
            {{"distance_steps", 3.61}, {"count", 0}},
            {{"distance_steps", 4}, {"count", 14}},
            {{"distance_steps", 4.12}, {"count", 10}},
            {{"distance_steps", 4.24}, {"count", 0}},
            {{"distance_steps", 4.47}, {"count", 1}}}},
          {"closures_per_pose", {2126, 860, 353, 122, 29, 9, 1}},
          {"separation", {{"min", 4}, {"median", 64}, {"max", 2815}}},
          {"steps", {{"straight", 2670}, {"left", 273}, {"right", 276}, {"u_turn", 280}}},
          {"intersection_choices",
           {{"block", 4}, {"straight", 45}, {"left", 273}, {"right", 276}, {"u_turn", 280}}},
          {"span", {{"x_min", -45}, {"x_max", 43}, {"y_min", -44}, {"y_max", 12}}},
          {"distinct_cells", 1069},
          {"busiest_cell_visits", 23},
          {"noise_sigma", 0.02236}};
}

namespace {

// The true walk: a cell and heading per pose, and the turn counts.
std::vector<Cell> Walk(const ManhattanOptions& o, Random& walk_rng, ManhattanStats* s) {
  const int n = o.poses;
  std::vector<Cell> cells;
  cells.reserve(n);
  cells.push_back({0, 0, 0});
  for (int k = 1; k < n; ++k) {
    Cell c = cells.back();
    int turn = 0;  // 0 straight, 1 left, 2 U-turn, 3 right
    if (FloorMod(c.x + 1, o.block) == 0 && FloorMod(c.y, o.block) == 0) {
      const double u = walk_rng.Uniform();
      if (u < o.straight_probability) {
        turn = 0;
      } else if (u < o.straight_probability + o.left_probability) {
        turn = 1;
      } else if (u < o.straight_probability + o.left_probability + o.right_probability) {
        turn = 3;
      } else {
        turn = 2;
      }
    }
    (turn == 0 ? s->straight : turn == 1 ? s->left : turn == 2 ? s->u_turn : s->right)++;
    c.dir = (c.dir + turn) % 4;
    c.x += kDx[c.dir];
    c.y += kDy[c.dir];
    cells.push_back(c);
  }
  return cells;
}

SE2 TruePose(const ManhattanOptions& o, const Cell& c) {
  return SE2(o.grid_step * c.x, o.grid_step * c.y, kHeading[c.dir]);
}

struct Offset {
  int dx, dy, d2;
};

struct Neighbour {
  int cell, d2;
};

// Spatial hash: every visited cell gets a dense index; poses are listed by cell in increasing order
// (counting sort), and each cell keeps the list of visited cells within range with their squared distance.
struct Neighbourhood {
  std::vector<int> cell_of_pose, first_pose, poses_by_cell, first_neighbour;
  std::vector<Neighbour> neighbours;
  int num_cells = 0;
};

Neighbourhood BuildNeighbourhood(const std::vector<Cell>& cells, const std::vector<Offset>& offsets,
                                 ManhattanStats* s) {
  const int n = static_cast<int>(cells.size());
  Neighbourhood h;
  std::unordered_map<std::uint64_t, int> cell_index;
  cell_index.reserve(static_cast<size_t>(n) / 2);
  h.cell_of_pose.resize(n);
  for (int k = 0; k < n; ++k) {
    const auto [it, inserted] =
        cell_index.try_emplace(CellKey(cells[k].x, cells[k].y), static_cast<int>(cell_index.size()));
    h.cell_of_pose[k] = it->second;
  }
  const int num_cells = h.num_cells = static_cast<int>(cell_index.size());
  h.first_pose.assign(num_cells + 1, 0);
  h.poses_by_cell.resize(n);
  for (int k = 0; k < n; ++k) ++h.first_pose[h.cell_of_pose[k] + 1];
  for (int c = 0; c < num_cells; ++c) {
    s->busiest_cell_visits = std::max(s->busiest_cell_visits, h.first_pose[c + 1]);
    h.first_pose[c + 1] += h.first_pose[c];
  }
  {
    std::vector<int> fill(h.first_pose.begin(), h.first_pose.end() - 1);
    for (int k = 0; k < n; ++k) h.poses_by_cell[fill[h.cell_of_pose[k]]++] = k;
  }
  h.first_neighbour.assign(num_cells + 1, 0);
  std::vector<int> cell_x(num_cells), cell_y(num_cells);
  for (int k = 0; k < n; ++k) {
    cell_x[h.cell_of_pose[k]] = cells[k].x;
    cell_y[h.cell_of_pose[k]] = cells[k].y;
  }
  for (int c = 0; c < num_cells; ++c) {
    for (const Offset& off : offsets) {
      const auto it = cell_index.find(CellKey(cell_x[c] + off.dx, cell_y[c] + off.dy));
      if (it != cell_index.end()) h.neighbours.push_back({it->second, off.d2});
    }
    h.first_neighbour[c + 1] = static_cast<int>(h.neighbours.size());
  }
  return h;
}

// The loop closures (newer, older) in the order drawn, with their statistics in *s.
std::vector<Closure> FindClosures(const ManhattanOptions& o, const std::vector<Cell>& cells,
                                  Random& closure_rng, ManhattanStats* s) {
  // Cell offsets within range, and the closure weight at each squared distance.
  const int n = o.poses;
  const int reach = static_cast<int>(std::floor(o.max_closure_distance / o.grid_step + 1e-9));
  const double max_d2 = std::pow(o.max_closure_distance / o.grid_step, 2) * (1 + 1e-12);
  std::vector<Offset> offsets;
  for (int dx = -reach; dx <= reach; ++dx) {
    for (int dy = -reach; dy <= reach; ++dy) {
      if (dx * dx + dy * dy <= max_d2) offsets.push_back({dx, dy, dx * dx + dy * dy});
    }
  }
  std::vector<double> weight(2 * reach * reach + 1, 0.0);
  for (size_t d2 = 0; d2 < weight.size(); ++d2) {
    const double d = o.grid_step * std::sqrt(static_cast<double>(d2));
    weight[d2] = 1.0 / (1.0 + std::pow(d / o.closure_falloff_distance, o.closure_falloff_power));
  }
  const Neighbourhood h = BuildNeighbourhood(cells, offsets, s);
  s->distinct_cells = h.num_cells;

  // eligible[c] = how many of cell c's poses are old enough to close with the current pose (a prefix of
  // its list, since the lists are in pose order). An attempt picks a cell with probability
  // eligible * w(d) / total, then one of its eligible poses uniformly: the same as picking a pose with
  // probability w(d) / total, in O(neighbouring cells) instead of O(candidates).
  std::vector<int> eligible(h.num_cells, 0);
  std::vector<Closure> closures;
  closures.reserve(static_cast<size_t>(o.closure_attempts * n) + 16);
  std::vector<int> chosen, separations, by_d2(weight.size(), 0);
  separations.reserve(closures.capacity());
  for (int k = 0; k < n; ++k) {
    if (const int j = k - o.closure_min_separation; j >= 0) ++eligible[h.cell_of_pose[j]];
    const int c = h.cell_of_pose[k];
    const auto begin = h.neighbours.begin() + h.first_neighbour[c],
               end = h.neighbours.begin() + h.first_neighbour[c + 1];
    double total = o.closure_miss_weight;
    bool any = false;
    for (auto nb = begin; nb != end; ++nb) {
      total += eligible[nb->cell] * weight[nb->d2];
      any |= eligible[nb->cell] * weight[nb->d2] > 0;
    }
    chosen.clear();
    if (any && total > 0) {
      for (int a = Poisson(closure_rng, o.closure_attempts); a > 0; --a) {
        double u = closure_rng.Uniform() * total - o.closure_miss_weight;
        if (u < 0) continue;
        const Neighbour* hit = nullptr;  // the last cell with weight if rounding runs u past the end
        for (auto nb = begin; nb != end; ++nb) {
          const double cell_weight = eligible[nb->cell] * weight[nb->d2];
          if (cell_weight <= 0) continue;
          hit = &*nb;
          if (u < cell_weight) break;
          u -= cell_weight;
        }
        const int pick = std::clamp(static_cast<int>(u / weight[hit->d2]), 0, eligible[hit->cell] - 1);
        const int j = h.poses_by_cell[h.first_pose[hit->cell] + pick];
        chosen.push_back(j);
        closures.push_back({k, j});
        ++by_d2[hit->d2];
        separations.push_back(k - j);
      }
    }
    if (s->closures_per_pose.size() <= chosen.size()) s->closures_per_pose.resize(chosen.size() + 1, 0);
    ++s->closures_per_pose[chosen.size()];
    std::sort(chosen.begin(), chosen.end());
    for (size_t i = 1; i < chosen.size(); ++i) {
      if (chosen[i] != chosen[i - 1]) continue;
      ++s->duplicate_closures;
      if (i == 1 || chosen[i - 2] != chosen[i]) ++s->repeated_pairs;
    }
  }

  if (!separations.empty()) {
    const auto [lo, hi] = std::minmax_element(separations.begin(), separations.end());
    s->min_separation = *lo;
    s->max_separation = *hi;
    auto mid = separations.begin() + static_cast<std::ptrdiff_t>(separations.size() / 2);
    std::nth_element(separations.begin(), mid, separations.end());
    s->median_separation = *mid;
  }
  for (size_t d2 = 0; d2 < by_d2.size(); ++d2) {
    const bool on_grid = std::any_of(offsets.begin(), offsets.end(),
                                     [&](const Offset& off) { return off.d2 == static_cast<int>(d2); });
    if (on_grid) s->closures_by_squared_distance.emplace_back(static_cast<int>(d2), by_d2[d2]);
  }
  return closures;
}

// Measurements and dead reckoning, into the sink in the order documented in manhattan.h.
void Emit(const ManhattanOptions& o, const std::vector<Cell>& cells, const std::vector<Closure>& closures,
          Random& noise_rng, Random& rotation_rng, ManhattanSink* sink) {
  const int n = o.poses;
  const double var_xy = o.noise_sigma * o.noise_sigma;
  const double var_theta = var_xy + o.extra_rotation_sigma * o.extra_rotation_sigma;
  Matrix3 information = Matrix3::Zero();
  information.diagonal() << 1 / var_xy, 1 / var_xy, 1 / var_theta;
  auto measure = [&](int from, int to) {
    const SE2 t = TrueBetween(cells[from], cells[to], o.grid_step);
    const double nx = noise_rng.Normal(o.noise_sigma), ny = noise_rng.Normal(o.noise_sigma),
                 nt = noise_rng.Normal(o.noise_sigma);
    const double extra = o.extra_rotation_sigma > 0 ? rotation_rng.Normal(o.extra_rotation_sigma) : 0.0;
    return SE2(t.x() + nx, t.y() + ny, t.theta() + nt + extra);
  };
  sink->Begin(n, static_cast<std::int64_t>(n - 1) + static_cast<std::int64_t>(closures.size()));
  SE2 dead_reckoning = TruePose(o, cells[0]);
  sink->Pose(0, dead_reckoning, dead_reckoning);
  for (int k = 1; k < n; ++k) {
    const SE2 z = measure(k - 1, k);
    dead_reckoning = dead_reckoning * z;
    sink->Pose(k, SE2(dead_reckoning.translation(), NormalizeAngle(dead_reckoning.theta())),
               TruePose(o, cells[k]));
    sink->Edge(k - 1, k, z, information);
  }
  for (const Closure& c : closures) {
    const int from = o.newer_first ? c.newer : c.older, to = o.newer_first ? c.older : c.newer;
    sink->Edge(from, to, measure(from, to), information);
  }
}

// Collects the world into a Problem2D (ids are the indices) and the true poses.
class ProblemSink : public ManhattanSink {
 public:
  explicit ProblemSink(ManhattanWorld* world) : world_(world) {}
  void Begin(int poses, std::int64_t edges) override {
    world_->problem.poses.reserve(poses);
    world_->problem.edges.reserve(static_cast<size_t>(edges));
    world_->true_poses.reserve(poses);
  }
  void Pose(int index, const SE2& estimate, const SE2& truth) override {
    world_->problem.poses.push_back({index, estimate, 0});
    world_->true_poses.push_back(truth);
  }
  void Edge(int from, int to, const SE2& measurement, const Matrix3& information) override {
    world_->problem.edges.push_back({from, to, measurement, information, 0});
  }

 private:
  ManhattanWorld* world_;
};

class StoreSink : public ManhattanSink {
 public:
  explicit StoreSink(SgdConstraintStore* store) : store_(store) {}
  void Begin(int poses, std::int64_t edges) override { store_->Reserve(poses, edges); }
  void Pose(int, const SE2& estimate, const SE2&) override { store_->AddPose(estimate); }
  void Edge(int from, int to, const SE2& measurement, const Matrix3& information) override {
    store_->AddConstraint(from, to, measurement, information);
  }

 private:
  SgdConstraintStore* store_;
};

}  // namespace

ManhattanStats StreamManhattan(const ManhattanOptions& o, ManhattanSink* sink) {
  if (std::string why; !o.IsValid(&why)) throw std::invalid_argument("ManhattanOptions: " + why);
  Random walk_rng = Random::Stream(o.seed, 1), closure_rng = Random::Stream(o.seed, 2),
         noise_rng = Random::Stream(o.seed, 3), rotation_rng = Random::Stream(o.seed, 4);
  ManhattanStats s;
  s.poses = o.poses;
  const std::vector<Cell> cells = Walk(o, walk_rng, &s);
  // The search's spatial hash is gone before the sink receives anything.
  const std::vector<Closure> closures = FindClosures(o, cells, closure_rng, &s);
  s.odometry_edges = o.poses - 1;
  s.loop_closures = static_cast<int>(closures.size());
  s.x_min = s.x_max = TruePose(o, cells[0]).x();
  s.y_min = s.y_max = TruePose(o, cells[0]).y();
  for (const Cell& c : cells) {
    const SE2 pose = TruePose(o, c);
    s.x_min = std::min(s.x_min, pose.x());
    s.x_max = std::max(s.x_max, pose.x());
    s.y_min = std::min(s.y_min, pose.y());
    s.y_max = std::max(s.y_max, pose.y());
  }
  Emit(o, cells, closures, noise_rng, rotation_rng, sink);
  return s;
}

ManhattanWorld GenerateManhattan(const ManhattanOptions& o) {
  ManhattanWorld world;
  ProblemSink sink(&world);
  world.stats = StreamManhattan(o, &sink);
  Problem2D& p = world.problem;
  p.source = "manhattan seed " + std::to_string(o.seed) + " poses " + std::to_string(o.poses);
  p.ReindexVertices();
  Validate(p);
  return world;
}

SgdConstraintStore GenerateManhattanSgdStore(const ManhattanOptions& o, ManhattanStats* stats) {
  SgdConstraintStore store;
  StoreSink sink(&store);
  ManhattanStats s = StreamManhattan(o, &sink);
  if (stats) *stats = std::move(s);
  return store;
}

}  // namespace loopbench
