// The numerical half of the treemap backend: the upward QR pass and the downward back-substitution
// (docs/treemap.md §1.4, §1.5). Tree structure and bookkeeping live in backend.cc.

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "treemap/backend_internal.h"

namespace loopbench {
namespace {

// A diagonal entry of an eliminated block below this fraction of its own column's norm counts as zero (the
// original asserts a non-zero divisor, docs/treemap.md §4). Per column, not the whole stacked block's
// norm: information 1e200 on one edge beside 1 on the next is a valid problem, and the weak variable's
// column is then 1e-100 of the block. The column's norm is that of R's column (QR keeps column norms).
// The test is also the precision guard: treemap's rows are absolute (b = U (J x0 - e), linearize.cc), so a
// row of weight w carries rounding of eps * w * |x| into every column it couples, and where a column's
// diagonal is below 1e-12 of its norm that rounding outweighs the column's own information (an observation
// with information 1e24 on one axis beside 1 on the other, passed as full rank, ends at chi2 4e7 where the
// optimum is 0). Such an elimination throws std::range_error, bad input for treemap (SolveTreemap names it).
constexpr double kRankTolerance = 1e-12;
// With float storage every stored entry carries a relative rounding error up to 2^-24 (6e-8), and the
// stacked blocks above inherit it, so a diagonal below 1e-6 (about 17 roundings) of its column's norm may be
// rounding noise rather than information.
constexpr double kRankToleranceFloat = 1e-6;

// Rows whose norms span more than this are sorted by decreasing norm before the QR. Unpivoted Householder
// QR is accurate only to eps times a column's norm, so a prior of weight 100 stacked above an edge of
// weight 1e100 (information 1e200) on the same variable is lost entirely, and the marginal it should
// leave is 0; with the heavy rows first it is kept (Cox and Higham 1998, row-sorted Householder QR for
// weighted least squares). Below the spread, as in every ordinary problem, the rows keep their order.
constexpr double kRowSortSpread = 1e4;

// Sorts the rows of `stacked` by decreasing max-norm of their coefficients (the first `cols` columns)
// when those norms span more than kRowSortSpread; R is the same up to row signs and rounding.
void SortRowsWhenWeightsSpread(int cols, Eigen::MatrixXd* stacked) {
  if (cols == 0 || stacked->rows() < 2) return;
  // First without allocating: almost every block is inside the spread.
  double low = std::numeric_limits<double>::infinity(), high = 0.0;
  for (Eigen::Index i = 0; i < stacked->rows(); ++i) {
    const double n = stacked->row(i).head(cols).cwiseAbs().maxCoeff();
    if (n > 0.0) low = std::min(low, n);
    high = std::max(high, n);
  }
  if (!(high > kRowSortSpread * low)) return;
  const Eigen::VectorXd norm = stacked->leftCols(cols).cwiseAbs().rowwise().maxCoeff();
  Eigen::PermutationMatrix<Eigen::Dynamic> order(stacked->rows());
  order.setIdentity();
  std::stable_sort(order.indices().data(), order.indices().data() + order.size(),
                   [&norm](int a, int b) { return norm[a] > norm[b]; });
  // P^T: row i of the result is row order[i] of the input.
  *stacked = (order.transpose() * *stacked).eval();
}

}  // namespace

void Treemap::Impl::PackedUpper::Assign(const Eigen::Ref<const Eigen::MatrixXd>& m, bool single) {
  rows = static_cast<int>(m.rows());
  cols = static_cast<int>(m.cols());
  // Exactly the size needed, reallocated when it changes (as an Eigen matrix is): a vector's spare
  // capacity would hold on to memory the node no longer uses.
  const std::size_t entries = Entries();
  const std::size_t size = single ? (entries + 1) / 2 : entries;
  if (values.size() != size) std::vector<double>(size).swap(values);
  if (single) {
    auto* bytes = reinterpret_cast<unsigned char*>(values.data());
    for (int i = 0; i < rows; ++i) {
      for (int j = i; j < cols; ++j, bytes += sizeof(float)) {
        const float f = static_cast<float>(m(i, j));
        std::memcpy(bytes, &f, sizeof(float));
      }
    }
    return;
  }
  for (int i = 0; i < rows; ++i) {
    double* row = Row(i);
    for (int j = i; j < cols; ++j) row[j] = m(i, j);
  }
}

const double* Treemap::Impl::PackedUpper::Unpack(bool single, std::vector<double>* out) const {
  if (!single) return values.data();
  const std::size_t entries = Entries();
  if (out->size() < entries) out->resize(std::max(entries, 2 * out->size()));
  const auto* bytes = reinterpret_cast<const unsigned char*>(values.data());
  for (std::size_t k = 0; k < entries; ++k, bytes += sizeof(float)) {
    float f;
    std::memcpy(&f, bytes, sizeof(float));
    (*out)[k] = f;
  }
  return out->data();
}

void Treemap::Impl::Update() {
  ReleaseRebuilt();
  DirtyPostOrder(&Node::factor_valid, root_, &scratch_order_);
  for (int n : scratch_order_) Factorize(n);
}

// A released leaf's rows from its factor (docs/treemap.md §1.13): the conditional's rows over all columns
// on top of the marginal's over the passed ones, in the factor's column order (leaf.variables then). Their
// R^T R and R^T d are those of the rows the factor came from, the residual row included.
const TreemapLeaf& Treemap::Impl::LeafRows(int node) const {
  const Node& n = nodes_[node];
  if (!n.released) return n.leaf;
  const PackedUpper& c = n.conditional;
  const PackedUpper& m = n.marginal;
  const int cols = c.cols - 1;             // == leaf.variables.size()
  const int eliminated = c.cols - m.cols;  // the marginal's first column in the stack
  Eigen::MatrixXd& a = n.leaf.a;
  Eigen::VectorXd& b = n.leaf.b;
  a.setZero(c.rows + m.rows, cols);
  b.resize(c.rows + m.rows);
  std::vector<double> widened;
  const double* packed = c.Unpack(single(), &widened);
  for (int i = 0; i < c.rows; ++i) {
    const double* r = packed + c.Offset(i) - i;
    for (int j = i; j < cols; ++j) a(i, j) = r[j];
    b(i) = r[cols];
  }
  packed = m.Unpack(single(), &widened);
  for (int i = 0; i < m.rows; ++i) {
    const double* r = packed + m.Offset(i) - i;
    for (int j = i; j + 1 < m.cols; ++j) a(c.rows + i, eliminated + j) = r[j];
    b(c.rows + i) = r[m.cols - 1];
  }
  n.released = false;
  n.rebuilt = true;
  rebuilt_.push_back(node);
  return n.leaf;
}

// Called by Factorize once the node's factor holds everything its rows do: a compact, integrable leaf puts
// its variables in the factor's column order (eliminated, then passed) and frees its rows.
void Treemap::Impl::ReleaseRows(int node) {
  Node& n = nodes_[node];
  n.rebuilt = false;
  if (!n.IsLeaf() || !n.compact || !n.integrable) return;
  std::vector<int>& variables = n.leaf.variables;
  size_t k = 0;
  for (int v : n.eliminated) variables[k++] = v;
  for (const auto& [v, count] : n.passed) variables[k++] = v;
  n.leaf.a.resize(0, 0);  // Eigen frees on a size of 0
  n.leaf.b.resize(0);
  n.released = true;
}

// Rows leaf() rebuilt while the factor stayed valid (in the same column order) are freed again.
void Treemap::Impl::ReleaseRebuilt() {
  for (int node : rebuilt_) {
    Node& n = nodes_[node];
    if (!n.rebuilt) continue;  // factored, joined or replaced since
    n.rebuilt = false;
    if (!n.factor_valid || !n.IsLeaf() || !n.compact || !n.integrable) continue;  // Factorize decides
    n.leaf.a.resize(0, 0);
    n.leaf.b.resize(0);
    n.released = true;
  }
  rebuilt_.clear();
}

// docs/treemap.md §1.4: stack, order eliminated-then-passed, unpivoted Householder QR, split.
void Treemap::Impl::Factorize(int node) {
  Node& n = nodes_[node];
  const int ne = static_cast<int>(n.eliminated.size());
  const int np = static_cast<int>(n.passed.size());
  const int cols = ne + np;
  // (variable, column) sorted by variable: the passed list is sorted already, so sort the few eliminated
  // ones and merge.
  std::vector<std::pair<int, int>>& eliminated = scratch_eliminated_columns_;
  eliminated.clear();
  for (int i = 0; i < ne; ++i) eliminated.emplace_back(n.eliminated[i], i);
  std::sort(eliminated.begin(), eliminated.end());
  std::vector<std::pair<int, int>>& columns = scratch_columns_;
  columns.resize(static_cast<size_t>(cols));
  auto e = eliminated.cbegin();
  for (int i = 0, k = 0; i < np || e != eliminated.cend(); ++k) {
    if (i < np && (e == eliminated.cend() || n.passed[i].first < e->first)) {
      columns[k] = {n.passed[i].first, ne + i};
      ++i;
    } else {
      columns[k] = *e++;
    }
  }

  Eigen::MatrixXd stacked;
  if (n.IsLeaf()) {
    const TreemapLeaf& leaf = LeafRows(node);
    stacked.setZero(leaf.a.rows(), cols + 1);
    for (size_t j = 0; j < leaf.variables.size(); ++j) {
      stacked.col(ColumnOf(columns, leaf.variables[j])) = leaf.a.col(static_cast<Eigen::Index>(j));
    }
    stacked.col(cols) = leaf.b;
  } else {
    const Node& c0 = nodes_[n.child[0]];
    const Node& c1 = nodes_[n.child[1]];
    stacked.setZero(c0.marginal.rows + c1.marginal.rows, cols + 1);
    Eigen::Index row = 0;
    for (const Node* c : {&c0, &c1}) {
      const PackedUpper& m = c->marginal;
      const int cp = static_cast<int>(c->passed.size());  // m.cols == cp + 1
      const double* packed = m.Unpack(single(), &scratch_widened_);
      // The child's passed list is sorted too: one forward walk finds its columns.
      std::vector<int>& child_column = scratch_child_column_;
      child_column.resize(static_cast<size_t>(cp));
      auto from = columns.cbegin();
      for (int j = 0; j < cp; ++j) {
        from = std::lower_bound(from, columns.cend(), std::make_pair(c->passed[j].first, 0));
        child_column[j] = from->second;
      }
      for (int i = 0; i < m.rows; ++i, ++row) {
        const double* r = packed + m.Offset(i) - i;
        for (int j = i; j < cp; ++j) stacked(row, child_column[j]) = r[j];
        stacked(row, cols) = r[cp];
      }
    }
  }
  SortRowsWhenWeightsSpread(cols, &stacked);
  const Eigen::Index kept = std::min<Eigen::Index>(stacked.rows(), cols + 1);
  const Eigen::Index cond_rows = std::min<Eigen::Index>(ne, kept);
  if (kept > 0) {
    // In place: the factor overwrites the stack (no copy). Either cond_rows == ne, and the marginal block
    // starts on the diagonal, or the marginal is empty, so both parts are upper triangles of their own.
    const Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(stacked);
    n.conditional.Assign(stacked.topRows(cond_rows), single());
    n.marginal.Assign(stacked.block(cond_rows, ne, kept - cond_rows, np + 1), single());
  } else {
    n.conditional.Assign(Eigen::MatrixXd(0, cols + 1), single());
    n.marginal.Assign(Eigen::MatrixXd(0, np + 1), single());
  }
  n.full_rank = ConditionalFullRank(n.conditional, ne);
  n.factor_valid = true;
  ++qr_count_;
  if (n.IsLeaf()) ReleaseRows(node);
}

// The rank test (§4), once per factorisation on the stored values: each diagonal of R_ee against its own
// column's norm.
bool Treemap::Impl::ConditionalFullRank(const PackedUpper& c, int ne) {
  if (c.rows != ne) return false;
  const double* packed = c.Unpack(single(), &scratch_widened_);
  auto row = [&](int i) { return packed + c.Offset(i) - i; };
  const double tolerance = single() ? kRankToleranceFloat : kRankTolerance;
  for (int i = 0; i < ne; ++i) {
    // |R(0..i, i)| as top * sqrt(sum (r / top)^2), so that entries of 1e200 do not overflow when squared.
    double top = 0.0, sum = 0.0;
    for (int h = 0; h <= i; ++h) top = std::max(top, std::abs(row(h)[i]));
    for (int h = 0; top > 0.0 && h <= i; ++h) sum += (row(h)[i] / top) * (row(h)[i] / top);
    if (!(std::abs(row(i)[i]) > tolerance * top * std::sqrt(sum))) return false;
  }
  return true;
}

// docs/treemap.md §1.5: x_e = R_ee^-1 (d_e - R_ep x_p), with x_p already set by the ancestors. `rhs` and
// `widened` (the conditional as doubles, float storage) are the caller's scratch (grown as needed), so the
// walk over thousands of nodes allocates nothing.
void Treemap::Impl::BackSubstitute(int node, double* x, std::vector<double>* rhs,
                                   std::vector<double>* widened) const {
  const Node& n = nodes_[node];
  const int ne = static_cast<int>(n.eliminated.size());
  if (ne == 0) return;
  const int np = static_cast<int>(n.passed.size());
  const PackedUpper& c = n.conditional;
  const double* packed = c.Unpack(single(), widened);
  auto row = [&](int i) { return packed + c.Offset(i) - i; };  // c.Row(i) in either storage
  if (!n.full_rank) {
    throw std::range_error("treemap: rank-deficient elimination at node " + std::to_string(node) +
                           " (variable " + std::to_string(n.eliminated.front()) + "...)");
  }
  // rhs holds x_e, and behind it R_ee unpacked when ne > 8.
  const size_t need = static_cast<size_t>(ne) * (ne > 8 ? ne + 1 : 1);
  if (rhs->size() < need) rhs->resize(std::max(need, 2 * rhs->size()));
  // Plain loops: ne is mostly a handful, where Eigen's per-expression setup dominated (a fifth of a small
  // million-loop run). Every value goes through the operations of Eigen's code in its order (an axpy per
  // column, then for ne <= 8 one panel of its triangular solver), so the results are bit-identical; larger
  // blocks are unpacked and go through Eigen.
  double* xe = rhs->data();
  for (int i = 0; i < ne; ++i) {  // row by row, as the rows are stored; each x_e[i] sums in Eigen's order
    const double* r = row(i) + ne;
    double sum = r[np];
    for (int j = 0; j < np; ++j) sum -= r[j] * x[n.passed[j].first];
    xe[i] = sum;
  }
  if (ne <= 8) {
    for (int i = ne - 1; i >= 0; --i) {
      if (xe[i] == 0.0) continue;  // as Eigen
      xe[i] /= row(i)[i];
      for (int h = 0; h < i; ++h) xe[h] -= xe[i] * row(h)[i];
    }
  } else {
    Eigen::Map<Eigen::MatrixXd> r_ee(xe + ne, ne, ne);  // only its upper triangle is read
    for (int i = 0; i < ne; ++i) {
      for (int j = i; j < ne; ++j) r_ee(i, j) = row(i)[j];
    }
    Eigen::Map<Eigen::VectorXd> v(xe, ne);
    r_ee.triangularView<Eigen::Upper>().solveInPlace(v);
  }
  for (int i = 0; i < ne; ++i) x[n.eliminated[i]] = xe[i];
}

Eigen::VectorXd Treemap::Impl::Estimate() {
  Eigen::VectorXd x = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(total_.size()),
                                                std::numeric_limits<double>::quiet_NaN());
  EstimateInto({x.data(), static_cast<std::size_t>(x.size())});
  return x;
}

