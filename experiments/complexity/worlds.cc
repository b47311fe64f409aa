#include "worlds.h"

#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "loopbench/sim/building.h"
#include "loopbench/sim/million.h"

namespace loopbench::complexity {
namespace {

// The building's problem cut into robot steps (pose ids are 0..P-1 in driving order, odometry k-1 -> k).
class BuildingStream : public StepStream {
 public:
  explicit BuildingStream(std::uint64_t seed) {
    BuildingOptions options;
    options.seed = seed;
    const BuildingWorld world = GenerateBuilding(options);
    const Problem2D& p = world.problem;
    steps_.resize(p.poses.size());
    for (size_t k = 0; k < p.poses.size(); ++k) {
      steps_[k].pose = static_cast<int>(k);
      if (p.poses[k].id != static_cast<VertexId>(k)) throw std::logic_error("building: pose ids not 0..P-1");
    }
    steps_[0].first_pose = p.poses[0].estimate;
    for (const PoseEdge& e : p.edges) {
      if (e.to != e.from + 1) throw std::logic_error("building: an edge that is not odometry");
      steps_[static_cast<size_t>(e.to)].odometry = e.measurement;
      steps_[static_cast<size_t>(e.to)].odometry_information = e.information;
    }
    for (const Observation& o : p.observations)
      steps_[static_cast<size_t>(o.pose)].observations.push_back({o.point, o.measurement, o.information});
  }

  bool Next(WorldStep* step) override {
    if (next_ >= steps_.size()) return false;
    *step = steps_[next_++];
    return true;
  }

 private:
  std::vector<WorldStep> steps_;
  size_t next_ = 0;
};

class MillionStream : public StepStream {
 public:
  MillionStream(int towers, int stories, std::uint64_t seed) : world_(Options(towers, stories, seed)) {}

  bool Next(WorldStep* step) override {
    MillionStep s;
    if (!world_.Next(&s)) return false;
    step->pose = s.pose;
    step->level = s.level;
    step->odometry = s.odometry;
    step->odometry_information = s.odometry_information;
    step->first_pose = s.true_pose;  // the start is known (the gauge)
    step->observations.clear();
    for (const MillionObservation& o : s.observations)
      step->observations.push_back({o.landmark, o.measurement, o.information});
    return true;
  }

 private:
  static MillionOptions Options(int towers, int stories, std::uint64_t seed) {
    MillionOptions o;
    o.towers = towers;
    o.stories = stories;
    o.seed = seed;
    return o;
  }
  MillionWorld world_;
};

// Stops after the first step at which `max_landmarks` distinct landmarks have been seen.
class PrefixStream : public StepStream {
 public:
  PrefixStream(std::unique_ptr<StepStream> inner, int max_landmarks)
      : inner_(std::move(inner)), max_(max_landmarks) {}

  bool Next(WorldStep* step) override {
    if (done_ || !inner_->Next(step)) return false;
    for (const EkfObservation& o : step->observations) {
      if (static_cast<size_t>(o.landmark) >= seen_.size()) seen_.resize(static_cast<size_t>(o.landmark) + 1);
      if (!seen_[static_cast<size_t>(o.landmark)]) ++count_;
      seen_[static_cast<size_t>(o.landmark)] = true;
    }
    done_ = count_ >= max_;
    return true;
  }

