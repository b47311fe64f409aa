#pragma once

// Internal to the relaxation baselines (gauss_seidel.cc, mlr.cc): the linearised pose-graph system
// H Delta = -g of loopbench's chi2 (docs/sgd.md §3.3) and the block Gauss-Seidel sweep both engines use.
// Header-only so that both engines share one definition without another library source. The
// linearisation and the numbering of the unknowns are stated at PoseGraphSystem below.

#include <Eigen/Cholesky>
#include <stdexcept>
#include <string>
#include <vector>

#include "loopbench/geometry/se2.h"
#include "loopbench/model/problem2d.h"
#include "loopbench/model/residuals.h"

namespace loopbench::internal {

// Throws std::invalid_argument unless the problem is a pose graph (both baselines relax poses only).
inline void RequirePoseGraph(const Problem2D& problem, const std::string& engine) {
  if (!problem.points.empty() || !problem.observations.empty()) {
    throw std::invalid_argument(engine + ": pose graphs only (the problem has points)");
  }
}

// A symmetric block-sparse matrix over n unknowns with 3x3 blocks: the diagonal blocks H_ii and a list of
// couplings (a, b, B) meaning H_ab = B and H_ba = B^T (a != b). Several couplings may join the same pair;
// H_ab is then their sum.
struct BlockMatrix {
  struct Coupling {
    int a = 0;
    int b = 0;
    Matrix3 block = Matrix3::Zero();
  };
  std::vector<Matrix3> diagonal;
  std::vector<Coupling> couplings;
  // Incidence in CSR form: couplings incident[start[i]] .. incident[start[i + 1] - 1] touch node i.
  std::vector<int> start;
  std::vector<int> incident;

  int size() const { return static_cast<int>(diagonal.size()); }

  // Call once the couplings' (a, b) are set; the blocks may change afterwards without rebuilding.
  void BuildIncidence() {
    start.assign(diagonal.size() + 1, 0);
    for (const Coupling& c : couplings) {
      ++start[c.a + 1];
      ++start[c.b + 1];
    }
    for (size_t i = 0; i < diagonal.size(); ++i) start[i + 1] += start[i];
    incident.resize(start.back());
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int k = 0; k < static_cast<int>(couplings.size()); ++k) {
      incident[fill[couplings[k].a]++] = k;
      incident[fill[couplings[k].b]++] = k;
    }
  }

  // sum_{j != i} H_ij x_j.
  Vector3 OffDiagonalTimes(int i, const std::vector<Vector3>& x) const {
    Vector3 sum = Vector3::Zero();
    for (int n = start[i]; n < start[i + 1]; ++n) {
      const Coupling& c = couplings[incident[n]];
      sum += c.a == i ? Vector3(c.block * x[c.b]) : Vector3(c.block.transpose() * x[c.a]);
    }
    return sum;
  }

  // H_ii^-1 for every i (each H_ii is symmetric positive definite for a connected graph with a gauge).
  void InvertDiagonal(std::vector<Matrix3>* inverse) const {
    inverse->resize(diagonal.size());
    for (size_t i = 0; i < diagonal.size(); ++i)
      (*inverse)[i] = diagonal[i].ldlt().solve(Matrix3::Identity());
  }
};

// One forward block Gauss-Seidel sweep on H x = b, nodes in index order, each solved exactly for its own
// 3x3 block with the newest values of the others:  x_i <- H_ii^-1 (b_i - sum_{j != i} H_ij x_j).
// O(nodes + couplings).
inline void GaussSeidelSweep(const BlockMatrix& H, const std::vector<Matrix3>& diagonal_inverse,
                             const std::vector<Vector3>& b, std::vector<Vector3>* x) {
  for (int i = 0; i < H.size(); ++i) (*x)[i] = diagonal_inverse[i] * (b[i] - H.OffDiagonalTimes(i, *x));
}

