#include "loopbench/sgd/olson.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "loopbench/geometry/angles.h"
#include "loopbench/model/chi2.h"
#include "loopbench/sgd/prefix_tree.h"

namespace loopbench {
namespace {

using Vec = WeightedPrefixTree::Vec;

// A running sum of the preconditioner's terms below this fraction of their magnitudes has cancelled: far
// above rounding (1e-16 a term), far below a graph with one information scale (about 1 / (2 * edges)).
constexpr double kCancellation = 1e-9;

// A constraint in Olson's orientation: a < b in id rank, z ~ p_a^-1 p_b, information in a's frame.
struct Constraint {
  int a, b;
  SE2 z;
  Matrix3 information;
};

std::vector<Constraint> OrientConstraints(const Problem2D& problem, const std::vector<int>& rank) {
  std::vector<Constraint> constraints;
  constraints.reserve(problem.edges.size());
  for (const PoseEdge& e : problem.edges) {
    const int a = rank[e.from], b = rank[e.to];
    if (a < b) {
      constraints.push_back({a, b, e.measurement, e.information});
    } else {
      // Written the other way round: z' = z^-1 with information Ad(z')^T Omega Ad(z') (geometry/se2.h).
      const SE2 z = Inverse(e.measurement);
      constraints.push_back({b, a, z, Adjoint(z).transpose() * e.information * Adjoint(z)});
    }
  }
  return constraints;
}

// The information in the world frame. g2o's error is e = t2v(Z^-1 Xa^-1 Xb), whose translation lives in the
// frame of p_a (+) z: e = -B^T r with B = blockdiag(R(theta_a + theta_z), 1) and r the world-frame residual,
// so e^T Omega e = r^T W r with W = B Omega B^T. (Olson's paper states the covariance in a's frame and
// rotates by theta_a alone; the two agree for isotropic x/y information such as M3500's.)
// diag(W), with (c, s) = (cos, sin) of theta_a + theta_z:
Vector3 WorldInformationDiagonal(const Matrix3& o, double c, double s) {
  return Vector3(c * c * o(0, 0) - 2 * c * s * o(0, 1) + s * s * o(1, 1),
                 s * s * o(0, 0) + 2 * c * s * o(0, 1) + c * c * o(1, 1), o(2, 2));
}

// W r = B Omega B^T r, without forming W.
Vector3 WorldInformationTimes(const Matrix3& o, double c, double s, const Vector3& r) {
  const Vector3 local(c * r.x() + s * r.y(), -s * r.x() + c * r.y(), r.z());  // R^T r
  const Vector3 w = o * local;
  return Vector3(c * w.x() - s * w.y(), s * w.x() + c * w.y(), w.z());
}

// Fisher-Yates with the engine's raw bits: the same order on every standard library (std::shuffle's is
// implementation-defined).
void Shuffle(std::vector<int>* order, std::mt19937_64* engine) {
  for (size_t i = order->size(); i > 1; --i) std::swap((*order)[i - 1], (*order)[(*engine)() % i]);
}

class Olson {
 public:
  Olson(const SgdOptions& options, Problem2D* problem)
      : options_(options), problem_(problem), engine_(options.seed) {
    by_rank_ = problem->PosesById();
    std::vector<int> rank(by_rank_.size());
    for (int r = 0; r < static_cast<int>(by_rank_.size()); ++r) rank[by_rank_[r]] = r;
    constraints_ = OrientConstraints(*problem, rank);
    order_.resize(constraints_.size());
    for (int c = 0; c < static_cast<int>(order_.size()); ++c) order_[c] = c;
    poses_.resize(by_rank_.size());
    for (size_t r = 0; r < by_rank_.size(); ++r) {
      const SE2& x = problem->poses[by_rank_[r]].estimate;
      poses_[r] = {x.x(), x.y(), x.theta()};
    }
  }

