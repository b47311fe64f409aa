#include "loopbench/relax/mlr.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <unordered_map>
#include <vector>

#include "loopbench/model/chi2.h"
#include "loopbench/model/invalid.h"
#include "relax/linear_system.h"

// Multi-level relaxation (Frese, Larsson & Duckett 2005) as an aggregation multigrid on the linearised pose
// graph.
//
// Choices the sources leave open, and what this implementation does:
// * Linear system: H Delta = -g of loopbench's chi2 (relax/linear_system.h), relinearised before every
//   cycle, gauge poses (Problem2D::GaugePoses()) removed from the unknowns.
// * Pairing rule: on every level, unknowns 2k and 2k+1 form coarse unknown k (an odd last one stays alone).
//   On level 0 the unknowns are the non-gauge poses in id order, so pairs are consecutive poses of the
//   trajectory for the usual files; loops play no part in the pairing. The hierarchy's structure is built
//   once.
// * Prolongation: piecewise constant, (P x_c)_i = x_c[i / 2] (both fine poses receive the coarse correction);
//   restriction is P^T, b_c[k] = r_2k + r_2k+1. Coarse operator by Galerkin product, H_c = P^T H P:
//     H_c(K, K) = sum_{i in K} H_ii + sum_{couplings (a, b) inside K} (H_ab + H_ab^T),
//     H_c(K, L) = sum_{a in K, b in L} H_ab  (K != L).
// * Cycle: one V-cycle per iteration, from Delta = 0 on the finest level:
//     V(l, b): if level l has <= coarsest_size unknowns: x = H_l^-1 b (dense LDLT);
//              else x = 0; pre_smoothing_sweeps forward GS sweeps on H_l x = b; r = b - H_l x;
//                   x_c = V(l + 1, P^T r); x += P x_c; post_smoothing_sweeps forward GS sweeps.
//   The smoother is the Gauss-Seidel sweep of relax/gauss_seidel.cc (forward, index order; not symmetric).
//   Defaults 1 + 1 sweeps, coarsest_size 8 (M3500: 3499 unknowns, 10 levels, 7 on the coarsest).
// * Update: x <- x + Delta, component-wise on (x, y, theta), theta not wrapped. No line search, damping or
//   step clamp (the sources have none), so chi2 is not forced to decrease.
// * Stopping rule: options.stopping only.
//
// Cost per cycle: O(poses + edges) for the relinearisation and the Galerkin products (the coarse levels have
// at most as many couplings as the finer ones), plus O(coarsest_size^3) for the dense solve.

namespace loopbench {

bool MlrOptions::IsValid(std::string* error) const {
  if (!stopping.IsValid(error)) return false;
  if (pre_smoothing_sweeps < 0 || post_smoothing_sweeps < 0)
    return Invalid(error, "smoothing sweeps must be >= 0");
  if (coarsest_size < 1) return Invalid(error, "coarsest_size must be at least 1");
  return true;
}

namespace {

using internal::BlockMatrix;

struct Level {
  BlockMatrix H;
  std::vector<Matrix3> diagonal_inverse;
  std::vector<Vector3> b, x;  // right-hand side and solution of H x = b on this level
  // Where each of this level's couplings goes on the next coarser level: a coupling index there, or -1 when
  // both ends merge into one coarse unknown (then it adds to that unknown's diagonal block).
  std::vector<int> coarse_coupling;
  std::vector<bool> transposed;  // the coarse coupling (K, L) has K = b / 2, L = a / 2: add the transpose
};

class Mlr {
 public:
  Mlr(const MlrOptions& options, const Problem2D& problem) : options_(options), system_(problem) {
    levels_.emplace_back();
    levels_[0].H = system_.H();
    while (levels_.back().H.size() > options_.coarsest_size) AddCoarserLevel();
    for (Level& level : levels_) {
      const int n = level.H.size();
      level.b.assign(n, Vector3::Zero());
      level.x.assign(n, Vector3::Zero());
    }
  }

  void Iterate(Problem2D* problem) {
    if (system_.size() == 0) return;
    system_.Relinearise(*problem);
    levels_[0].H.diagonal = system_.H().diagonal;
    for (size_t k = 0; k < levels_[0].H.couplings.size(); ++k)
      levels_[0].H.couplings[k].block = system_.H().couplings[k].block;
    levels_[0].b = system_.rhs();
    for (size_t l = 0; l + 1 < levels_.size(); ++l) Galerkin(levels_[l], &levels_[l + 1].H);
    VCycle(0);
    system_.Apply(levels_[0].x, problem);
  }

