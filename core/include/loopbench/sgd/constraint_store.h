#pragma once

// What Olson's SGD reads and updates, and nothing else (docs/sgd.md §1.13): per pose its world
// (x, y, theta), per constraint the two pose indices, the measurement and its information, oriented as SGD
// applies them (a < b; one given with the higher index first is inverted, docs/sgd.md §1.3). The information is kept
// once per distinct matrix in a table; a constraint holds a 4-byte index into it, and nothing while the
// whole store has one matrix (the Manhattan world, M3500). So a constraint costs 32 bytes (36 with several
// matrices) and a pose 24, against 128 and 64 in a Problem2D. SolveSgd (sgd/olson.h) runs on it
// directly, or builds it from a Problem2D; sim/manhattan.h streams a generated world into it.

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

#include "loopbench/geometry/se2.h"
#include "loopbench/model/problem2d.h"

namespace loopbench {

// One constraint: z ~ p_a^-1 p_b as (x, y, theta), a < b. 32 bytes.
struct SgdConstraint {
  double x, y, theta;
  std::int32_t a, b;
};
static_assert(sizeof(SgdConstraint) == 32);

class SgdConstraintStore {
 public:
  using Vec = std::array<double, 3>;

  // Optional: exact capacities, so that filling the store never reallocates (a doubling vector would
  // briefly hold 1.5x to 3x the memory).
  void Reserve(int poses, std::int64_t constraints);

  // Appends a pose; returns its index (0, 1, ...). Pose 0 is SGD's root and holds the gauge.
  int AddPose(const SE2& estimate);

  // Appends the constraint z ~ p_from^-1 p_to with information over g2o's error (x, y, theta). Throws
  // std::invalid_argument, naming the constraint, when from or to is not a pose added so far, from == to,
  // or z or the information is not finite.
  void AddConstraint(int from, int to, const SE2& z, const Matrix3& information);

  // The poses by id rank and every edge in order, from a pose graph (no points); `by_rank` receives rank
  // -> pose index (Problem2D::PosesById).
  static SgdConstraintStore FromProblem(const Problem2D& problem, std::vector<int>* by_rank = nullptr);

  int num_poses() const { return static_cast<int>(poses_.size()); }
  std::int64_t num_constraints() const { return static_cast<std::int64_t>(constraints_.size()); }
  const SgdConstraint& constraint(std::int64_t k) const { return constraints_[static_cast<size_t>(k)]; }
  const Matrix3& information(std::int64_t k) const {
    return table_[index_.empty() ? 0 : index_[static_cast<size_t>(k)]];
  }
  // Distinct information matrices, and constraints that were given with the higher index first.
  int num_information_matrices() const { return static_cast<int>(table_.size()); }
  std::int64_t num_inverted() const { return inverted_; }

  // SGD's state: the current estimate of every pose, (x, y, theta) with theta unwrapped.
  std::vector<Vec>& poses() { return poses_; }
  const std::vector<Vec>& poses() const { return poses_; }

  // Heap bytes held: capacities, not sizes, and the lookup of distinct matrices (one node per matrix).
  std::size_t Bytes() const;

  // Bit for bit: poses, constraints, matrices and their indices.
  bool operator==(const SgdConstraintStore& other) const;

 private:
  std::uint32_t InformationIndex(const Matrix3& information);

  using Key = std::array<std::uint64_t, 9>;  // a matrix's bit patterns
  std::vector<Vec> poses_;
  std::vector<SgdConstraint> constraints_;
  std::vector<Matrix3> table_;
  std::vector<std::uint32_t> index_;  // per constraint, or empty while table_ has at most one matrix
  std::map<Key, std::uint32_t> lookup_;
  std::int64_t inverted_ = 0;
  std::int64_t reserved_constraints_ = 0;
};

// chi2 = sum e^T Omega e over the store's constraints as stored (g2o's error, model/residuals.h). Equal to
// the source problem's chi2 when no constraint was inverted; an inverted one counts with its information
// carried over to first order (docs/sgd.md §1.3).
double Chi2(const SgdConstraintStore& store);

}  // namespace loopbench