  void Iterate(int iteration) {
    const int n = static_cast<int>(poses_.size());
    // Preconditioner M over increments 1..n-1 (difference array) and gamma, both from the current poses.
    m_delta_.assign(n + 1, Vec{});
    std::vector<Vec>& m_delta = m_delta_;
    Vec gamma;
    gamma.fill(std::numeric_limits<double>::infinity());
    for (const Constraint& c : constraints_) {
      const double theta = poses_[c.a][2] + c.z.theta();  // the error's frame: see WorldInformationDiagonal
      const Vector3 w = WorldInformationDiagonal(c.information, std::cos(theta), std::sin(theta));
      for (int j = 0; j < 3; ++j) {
        m_delta[c.a + 1][j] += w[j];
        m_delta[c.b + 1][j] -= w[j];
        gamma[j] = std::min(gamma[j], w[j]);
      }
    }
    weight_.assign(n, Vec{});
    std::vector<Vec>& weight = weight_;
    Vec m{}, magnitude{};
    bool cancelled = false;
    for (int k = 1; k < n; ++k) {
      for (int j = 0; j < 3; ++j) {
        m[j] += m_delta[k][j];
        magnitude[j] += std::abs(m_delta[k][j]);
        // M_k > 0: every increment is spanned by a constraint (connected graph). The running sum cancels
        // when information differs by more than double precision holds (1e200 next to 1).
        cancelled = cancelled || !(m[j] > kCancellation * magnitude[j]);
        weight[k][j] = 1.0 / m[j];
      }
    }
    if (cancelled) SpanWeights(&weight);
    tree_.Reset(poses_, weight);

    if (options_.order == SgdOptions::Order::kShuffled) Shuffle(&order_, &engine_);
    Vec alpha;
    for (int j = 0; j < 3; ++j) alpha[j] = 1.0 / (gamma[j] * iteration);
    for (int index : order_) {
      const Constraint& c = constraints_[index];
      const Vec pa = tree_.Pose(c.a), pb = tree_.Pose(c.b);
      // Residual r = (p_a (+) z) - p_b in the world frame, theta wrapped; d = 2 W r.
      const double cos_a = std::cos(pa[2]), sin_a = std::sin(pa[2]);
      const Vector3 r(pa[0] + cos_a * c.z.x() - sin_a * c.z.y() - pb[0],
                      pa[1] + sin_a * c.z.x() + cos_a * c.z.y() - pb[1],
                      NormalizeAngle(pa[2] + c.z.theta() - pb[2]));
      const double theta_e = pa[2] + c.z.theta();
      const Vector3 d = 2.0 * WorldInformationTimes(c.information, std::cos(theta_e), std::sin(theta_e), r);
      const Vec wsum = tree_.WeightSum(c.a, c.b);
      Vec step;
      for (int j = 0; j < 3; ++j) {
        double beta = (c.b - c.a) * alpha[j] * d[j];
        // Never move b past the constraint's optimum (nor by a NaN: gamma can underflow to 0).
        if (!(std::abs(beta) <= std::abs(r[j]))) beta = r[j];
        // The weights' prefix sums cannot resolve a span much lighter than the spans before it (the
        // difference cancels to 0): no step in that dimension rather than 0 / 0.
        step[j] = wsum[j] > 0 ? beta / wsum[j] : 0.0;
      }
      tree_.AddWeighted(c.a, c.b, step);
    }
    tree_.Flatten(&poses_);
    WriteBack();
  }

  // The weights 1 / M_k with M_k summed from positive terms only (no cancellation), for when the
  // difference array cancels: every constraint adds its diag(W) to the O(log N) nodes of a segment tree
  // over the increments it spans, and M_k is the sum down the path to leaf k. O(E log N).
  void SpanWeights(std::vector<Vec>* weight) const {
    const int n = static_cast<int>(poses_.size());
    std::vector<Vec> node(2 * static_cast<size_t>(n), Vec{});
    for (const Constraint& c : constraints_) {
      const double theta = poses_[c.a][2] + c.z.theta();
      const Vector3 w = WorldInformationDiagonal(c.information, std::cos(theta), std::sin(theta));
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

  // Copies the poses into the problem (theta left unwrapped, as the state keeps it).
  void WriteBack() {
    for (size_t r = 0; r < by_rank_.size(); ++r) {
      problem_->poses[by_rank_[r]].estimate = SE2(poses_[r][0], poses_[r][1], poses_[r][2]);
    }
  }

 private:
  SgdOptions options_;
  Problem2D* problem_;
  std::mt19937_64 engine_;
  std::vector<int> by_rank_;  // rank -> pose index
  std::vector<Constraint> constraints_;
  std::vector<int> order_;
  std::vector<Vec> poses_;  // by rank
  WeightedPrefixTree tree_;
  std::vector<Vec> m_delta_, weight_;  // per-iteration scratch, kept to avoid reallocating
};

}  // namespace

bool SgdOptions::IsValid(std::string* error) const { return stopping.IsValid(error); }

IterativeSummary SolveSgd(const SgdOptions& options, Problem2D* problem) {
  if (std::string why; !options.IsValid(&why)) throw std::invalid_argument("SgdOptions: " + why);
  if (!problem->points.empty())
    throw std::invalid_argument("SolveSgd: pose graphs only (the problem has points)");
  if (problem->GaugePoses().size() > 1 || !problem->fixed_points.empty()) {
    throw std::invalid_argument("SolveSgd: the gauge must be one pose (the problem fixes several vertices)");
  }
  const std::vector<int> gauge = problem->GaugePoses();
  const SE2 gauge_before = gauge.empty() ? SE2() : problem->poses[gauge.front()].estimate;

  Olson olson(options, problem);
  IterativeSummary summary = RunIterations(
      "sgd", options.stopping, [&](int iteration) { olson.Iterate(iteration); },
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

}  // namespace loopbench
