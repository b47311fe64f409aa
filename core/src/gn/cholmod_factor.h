#pragma once

// A symmetric positive-definite matrix of fixed pattern, factorised again and again by CHOLMOD (internal to
// the gn engine): the lower triangle in compressed columns, the symbolic analysis (ordering, supernodes)
// done once in the constructor, then Factorize() after each refill of values() and Solve().

#include <cholmod.h>

#include <utility>
#include <vector>

namespace loopbench::internal {

// A fill-reducing order of the blocks of a symmetric block matrix, from CHOLMOD's analysis of the block
// pattern (AMD or METIS, whichever it finds best, then a weighted postorder): order[k] is the block put k-th.
// `links` are the off-diagonal blocks (pairs of block indices, any order, duplicates allowed).
std::vector<int> BlockOrder(int blocks, const std::vector<std::pair<int, int>>& links);

class CholmodFactor {
 public:
  // col_ptr (n + 1 entries) and row_index describe the lower triangle, rows sorted within each column, in an
  // order already fill-reducing (BlockOrder): factorised as it is, with no permutation of its own.
  CholmodFactor(int n, const std::vector<int>& col_ptr, const std::vector<int>& row_index, bool supernodal);
  ~CholmodFactor();
  CholmodFactor(const CholmodFactor&) = delete;
  CholmodFactor& operator=(const CholmodFactor&) = delete;

  // The matrix's values, in the order of row_index: refill, then Factorize().
  double* values() { return static_cast<double*>(a_->x); }
  // False when the matrix is not (numerically) positive-definite.
  bool Factorize();
  // x = A^-1 b after a successful Factorize().
  void Solve(const std::vector<double>& b, std::vector<double>* x);

  long long factor_nonzeros() const;
  bool supernodal() const;

 private:
  int n_;
  cholmod_common common_;
  cholmod_sparse* a_ = nullptr;
  cholmod_factor* l_ = nullptr;
  cholmod_dense* b_ = nullptr;
  cholmod_dense* x_ = nullptr;  // cholmod_solve2's reusable result and workspaces
  cholmod_dense* y_ = nullptr;
  cholmod_dense* e_ = nullptr;
};

}  // namespace loopbench::internal