// The linearised pose graph. The structure (unknown numbering, couplings, incidence) is built once;
// Relinearise refreshes the numbers at the current estimate in O(edges).
// For every edge c = (i, j, z, Omega) with error e_c = PoseEdgeError(x_i, x_j, z) (model/residuals.h) and
// its analytic Jacobians J_e_xi, J_e_xj over (x, y, theta), chi2(x + Delta) ~ chi2(x) + 2 g^T Delta +
// Delta^T H Delta with
//   H_ii += J_e_xi^T Omega J_e_xi,   H_jj += J_e_xj^T Omega J_e_xj,   H_ij += J_e_xi^T Omega J_e_xj,
//   g_i  += J_e_xi^T Omega e_c,      g_j  += J_e_xj^T Omega e_c,
// the Gauss-Newton system (chi2's common factor 2 cancels). e_theta is wrapped to [-pi, pi), so the model
// aims at the nearest branch of the angle. Unknowns: the non-gauge poses (Problem2D::GaugePoses() have no
// row) in id order; an edge to a gauge pose adds to the other end's H_ii and g_i only. Either end of an
// edge may come first.
class PoseGraphSystem {
 public:
  explicit PoseGraphSystem(const Problem2D& problem) {
    const int num_poses = static_cast<int>(problem.poses.size());
    std::vector<bool> gauge(num_poses, false);
    for (int p : problem.GaugePoses()) gauge[p] = true;
    unknown_of_pose_.assign(num_poses, -1);
    for (int p : problem.PosesById()) {
      if (gauge[p]) continue;
      unknown_of_pose_[p] = static_cast<int>(pose_of_unknown_.size());
      pose_of_unknown_.push_back(p);
    }
    H_.diagonal.assign(pose_of_unknown_.size(), Matrix3::Zero());
    rhs_.assign(pose_of_unknown_.size(), Vector3::Zero());
    coupling_of_edge_.assign(problem.edges.size(), -1);
    for (size_t e = 0; e < problem.edges.size(); ++e) {
      const int a = unknown_of_pose_[problem.edges[e].from], b = unknown_of_pose_[problem.edges[e].to];
      if (a < 0 || b < 0) continue;
      coupling_of_edge_[e] = static_cast<int>(H_.couplings.size());
      H_.couplings.push_back({a, b, Matrix3::Zero()});
    }
    H_.BuildIncidence();
  }

  int size() const { return H_.size(); }
  const BlockMatrix& H() const { return H_; }
  // -g, the right-hand side of H Delta = -g.
  const std::vector<Vector3>& rhs() const { return rhs_; }

  void Relinearise(const Problem2D& problem) {
    for (Matrix3& d : H_.diagonal) d.setZero();
    for (Vector3& r : rhs_) r.setZero();
    for (size_t e = 0; e < problem.edges.size(); ++e) {
      const PoseEdge& edge = problem.edges[e];
      Matrix3 J_e_xi, J_e_xj;
      const Vector3 err = PoseEdgeError(problem.poses[edge.from].estimate, problem.poses[edge.to].estimate,
                                        edge.measurement, &J_e_xi, &J_e_xj);
      const Matrix3 OJi = edge.information * J_e_xi, OJj = edge.information * J_e_xj;
      const Vector3 Oe = edge.information * err;
      const int a = unknown_of_pose_[edge.from], b = unknown_of_pose_[edge.to];
      if (a >= 0) {
        H_.diagonal[a] += J_e_xi.transpose() * OJi;
        rhs_[a] -= J_e_xi.transpose() * Oe;
      }
      if (b >= 0) {
        H_.diagonal[b] += J_e_xj.transpose() * OJj;
        rhs_[b] -= J_e_xj.transpose() * Oe;
      }
      if (coupling_of_edge_[e] >= 0) H_.couplings[coupling_of_edge_[e]].block = J_e_xi.transpose() * OJj;
    }
  }

  // x_p <- x_p + Delta_k for the pose p of every unknown k, component-wise on (x, y, theta); theta is not
  // wrapped (the state keeps the unwrapped heading; errors are wrapped where they are evaluated).
  void Apply(const std::vector<Vector3>& delta, Problem2D* problem) const {
    for (size_t k = 0; k < pose_of_unknown_.size(); ++k) {
      SE2& x = problem->poses[pose_of_unknown_[k]].estimate;
      x = SE2(x.x() + delta[k].x(), x.y() + delta[k].y(), x.theta() + delta[k].z());
    }
  }

 private:
  std::vector<int> pose_of_unknown_;
  std::vector<int> unknown_of_pose_;   // -1 for a gauge pose
  std::vector<int> coupling_of_edge_;  // -1 when an end is a gauge pose
  BlockMatrix H_;
  std::vector<Vector3> rhs_;
};

}  // namespace loopbench::internal