 private:
  std::unique_ptr<StepStream> inner_;
  int max_;
  int count_ = 0;
  bool done_ = false;
  std::vector<bool> seen_;
};

}  // namespace

std::string WorldSpec::Id() const {
  // snprintf rather than string concatenation: GCC 12 warns falsely (-Wrestrict) on the latter here.
  char text[96];
  if (kind == "million") {
    std::snprintf(text, sizeof(text), "million:%dx%d", towers, stories);
  } else {
    std::snprintf(text, sizeof(text), "%s", kind.c_str());
  }
  std::string id = text;
  if (max_landmarks > 0) {
    std::snprintf(text, sizeof(text), ":%d", max_landmarks);
    id += text;
  }
  return id;
}

WorldSpec ParseWorldSpec(const std::string& text, std::uint64_t seed) {
  WorldSpec s;
  s.seed = seed;
  const auto bad = [&] {
    return std::invalid_argument("bad world '" + text + "' (building[:N], million:TxS or million:TxS:N)");
  };
  int n = 0, t = 0, st = 0;
  char tail = 0;
  if (text == "building") {
    s.kind = "building";
  } else if (std::sscanf(text.c_str(), "building:%d%c", &n, &tail) == 1 && n >= 0) {
    s.kind = "building";
    s.max_landmarks = n;
  } else if (std::sscanf(text.c_str(), "million:%dx%d:%d%c", &t, &st, &n, &tail) == 3 && n >= 0) {
    s.kind = "million", s.towers = t, s.stories = st, s.max_landmarks = n;
  } else if (std::sscanf(text.c_str(), "million:%dx%d%c", &t, &st, &tail) == 2) {
    s.kind = "million", s.towers = t, s.stories = st;
  } else {
    throw bad();
  }
  if (s.kind == "million" && (s.towers < 1 || s.stories < 1)) throw bad();
  return s;
}

std::unique_ptr<StepStream> OpenWorld(const WorldSpec& spec) {
  std::unique_ptr<StepStream> s;
  if (spec.kind == "building") {
    s = std::make_unique<BuildingStream>(spec.seed);
  } else if (spec.kind == "million") {
    s = std::make_unique<MillionStream>(spec.towers, spec.stories, spec.seed);
  } else {
    throw std::invalid_argument("unknown world kind " + spec.kind);
  }
  if (spec.max_landmarks > 0) s = std::make_unique<PrefixStream>(std::move(s), spec.max_landmarks);
  return s;
}

nlohmann::json WorldCounts::ToJson() const {
  return {{"n_landmarks", landmarks}, {"observations", observations}, {"poses", poses}, {"levels", levels}};
}

Problem2D BuildProblem(const WorldSpec& spec, WorldCounts* counts) {
  Problem2D p;
  p.source = spec.Id();
  std::unique_ptr<StepStream> stream = OpenWorld(spec);
  WorldStep step;
  std::vector<int> levels;
  while (stream->Next(&step)) {
    const int k = static_cast<int>(p.poses.size());
    const SE2 x = k == 0 ? step.first_pose : p.poses.back().estimate * step.odometry;
    p.poses.push_back({k, x, 0});
    if (k > 0) p.edges.push_back({k - 1, k, step.odometry, step.odometry_information, 0});
    for (const EkfObservation& o : step.observations) {
      if (static_cast<size_t>(o.landmark) >= p.points.size())
        p.points.resize(static_cast<size_t>(o.landmark) + 1);
      PointVertex& v = p.points[static_cast<size_t>(o.landmark)];
      if (v.line == 0) v = {0, TransformPoint(x, o.measurement), 1};  // line 1 marks "seen"
      p.observations.push_back({k, o.landmark, o.measurement, o.information, 0});
    }
    if (levels.empty() || levels.back() != step.level) levels.push_back(step.level);
  }
  for (size_t j = 0; j < p.points.size(); ++j) {
    if (p.points[j].line == 0) throw std::logic_error(spec.Id() + ": landmark ids are not dense");
    p.points[j].id = static_cast<VertexId>(p.poses.size() + j);
    p.points[j].line = 0;
  }
  p.ReindexVertices();
  if (counts) {
    counts->landmarks = static_cast<int>(p.points.size());
    counts->observations = static_cast<std::int64_t>(p.observations.size());
    counts->poses = static_cast<int>(p.poses.size());
    std::sort(levels.begin(), levels.end());
    counts->levels = static_cast<int>(std::unique(levels.begin(), levels.end()) - levels.begin());
  }
  return p;
}

}  // namespace loopbench::complexity
