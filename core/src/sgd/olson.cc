#include "loopbench/sgd/olson.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <utility>

#include "loopbench/model/chi2.h"
#include "loopbench/sgd/constraint_store.h"
#include "loopbench/sgd/prefix_tree.h"
#include "report/enum_names.h"
#include "sgd_common.h"

namespace loopbench {
namespace {

using Vec = WeightedPrefixTree::Vec;
using sgd_internal::WorldInformationDiagonal;

// A running sum of the preconditioner's terms below this fraction of their magnitudes has cancelled: far
// above rounding (1e-16 a term), far below a graph with one information scale (about 1 / (2 * edges)).
constexpr double kCancellation = 1e-9;

// The incremental state (docs/sgd.md §1.2-§1.8).
class Olson : public sgd_internal::StateBase {
 public:
  using StateBase::StateBase;

  void Iterate(int iteration) override {
    const int n = static_cast<int>(poses_.size());
    // Preconditioner M over increments 1..n-1 (difference array) and gamma, both from the current poses.
    // One buffer of n + 1 serves the difference array, then the weights 1 / M (in place), then the tree's
    // prefix sums: the incremental state holds 72 bytes a pose besides the store.
    std::vector<Vec> buffer = tree_.ReleaseWeights();
    buffer.assign(n + 1, Vec{});
    Vec gamma;
    gamma.fill(std::numeric_limits<double>::infinity());
    for (std::int64_t k = 0; k < store_.num_constraints(); ++k) {
      const SgdConstraint& c = store_.constraint(k);
      const double theta = poses_[c.a][2] + c.theta;  // the error's frame: see WorldInformationDiagonal
      const Vector3 w = WorldInformationDiagonal(store_.information(k), std::cos(theta), std::sin(theta));
      for (int j = 0; j < 3; ++j) {
        buffer[c.a + 1][j] += w[j];
        buffer[c.b + 1][j] -= w[j];
        gamma[j] = std::min(gamma[j], w[j]);
      }
    }
    Vec m{}, magnitude{};
    bool cancelled = false;
    for (int k = 1; k < n; ++k) {
      for (int j = 0; j < 3; ++j) {
        const double delta = buffer[k][j];
        m[j] += delta;
        magnitude[j] += std::abs(delta);
        // M_k > 0: every increment is spanned by a constraint (connected graph). The running sum cancels
        // when information differs by more than double precision holds (1e200 next to 1).
        cancelled = cancelled || !(m[j] > kCancellation * magnitude[j]);
        buffer[k][j] = 1.0 / m[j];
      }
    }
    if (cancelled) SpanWeights(&buffer);
    tree_.Reset(&poses_, std::move(buffer));

    const Vec alpha = sgd_internal::LearningRate(gamma, iteration);
    ForEachInOrder([&](int index) {
      const SgdConstraint& c = store_.constraint(index);
      const sgd_internal::Residual res = sgd_internal::ResidualAt(
          c.x, c.y, c.theta, store_.information(index), tree_.Pose(c.a), tree_.Pose(c.b));
      const Vec wsum = tree_.WeightSum(c.a, c.b);
      const Vector3 beta = sgd_internal::ClampedStep(res, c.b - c.a, alpha);
      Vec step;
      for (int j = 0; j < 3; ++j) {
        // The weights' prefix sums cannot resolve a span much lighter than the spans before it (the
        // difference cancels to 0): no step in that dimension rather than 0 / 0.
        step[j] = wsum[j] > 0 ? beta[j] / wsum[j] : 0.0;
      }
      tree_.AddWeighted(c.a, c.b, step);
    });
    tree_.Flatten(&poses_);
  }

  std::size_t Bytes() const override { return StateBase::Bytes() + tree_.Bytes(); }

  // The weights 1 / M_k with M_k summed from positive terms only (no cancellation), for when the
  // difference array cancels: every constraint adds its diag(W) to the O(log N) nodes of a segment tree
  // over the increments it spans, and M_k is the sum down the path to leaf k. O(E log N).
  void SpanWeights(std::vector<Vec>* weight) const {
    const int n = static_cast<int>(poses_.size());
    std::vector<Vec> node(2 * static_cast<size_t>(n), Vec{});
    for (std::int64_t k = 0; k < store_.num_constraints(); ++k) {
      const SgdConstraint& c = store_.constraint(k);
      const double theta = poses_[c.a][2] + c.theta;
      const Vector3 w = WorldInformationDiagonal(store_.information(k), std::cos(theta), std::sin(theta));
      for (int l = c.a + 1 + n, r = c.b + 1 + n; l < r; l >>= 1, r >>= 1) {
        for (int j = 0; j < 3; ++j) {
          if (l & 1) node[l][j] += w[j];
          if (r & 1) node[r - 1][j] += w[j];
        }
        if (l & 1) ++l;
        if (r & 1) --r;
      }
    }
    for (int k = 1; k < n; ++k) {
      Vec m{};
      for (int i = k + n; i >= 1; i >>= 1)
        for (int j = 0; j < 3; ++j) m[j] += node[i][j];
      for (int j = 0; j < 3; ++j) (*weight)[k][j] = 1.0 / m[j];
    }
  }

