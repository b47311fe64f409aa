// Joining with permanent marginalisation (docs/treemap.md §1.9) and sparsification (§1.10): both replace
// leaves by the marginal of their rows over the variables that stay.

#include <Eigen/QR>
#include <algorithm>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "treemap/backend_internal.h"

namespace loopbench {
namespace {

// Rows [a | b] over `columns` with the first `drop` columns marginalised out: the rows of Q^T [a | b] that
// are orthogonal to the dropped columns' range (rank-revealing, so an undetermined dropped variable takes
// no information with it), compressed to a triangle.
TreemapLeaf Marginalize(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, const std::vector<int>& columns,
                        int drop) {
  const Eigen::Index keep_cols = static_cast<Eigen::Index>(columns.size()) - drop;
  Eigen::MatrixXd rest(a.rows(), keep_cols + 1);
  rest << a.rightCols(keep_cols), b;
  if (drop > 0 && a.rows() > 0) {
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a.leftCols(drop));
    const Eigen::Index rank = qr.rank();
    rest = (qr.householderQ().transpose() * rest).bottomRows(a.rows() - rank).eval();
  }
  const Eigen::Index kept = std::min<Eigen::Index>(rest.rows(), keep_cols + 1);
  Eigen::MatrixXd r = Eigen::MatrixXd::Zero(kept, keep_cols + 1);
  if (kept > 0) {
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(rest);
    r = qr.matrixQR().topRows(kept).triangularView<Eigen::Upper>();
  }
  TreemapLeaf leaf;
  leaf.variables.assign(columns.begin() + drop, columns.end());
  leaf.a = r.leftCols(keep_cols);
  leaf.b = r.col(keep_cols);
  return leaf;
}

// Rank of `a` with every column scaled to unit length, so that a variable's units do not decide its rank;
// stricter than the factorisation's rank test (§4), so that a split it accepts is not refused there.
Eigen::Index ScaledRank(Eigen::MatrixXd a) {
  if (a.rows() == 0 || a.cols() == 0) return 0;  // Eigen's QR does not take empty matrices
  for (Eigen::Index j = 0; j < a.cols(); ++j) {
    const double norm = a.col(j).stableNorm();
    if (norm > 0.0) a.col(j) /= norm;
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  qr.setThreshold(1e-9);
  return qr.rank();
}

// Whether splitting `split` into one copy per leaf and marginalising the copies (`before` -> `after`)
// keeps the rank of what the leaves say about their other variables (§1.10). Shared, those variables'
// information has rank r(A) - r(A_split) over the stacked rows A; split, r of the stacked marginals. The
// split information is never more (a PSD bound), so equal ranks mean equal null spaces, and the rest of
// the tree adds the same rows to both: the whole system stays as determined as it was.
bool SplitKeepsRank(const std::vector<const TreemapLeaf*>& before, const std::vector<TreemapLeaf>& after,
                    const std::vector<int>& split) {
  std::unordered_map<int, Eigen::Index> column;
  for (int v : split) column.emplace(v, static_cast<Eigen::Index>(column.size()));
  const Eigen::Index split_cols = static_cast<Eigen::Index>(column.size());
  Eigen::Index rows = 0, after_rows = 0;
  for (const TreemapLeaf* leaf : before) {
    rows += leaf->a.rows();
    for (int v : leaf->variables) column.emplace(v, static_cast<Eigen::Index>(column.size()));
  }
  for (const TreemapLeaf& leaf : after) after_rows += leaf.a.rows();
  const Eigen::Index cols = static_cast<Eigen::Index>(column.size());
  Eigen::MatrixXd shared = Eigen::MatrixXd::Zero(rows, cols);
  Eigen::MatrixXd apart = Eigen::MatrixXd::Zero(after_rows, cols - split_cols);
  Eigen::Index row = 0;
  for (const TreemapLeaf* leaf : before) {
    for (size_t j = 0; j < leaf->variables.size(); ++j) {
      shared.block(row, column.at(leaf->variables[j]), leaf->a.rows(), 1) =
          leaf->a.col(static_cast<Eigen::Index>(j));
    }
    row += leaf->a.rows();
  }
  row = 0;
  for (const TreemapLeaf& leaf : after) {
    for (size_t j = 0; j < leaf.variables.size(); ++j) {
      apart.block(row, column.at(leaf.variables[j]) - split_cols, leaf.a.rows(), 1) =
          leaf.a.col(static_cast<Eigen::Index>(j));
    }
    row += leaf.a.rows();
  }
  return ScaledRank(apart) == ScaledRank(shared) - ScaledRank(shared.leftCols(split_cols));
}

}  // namespace

// Frees every node of node's subtree and puts a new leaf in its place.
int Treemap::Impl::ReplaceByLeaf(int node, TreemapLeaf leaf) {
  const int parent = nodes_[node].parent;
  const int side = parent >= 0 && nodes_[parent].child[1] == node ? 1 : 0;
  const int removed_leaves = nodes_[node].leaf_count;
  std::vector<int> stack = {node};
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    if (nodes_[n].IsLeaf()) {
      leaf_node_[nodes_[n].leaf_id] = -1;
    } else {
      stack.insert(stack.end(), nodes_[n].child, nodes_[n].child + 2);
    }
    FreeNode(n);
  }
  const int fresh = NewNode();
  const int id = static_cast<int>(leaf_node_.size());
  leaf_node_.push_back(fresh);
  nodes_[fresh].leaf_id = id;
  nodes_[fresh].leaf = std::move(leaf);
  nodes_[fresh].compact = true;  // Marginalize's triangle: freed once factored (§1.13)
  nodes_[fresh].leaf_count = 1;
  Link(parent, side, fresh);
  AddLeafCount(parent, 1 - removed_leaves);
  leaves_ += 1 - removed_leaves;
  Invalidate(fresh);
  RefreshLists();
  return id;
}