 private:
  // Structure of the next level: unknown i -> i / 2; couplings mapped to coarse couplings (one per distinct
  // coarse pair) or to a coarse diagonal.
  void AddCoarserLevel() {
    Level& fine = levels_.back();
    const int nc = (fine.H.size() + 1) / 2;
    BlockMatrix coarse;
    coarse.diagonal.assign(nc, Matrix3::Zero());
    std::unordered_map<std::int64_t, int> index;
    const size_t m = fine.H.couplings.size();
    fine.coarse_coupling.assign(m, -1);
    fine.transposed.assign(m, false);
    for (size_t k = 0; k < m; ++k) {
      const int K = fine.H.couplings[k].a / 2, L = fine.H.couplings[k].b / 2;
      if (K == L) continue;
      const int lo = std::min(K, L), hi = std::max(K, L);
      const auto [it, inserted] = index.emplace(static_cast<std::int64_t>(lo) * nc + hi, 0);
      if (inserted) {
        it->second = static_cast<int>(coarse.couplings.size());
        coarse.couplings.push_back({lo, hi, Matrix3::Zero()});
      }
      fine.coarse_coupling[k] = it->second;
      fine.transposed[k] = K > L;
    }
    coarse.BuildIncidence();
    levels_.emplace_back();
    levels_.back().H = std::move(coarse);
  }

  // Numbers of H_c = P^T H P from the fine level.
  static void Galerkin(const Level& fine, BlockMatrix* coarse) {
    for (Matrix3& d : coarse->diagonal) d.setZero();
    for (auto& c : coarse->couplings) c.block.setZero();
    for (int i = 0; i < fine.H.size(); ++i) coarse->diagonal[i / 2] += fine.H.diagonal[i];
    for (size_t k = 0; k < fine.H.couplings.size(); ++k) {
      const BlockMatrix::Coupling& c = fine.H.couplings[k];
      const int target = fine.coarse_coupling[k];
      if (target < 0) {
        coarse->diagonal[c.a / 2] += c.block + c.block.transpose();
      } else if (fine.transposed[k]) {
        coarse->couplings[target].block += c.block.transpose();
      } else {
        coarse->couplings[target].block += c.block;
      }
    }
  }

  // Approximately solves H_l x_l = b_l, leaving the result in x_l.
  void VCycle(size_t l) {
    Level& level = levels_[l];
    if (l + 1 == levels_.size()) {
      SolveDense(&level);
      return;
    }
    level.H.InvertDiagonal(&level.diagonal_inverse);
    std::fill(level.x.begin(), level.x.end(), Vector3::Zero());
    for (int s = 0; s < options_.pre_smoothing_sweeps; ++s)
      internal::GaussSeidelSweep(level.H, level.diagonal_inverse, level.b, &level.x);
    // r = b - H x, restricted: b_c = P^T r.
    Level& coarse = levels_[l + 1];
    std::fill(coarse.b.begin(), coarse.b.end(), Vector3::Zero());
    for (int i = 0; i < level.H.size(); ++i) {
      coarse.b[i / 2] += level.b[i] - level.H.diagonal[i] * level.x[i] - level.H.OffDiagonalTimes(i, level.x);
    }
    VCycle(l + 1);
    for (int i = 0; i < level.H.size(); ++i) level.x[i] += coarse.x[i / 2];  // x += P x_c
    for (int s = 0; s < options_.post_smoothing_sweeps; ++s)
      internal::GaussSeidelSweep(level.H, level.diagonal_inverse, level.b, &level.x);
  }

  // x = H^-1 b on the coarsest level: dense 3n x 3n assembly and LDLT.
  static void SolveDense(Level* level) {
    const int n = level->H.size();
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3 * n, 3 * n);
    Eigen::VectorXd b(3 * n);
    for (int i = 0; i < n; ++i) {
      A.block<3, 3>(3 * i, 3 * i) = level->H.diagonal[i];
      b.segment<3>(3 * i) = level->b[i];
    }
    for (const BlockMatrix::Coupling& c : level->H.couplings) {
      A.block<3, 3>(3 * c.a, 3 * c.b) += c.block;
      A.block<3, 3>(3 * c.b, 3 * c.a) += c.block.transpose();
    }
    const Eigen::VectorXd x = A.ldlt().solve(b);
    for (int i = 0; i < n; ++i) level->x[i] = x.segment<3>(3 * i);
  }

  MlrOptions options_;
  internal::PoseGraphSystem system_;
  std::vector<Level> levels_;  // levels_[0] is the pose graph; each next one has half the unknowns
};

}  // namespace

IterativeSummary SolveMlr(const MlrOptions& options, Problem2D* problem) {
  if (std::string why; !options.IsValid(&why)) throw std::invalid_argument("MlrOptions: " + why);
  internal::RequirePoseGraph(*problem, "SolveMlr");
  Mlr mlr(options, *problem);
  return RunIterations(
      "mlr", options.stopping, [&](int /*iteration*/) { mlr.Iterate(problem); },
      [&] { return Chi2(*problem); });
}

}  // namespace loopbench