int Treemap::Impl::EstimateInto(std::span<double> x) {
  if (x.size() < total_.size()) {
    throw std::invalid_argument("treemap: EstimateInto needs room for " + std::to_string(total_.size()) +
                                " variables, got " + std::to_string(x.size()));
  }
  Update();
  std::vector<int> stack;
  std::vector<double> rhs, widened;
  int written = 0;
  if (root_ >= 0) stack.push_back(root_);
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    BackSubstitute(n, x.data(), &rhs, &widened);
    ++back_substitutions_;
    written += static_cast<int>(nodes_[n].eliminated.size());
    if (!nodes_[n].IsLeaf()) stack.insert(stack.end(), nodes_[n].child, nodes_[n].child + 2);
  }
  return written;
}

// Back-substitutes the nodes on the root paths of the variables' elimination nodes, top-down, into x
// (indexed by id). Every eliminated variable of those nodes is written; with `undo`, each entry's value
// before the call is saved first, so that the caller can put back the ones it did not ask for.
void Treemap::Impl::SolvePaths(const std::vector<int>& variables, double* x,
                               std::vector<std::pair<int, double>>* undo) {
  for (int v : variables) {
    if (UseCount(v) == 0) throw std::out_of_range("treemap: no leaf uses variable " + std::to_string(v));
  }
  Update();
  // Mark the elimination nodes' paths: each node's passed variables are eliminated at its ancestors.
  std::vector<int> marked;
  for (int v : variables) {
    for (int p = elim_node_[v]; p >= 0 && !mark_[p]; p = nodes_[p].parent) {
      mark_[p] = 1;
      marked.push_back(p);
    }
  }
  // Entries are written top-down before they are read (a marked node's passed variables are eliminated at
  // its marked ancestors).
  std::vector<int> stack;
  std::vector<double> rhs, widened;
  if (!variables.empty()) stack.push_back(root_);
  try {
    while (!stack.empty()) {
      const int n = stack.back();
      stack.pop_back();
      if (undo != nullptr) {
        for (int v : nodes_[n].eliminated) undo->emplace_back(v, x[v]);
      }
      BackSubstitute(n, x, &rhs, &widened);
      ++back_substitutions_;
      if (nodes_[n].IsLeaf()) continue;
      for (int c : nodes_[n].child) {
        if (mark_[c]) stack.push_back(c);
      }
    }
  } catch (...) {
    for (int p : marked) mark_[p] = 0;
    throw;
  }
  for (int p : marked) mark_[p] = 0;
}