int Treemap::Impl::JoinSubtree(int node) {
  if (node < 0 || node >= static_cast<int>(nodes_.size()) || nodes_[node].leaf_count == 0) {
    throw std::invalid_argument("treemap: JoinSubtree of a node that does not exist");
  }
  std::vector<int> leaves, stack = {node};
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    if (nodes_[n].IsLeaf()) {
      if (!nodes_[n].integrable) {
        throw std::invalid_argument("treemap: leaf " + std::to_string(nodes_[n].leaf_id) +
                                    " cannot be joined");
      }
      leaves.push_back(n);
    } else {
      stack.insert(stack.end(), nodes_[n].child, nodes_[n].child + 2);
    }
  }
  // Columns: the variables to drop (marginalisable, no user outside), then the rest in first appearance.
  std::vector<int> order;
  std::vector<std::pair<int, int>> inside;  // (variable, users inside), sorted
  Eigen::Index rows = 0;
  for (int n : leaves) {
    const TreemapLeaf& leaf = LeafRows(n);  // rebuilt from the factor if released
    rows += leaf.a.rows();
    for (int v : leaf.variables) {
      auto it = std::lower_bound(inside.begin(), inside.end(), std::make_pair(v, 0));
      if (it != inside.end() && it->first == v) {
        ++it->second;
      } else {
        inside.insert(it, {v, 1});
        order.push_back(v);
      }
    }
  }
  auto users_inside = [&](int v) {
    return std::lower_bound(inside.begin(), inside.end(), std::make_pair(v, 0))->second;
  };
  auto dropped = [&](int v) { return marginalizable_[v] && users_inside(v) == total_[v]; };
  std::stable_partition(order.begin(), order.end(), dropped);
  const int drop = static_cast<int>(std::count_if(order.begin(), order.end(), dropped));
  std::vector<std::pair<int, int>>& columns = scratch_columns_;
  columns.clear();
  for (size_t j = 0; j < order.size(); ++j) columns.emplace_back(order[j], static_cast<int>(j));
  std::sort(columns.begin(), columns.end());
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(rows, static_cast<Eigen::Index>(order.size()));
  Eigen::VectorXd b(rows);
  Eigen::Index row = 0;
  for (int n : leaves) {
    const TreemapLeaf& leaf = LeafRows(n);
    for (size_t j = 0; j < leaf.variables.size(); ++j) {
      a.block(row, ColumnOf(columns, leaf.variables[j]), leaf.a.rows(), 1) =
          leaf.a.col(static_cast<Eigen::Index>(j));
    }
    b.segment(row, leaf.b.size()) = leaf.b;
    row += leaf.a.rows();
  }
  TreemapLeaf joined = Marginalize(a, b, order, drop);
  for (const auto& [v, users] : inside) {
    if (dropped(v)) {
      total_[v] = 0;
      elim_node_[v] = -1;
    } else {
      total_[v] -= users - 1;
    }
  }
  ++joins_;
  marginalized_ += drop;
  return ReplaceByLeaf(node, std::move(joined));
}