 private:
  WeightedPrefixTree tree_;  // holds the weight buffer between iterations, to avoid reallocating
};

}  // namespace

constexpr internal::EnumNames<SgdOptions::State, 3> kStateNames{
    {{SgdOptions::State::kIncremental, "incremental"},
     {SgdOptions::State::kGlobal, "global"},
     {SgdOptions::State::kRelative, "relative"}}};

const char* ToString(SgdOptions::State state) {
  return internal::NameOf(kStateNames, state, "invalid").data();  // the table's literals end in '\0'
}

bool ParseSgdState(const std::string& name, SgdOptions::State* state) {
  return internal::ValueNamed(kStateNames, name, state);
}

bool SgdOptions::IsValid(std::string* error) const {
  if (ToString(state) == std::string("invalid")) {
    if (error) *error = "state must be incremental, global or relative";
    return false;
  }
  return stopping.IsValid(error);
}

namespace {

std::unique_ptr<sgd_internal::StateBase> MakeState(const SgdOptions& options, SgdConstraintStore* store) {
  if (std::string why; !options.IsValid(&why)) throw std::invalid_argument("SgdOptions: " + why);
  switch (options.state) {
    case SgdOptions::State::kGlobal:
      return sgd_internal::MakeGlobalState(options, store);
    case SgdOptions::State::kRelative:
      return sgd_internal::MakeRelativeState(options, store);
    case SgdOptions::State::kIncremental:
      break;
  }
  return std::make_unique<Olson>(options, store);
}

SE2 ToSe2(const Vec& p) { return SE2(p[0], p[1], p[2]); }

}  // namespace

IterativeSummary SolveSgd(const SgdOptions& options, Problem2D* problem) {
  if (std::string why; !options.IsValid(&why)) throw std::invalid_argument("SgdOptions: " + why);
  if (!problem->points.empty())
    throw std::invalid_argument("SolveSgd: pose graphs only (the problem has points)");
  if (problem->GaugePoses().size() > 1 || !problem->fixed_points.empty()) {
    throw std::invalid_argument("SolveSgd: the gauge must be one pose (the problem fixes several vertices)");
  }
  const std::vector<int> gauge = problem->GaugePoses();
  const SE2 gauge_before = gauge.empty() ? SE2() : problem->poses[gauge.front()].estimate;

  std::vector<int> by_rank;
  SgdConstraintStore store = SgdConstraintStore::FromProblem(*problem, &by_rank);
  const std::unique_ptr<sgd_internal::StateBase> state = MakeState(options, &store);
  IterativeSummary summary = RunIterations(
      "sgd", options.stopping,
      [&](int iteration) {
        state->Iterate(iteration);
        // The problem holds every iteration's estimate, theta left unwrapped as the state keeps it.
        for (size_t r = 0; r < by_rank.size(); ++r)
          problem->poses[by_rank[r]].estimate = ToSe2(store.poses()[r]);
      },
      [&] { return Chi2(*problem); });

  // Move the map rigidly so the gauge pose is where it was. chi2 is invariant to this up to rounding, so
  // the final chi2 is recomputed: it is that of the estimate returned.
  if (!gauge.empty()) {
    const SE2 correction = gauge_before * Inverse(problem->poses[gauge.front()].estimate);
    for (PoseVertex& v : problem->poses) v.estimate = correction * v.estimate;
    summary.final_chi2 = Chi2(*problem);
  }
  return summary;
}

IterativeSummary SolveSgd(const SgdOptions& options, SgdConstraintStore* store, std::size_t* state_bytes) {
  std::vector<Vec>& poses = store->poses();
  const SE2 gauge_before = poses.empty() ? SE2() : ToSe2(poses.front());
  const std::unique_ptr<sgd_internal::StateBase> state = MakeState(options, store);
  IterativeSummary summary = RunIterations(
      "sgd", options.stopping, [&](int iteration) { state->Iterate(iteration); },
      [&] { return Chi2(*store); });
  if (state_bytes) *state_bytes = state->Bytes();
  if (!poses.empty()) {  // as above, with pose 0 as the gauge
    const SE2 correction = gauge_before * Inverse(ToSe2(poses.front()));
    for (Vec& p : poses) {
      const SE2 moved = correction * ToSe2(p);
      p = {moved.x(), moved.y(), moved.theta()};
    }
    summary.final_chi2 = Chi2(*store);
  }
  return summary;
}

}  // namespace loopbench