std::vector<double> Treemap::Impl::Estimate(const std::vector<int>& variables) {
  // A persistent scratch vector, not one of every variable's size per call: a selective estimate must
  // cost what its paths cost, not O(variables ever allocated). It grows by doubling: resized to the exact
  // count it was a fresh allocation, page faults included, on every step that adds a variable. A caller
  // that keeps its own array avoids it altogether (EstimateInto below).
  if (const auto needed = static_cast<Eigen::Index>(total_.size()); scratch_.size() < needed) {
    scratch_.resize(std::max(needed, 2 * scratch_.size()));
  }
  SolvePaths(variables, scratch_.data(), nullptr);
  std::vector<double> result;
  result.reserve(variables.size());
  for (int v : variables) result.push_back(scratch_[v]);
  return result;
}

int Treemap::Impl::EstimateInto(const std::vector<int>& variables, std::span<double> x) {
  if (x.size() < total_.size()) {
    throw std::invalid_argument("treemap: EstimateInto needs room for " + std::to_string(total_.size()) +
                                " variables, got " + std::to_string(x.size()));
  }
  std::vector<std::pair<int, double>>& undo = scratch_undo_;
  undo.clear();
  try {
    SolvePaths(variables, x.data(), &undo);
  } catch (...) {
    for (auto it = undo.rbegin(); it != undo.rend(); ++it) x[it->first] = it->second;
    throw;
  }
  // Keep the asked-for values, put every other entry the paths wrote back as it was.
  std::vector<double>& values = scratch_values_;
  values.clear();
  for (int v : variables) values.push_back(x[v]);
  for (auto it = undo.rbegin(); it != undo.rend(); ++it) x[it->first] = it->second;
  for (std::size_t i = 0; i < variables.size(); ++i) x[variables[i]] = values[i];
  return static_cast<int>(variables.size());
}

double Treemap::Impl::MinimumCost() {
  Update();
  if (root_ < 0) return 0.0;
  const PackedUpper& m = nodes_[root_].marginal;
  std::vector<double> widened;
  const double* packed = m.Unpack(single(), &widened);
  double sum = 0.0;
  for (std::size_t k = 0; k < m.Entries(); ++k) sum += packed[k] * packed[k];
  return sum;
}

}  // namespace loopbench