bool Treemap::Impl::SparsifyOut(const std::vector<int>& variables) {
  std::vector<int> split = variables;
  std::sort(split.begin(), split.end());
  split.erase(std::unique(split.begin(), split.end()), split.end());
  std::vector<int> leaf_ids;
  for (int v : split) {
    if (UseCount(v) == 0)
      throw std::invalid_argument("treemap: SparsifyOut of unused variable " + std::to_string(v));
    for (int id : LeavesUsing(v)) leaf_ids.push_back(id);
  }
  std::sort(leaf_ids.begin(), leaf_ids.end());
  leaf_ids.erase(std::unique(leaf_ids.begin(), leaf_ids.end()), leaf_ids.end());
  for (int id : leaf_ids) {
    if (!nodes_[leaf_node_[id]].integrable) {
      throw std::invalid_argument("treemap: leaf " + std::to_string(id) + " cannot be sparsified");
    }
  }
  auto is_split = [&](int v) { return std::binary_search(split.begin(), split.end(), v); };
  std::vector<const TreemapLeaf*> before;
  std::vector<TreemapLeaf> after;
  for (int id : leaf_ids) {
    const TreemapLeaf& leaf = LeafRows(leaf_node_[id]);
    std::vector<Eigen::Index> perm(leaf.variables.size());
    for (size_t j = 0; j < perm.size(); ++j) perm[j] = static_cast<Eigen::Index>(j);
    std::stable_partition(perm.begin(), perm.end(),
                          [&](Eigen::Index j) { return is_split(leaf.variables[j]); });
    std::vector<int> columns;
    Eigen::MatrixXd a(leaf.a.rows(), leaf.a.cols());
    for (size_t j = 0; j < perm.size(); ++j) {
      columns.push_back(leaf.variables[perm[j]]);
      a.col(static_cast<Eigen::Index>(j)) = leaf.a.col(perm[j]);
    }
    const int drop = static_cast<int>(std::count_if(columns.begin(), columns.end(), is_split));
    before.push_back(&leaf);
    after.push_back(Marginalize(a, leaf.b, columns, drop));
  }
  if (!SplitKeepsRank(before, after, split)) {
    ++splits_refused_;
    return false;
  }
  for (size_t i = 0; i < leaf_ids.size(); ++i) {
    const int node = leaf_node_[leaf_ids[i]];
    nodes_[node].leaf = std::move(after[i]);
    nodes_[node].compact = true;
    nodes_[node].rebuilt = false;
    Invalidate(node);
  }
  for (int v : split) {
    total_[v] = 0;
    elim_node_[v] = -1;
  }
  sparsified_ += static_cast<std::int64_t>(split.size());
  RefreshLists();
  return true;
}

}  // namespace loopbench
