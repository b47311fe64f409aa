#include "gn/cholmod_factor.h"

#include <algorithm>
#include <stdexcept>

namespace loopbench::internal {

std::vector<int> BlockOrder(int blocks, const std::vector<std::pair<int, int>>& links) {
  cholmod_common common;
  cholmod_start(&common);
  common.print = 0;
  common.error_handler = nullptr;
  // The pattern's upper triangle (stype 1), one column per block, the diagonal included.
  std::vector<std::vector<int>> rows(blocks);
  for (int b = 0; b < blocks; ++b) rows[b].push_back(b);
  for (auto [a, b] : links) rows[std::max(a, b)].push_back(std::min(a, b));
  size_t nnz = 0;
  for (auto& r : rows) {
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
    nnz += r.size();
  }
  cholmod_sparse* a = cholmod_allocate_sparse(blocks, blocks, nnz, 1, 1, 1, CHOLMOD_PATTERN, &common);
  if (a == nullptr) throw std::runtime_error("CHOLMOD: out of memory");
  int* p = static_cast<int*>(a->p);
  int* i = static_cast<int*>(a->i);
  p[0] = 0;
  for (int b = 0; b < blocks; ++b) {
    std::copy(rows[b].begin(), rows[b].end(), i + p[b]);
    p[b + 1] = p[b] + static_cast<int>(rows[b].size());
  }
  cholmod_factor* l = cholmod_analyze(a, &common);
  if (l == nullptr) throw std::runtime_error("CHOLMOD: block analysis failed");
  const int* perm = static_cast<const int*>(l->Perm);
  std::vector<int> order(perm, perm + blocks);
  cholmod_free_factor(&l, &common);
  cholmod_free_sparse(&a, &common);
  cholmod_finish(&common);
  return order;
}

CholmodFactor::CholmodFactor(int n, const std::vector<int>& col_ptr, const std::vector<int>& row_index,
                             bool supernodal)
    : n_(n) {
  cholmod_start(&common_);
  common_.print = 0;
  common_.error_handler = nullptr;
  common_.quick_return_if_not_posdef = 1;  // a failed factorisation is retried with damping
  common_.supernodal = supernodal ? CHOLMOD_SUPERNODAL : CHOLMOD_SIMPLICIAL;
  common_.nmethods = 1;  // the pattern comes in a fill-reducing order: factorise it as it is
  common_.method[0].ordering = CHOLMOD_NATURAL;
  common_.postorder = 0;
  const size_t nnz = row_index.size();
  a_ = cholmod_allocate_sparse(n, n, nnz, /*sorted=*/1, /*packed=*/1, /*stype=*/-1, CHOLMOD_REAL, &common_);
  b_ = cholmod_zeros(n, 1, CHOLMOD_REAL, &common_);
  if (a_ == nullptr || b_ == nullptr) throw std::runtime_error("CHOLMOD: out of memory");
  std::copy(col_ptr.begin(), col_ptr.end(), static_cast<int*>(a_->p));
  std::copy(row_index.begin(), row_index.end(), static_cast<int*>(a_->i));
  std::fill_n(values(), nnz, 0.0);
  l_ = cholmod_analyze(a_, &common_);
  if (l_ == nullptr) throw std::runtime_error("CHOLMOD: symbolic analysis failed");
}

CholmodFactor::~CholmodFactor() {
  cholmod_free_dense(&e_, &common_);
  cholmod_free_dense(&y_, &common_);
  cholmod_free_dense(&x_, &common_);
  cholmod_free_dense(&b_, &common_);
  cholmod_free_factor(&l_, &common_);
  cholmod_free_sparse(&a_, &common_);
  cholmod_finish(&common_);
}

bool CholmodFactor::Factorize() {
  const int ok = cholmod_factorize(a_, l_, &common_);
  return ok && common_.status == CHOLMOD_OK && l_->minor == static_cast<size_t>(n_);
}

void CholmodFactor::Solve(const std::vector<double>& b, std::vector<double>* x) {
  std::copy(b.begin(), b.end(), static_cast<double*>(b_->x));
  if (!cholmod_solve2(CHOLMOD_A, l_, b_, nullptr, &x_, nullptr, &y_, &e_, &common_)) {
    throw std::runtime_error("CHOLMOD: solve failed");
  }
  const double* r = static_cast<const double*>(x_->x);
  x->assign(r, r + n_);
}

long long CholmodFactor::factor_nonzeros() const { return static_cast<long long>(common_.lnz); }

bool CholmodFactor::supernodal() const { return l_->is_super != 0; }

}  // namespace loopbench::internal
