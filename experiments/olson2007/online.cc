#include "online.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <unordered_map>

#include "loopbench/gn/gauss_newton.h"

namespace loopbench::olson2007 {
namespace {

class SgdMethod : public OnlineMethod {
 public:
  explicit SgdMethod(const SgdIncrementalOptions& options) : sgd_(options) {}
  void Apply(const Step& step) override { sgd_.Apply(step); }
  std::vector<SE2> Poses() const override { return sgd_.Poses(); }
  std::vector<std::string> WorkNames() const override { return {"updates", "increments"}; }
  std::vector<long long> LastStepWork() const override {
    return {sgd_.last_step_updates(), sgd_.last_step_increments()};
  }

 private:
  SgdIncremental sgd_;
};

class BatchEveryK : public OnlineMethod {
 public:
  explicit BatchEveryK(int k) : k_(k) {
    if (k < 1) throw std::invalid_argument("batch every k: k must be >= 1, got " + std::to_string(k));
    problem_.source = "batch every " + std::to_string(k);
    problem_.fixed_poses = {0};
  }

  void Apply(const Step& step) override {
    if (!step.observations.empty() || rank_.count(step.pose)) {
      throw std::invalid_argument("batch every k: pose " + std::to_string(step.pose) +
                                  (step.observations.empty() ? " added twice" : " observes landmarks"));
    }
    last_iterations_ = 0;
    const int n = static_cast<int>(problem_.poses.size());
    std::vector<PoseEdge> links = step.links;  // by rank; checked before anything is added
    for (PoseEdge& e : links) e.from = RankOf(e.from, step.pose, n), e.to = RankOf(e.to, step.pose, n);
    problem_.poses.push_back({.id = n, .estimate = n == 0 ? step.first_pose : Start(step), .line = 0});
    problem_.edges.insert(problem_.edges.end(), links.begin(), links.end());
    rank_[step.pose] = n;
    if ((n + 1) % k_ == 0) last_iterations_ = SolveGaussNewton({}, &problem_).iterations;
  }

  std::vector<SE2> Poses() const override {
    std::vector<SE2> x(problem_.poses.size());
    for (size_t r = 0; r < x.size(); ++r) x[r] = problem_.poses[r].estimate;
    return x;
  }
  std::vector<std::string> WorkNames() const override { return {"gn_iterations"}; }
  std::vector<long long> LastStepWork() const override { return {last_iterations_}; }

 private:
  // The rank of an earlier pose, or n for the new one.
  int RankOf(int id, int new_pose, int n) const {
    if (id == new_pose) return n;
    const auto it = rank_.find(id);
    if (it == rank_.end()) {
      throw std::invalid_argument("batch every k: pose " + std::to_string(new_pose) + " links to pose " +
                                  std::to_string(id) + ", not an earlier one");
    }
    return it->second;
  }

  // The link to the newest earlier pose, composed onto that pose's estimate.
  SE2 Start(const Step& step) const {
    if (step.links.empty()) {
      throw std::invalid_argument("batch every k: pose " + std::to_string(step.pose) + " has no link");
    }
    int best = -1;
    const PoseEdge* link = nullptr;
    for (const PoseEdge& e : step.links) {
      const int other = RankOf(e.from == step.pose ? e.to : e.from, step.pose, -1);
      if (other > best) best = other, link = &e;
    }
    if (link == nullptr) {
      throw std::invalid_argument("batch every k: pose " + std::to_string(step.pose) +
                                  " links only to itself");
    }
    const SE2& x = problem_.poses[static_cast<size_t>(best)].estimate;
    return link->to == step.pose ? x * link->measurement : x * Inverse(link->measurement);
  }

  int k_;
  Problem2D problem_;  // poses by rank, ids = ranks
  std::unordered_map<int, int> rank_;
  long long last_iterations_ = 0;
};

}  // namespace

std::unique_ptr<OnlineMethod> MakeSgdIncremental(const SgdIncrementalOptions& options) {
  return std::make_unique<SgdMethod>(options);
}

std::unique_ptr<OnlineMethod> MakeBatchEveryK(int k) { return std::make_unique<BatchEveryK>(k); }

OnlineRun Feed(const Problem2D& problem, int every, OnlineMethod* method) {
  ProblemStepSource steps(problem);
  const size_t work = method->WorkNames().size();
  OnlineRun run;
  Checkpoint cp;
  cp.max_work.assign(work, 0);
  int k = 0, in_window = 0;
  double window_seconds = 0;
  for (Step step; steps.Next(&step); ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    method->Apply(step);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    run.total_step_seconds += dt;
    if (dt > run.max_step_seconds || run.slowest_step < 0) run.max_step_seconds = dt, run.slowest_step = k;
    window_seconds += dt, ++in_window;
    cp.max_step_seconds = std::max(cp.max_step_seconds, dt);
    const std::vector<long long> w = method->LastStepWork();
    for (size_t i = 0; i < work; ++i) cp.max_work[i] = std::max(cp.max_work[i], w[i]);
    if (every > 0 && ((k + 1) % every == 0 || k + 1 == steps.size())) {
      cp.poses = k + 1;
      cp.estimate = method->Poses();
      cp.mean_step_seconds = window_seconds / in_window;
      run.checkpoints.push_back(cp);
      cp = {};
      cp.max_work.assign(work, 0);
      window_seconds = 0, in_window = 0;
    }
  }
  run.mean_step_seconds = k > 0 ? run.total_step_seconds / k : 0.0;
  return run;
}

}  // namespace loopbench::olson2007
