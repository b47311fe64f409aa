#pragma once

// The gn engine's normal equations H dx = -g (internal): the pattern of H's lower triangle in compressed
// columns, computed once from the problem's edges, and the per-edge positions of its blocks, so that
// Assemble() writes every edge's J^T Omega J straight into the value array and J^T Omega e into g.
//
// Variables: each free pose 3 (x, y, theta), then each free point 2 (x, y); gauge poses and fixed points have
// none. An edge with one fixed end adds only to the other end's diagonal block.

#include <Eigen/Core>
#include <vector>

#include "loopbench/model/problem2d.h"

namespace loopbench::internal {

class NormalEquations {
 public:
  explicit NormalEquations(const Problem2D& problem);

  int size() const { return size_; }
  const std::vector<int>& col_ptr() const { return col_ptr_; }
  const std::vector<int>& row_index() const { return row_index_; }

  // Fills values (the lower triangle of H, in row_index order) and g at the problem's estimate; returns
  // chi2 there.
  double Assemble(const Problem2D& problem, double* values, std::vector<double>* g) const;

  // Offsets of the diagonal entries in the value array (for damping).
  const std::vector<int>& diagonal() const { return diagonal_; }

  // Adds step dx to the estimates of the free vertices (theta wrapped, as the Ceres pose manifold does).
  void Apply(const std::vector<double>& dx, Problem2D* problem) const;

 private:
  // Where an edge's blocks go: variable offsets of its two ends (-1: fixed), and the offset of its
  // off-diagonal block within the columns of the lower-offset end (-1: none).
  struct Slot {
    int first = -1, second = -1;
    int off_diagonal = -1;
  };
  void AddDiagonal(int var, int size, const double* block, int ld, double* values) const;
  // For the block of C variables at `var` (nothing when var < 0): g += J^T W e and its diagonal block
  // += J^T W J, given We and WJ.
  template <int R, int C>
  void AddBlock(int var, const Eigen::Matrix<double, R, C>& J, const Eigen::Matrix<double, R, 1>& We,
                const Eigen::Matrix<double, R, C>& WJ, std::vector<double>* g, double* values) const;
  // One residual e (information W) over blocks a and b at slot s, J_a = de/da and J_b = de/db: its
  // gradient and Hessian blocks into g and values. Returns e^T W e.
  template <int R, int A, int B>
  double AddTerm(const Slot& s, const Eigen::Matrix<double, R, 1>& e, const Eigen::Matrix<double, R, R>& W,
                 const Eigen::Matrix<double, R, A>& J_a, const Eigen::Matrix<double, R, B>& J_b,
                 std::vector<double>* g, double* values) const;
  // AddTerm for every term (edge or observation) at its slot, linearize(term, &J_a, &J_b) giving its error;
  // each e^T W e is added to *chi2 in turn.
  template <int R, int A, int B, typename Term, typename Linearize>
  void AddTerms(const std::vector<Term>& terms, const std::vector<Slot>& slots, Linearize linearize,
                double* chi2, std::vector<double>* g, double* values) const;
  void AddOffDiagonal(int col_var, int col_size, int within, int rows, const double* block, int ld,
                      double* values) const;

  int size_ = 0;
  std::vector<int> pose_var_, point_var_;  // variable offset per vertex, -1 when fixed
  std::vector<int> col_ptr_, row_index_, diagonal_;
  std::vector<Slot> edge_slots_, observation_slots_;
};

}  // namespace loopbench::internal
