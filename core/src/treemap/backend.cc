#include <algorithm>
#include <iterator>
#include <stdexcept>
#include <string>

#include "treemap/backend_internal.h"

namespace loopbench {
namespace {

void CheckLeaf(const TreemapLeaf& leaf) {
  if (leaf.variables.empty()) throw std::invalid_argument("treemap leaf: no variables");
  if (leaf.a.cols() != static_cast<Eigen::Index>(leaf.variables.size()) || leaf.b.size() != leaf.a.rows()) {
    throw std::invalid_argument("treemap leaf: a is " + std::to_string(leaf.a.rows()) + "x" +
                                std::to_string(leaf.a.cols()) + ", b has " + std::to_string(leaf.b.size()) +
                                " rows, " + std::to_string(leaf.variables.size()) + " variables");
  }
  std::vector<int> sorted = leaf.variables;
  std::sort(sorted.begin(), sorted.end());
  if (sorted.front() < 0) throw std::invalid_argument("treemap leaf: negative variable id");
  if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) {
    throw std::invalid_argument("treemap leaf: repeated variable id");
  }
  if (!leaf.a.allFinite() || !leaf.b.allFinite()) throw std::invalid_argument("treemap leaf: not finite");
}

std::vector<int> Sorted(std::vector<int> v) {
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace

int Treemap::Impl::NewNode() {
  if (!free_nodes_.empty()) {
    const int n = free_nodes_.back();
    free_nodes_.pop_back();
    nodes_[n] = Node{};
    return n;
  }
  nodes_.emplace_back();
  mark_.push_back(0);
  return static_cast<int>(nodes_.size()) - 1;
}

void Treemap::Impl::FreeNode(int node) {
  nodes_[node] = Node{};
  free_nodes_.push_back(node);
}

void Treemap::Impl::Reserve(int variables, int leaves) {
  if (variables < 0 || leaves < 0) throw std::invalid_argument("treemap: Reserve of a negative count");
  const auto v = static_cast<size_t>(variables);
  total_.reserve(v);
  elim_node_.reserve(v);
  marginalizable_.reserve(v);
  leaf_node_.reserve(static_cast<size_t>(leaves));
}

void Treemap::Impl::EnsureVariable(int variable) {
  if (variable >= static_cast<int>(total_.size())) {
    total_.resize(variable + 1, 0);
    elim_node_.resize(variable + 1, -1);
    marginalizable_.resize(variable + 1, 0);
  }
}

// Clears both flags on `node` and on its ancestors up to the first one already dirty (invariant: a dirty
// node's ancestors are dirty).
void Treemap::Impl::Invalidate(int node) {
  if (node < 0) return;
  nodes_[node].lists_valid = nodes_[node].factor_valid = false;
  for (int p = nodes_[node].parent; p >= 0 && (nodes_[p].lists_valid || nodes_[p].factor_valid);
       p = nodes_[p].parent) {
    nodes_[p].lists_valid = nodes_[p].factor_valid = false;
  }
}

// Pairs the new leaf with a sibling chosen by Options::insertion under a new parent (docs/treemap.md §1.7).
void Treemap::Impl::Insert(int leaf_node) {
  nodes_[leaf_node].leaf_count = 1;
  if (root_ < 0) {
    root_ = leaf_node;
    return;
  }
  int sibling = root_;  // kNewRoot and kOptimal (PlaceNewLeaf moves it later)
  if (options_.insertion == TreemapOptions::Insertion::kBalanced) {
    while (!nodes_[sibling].IsLeaf()) {
      const Node& s = nodes_[sibling];
      sibling = nodes_[s.child[1]].leaf_count < nodes_[s.child[0]].leaf_count ? s.child[1] : s.child[0];
    }
  }
  const int parent = NewNode();
  const int grand = nodes_[sibling].parent;
  nodes_[parent].parent = grand;
  nodes_[parent].child[0] = sibling;
  nodes_[parent].child[1] = leaf_node;
  nodes_[parent].leaf_count = nodes_[sibling].leaf_count + 1;
  nodes_[sibling].parent = parent;
  nodes_[leaf_node].parent = parent;
  if (grand < 0) {
    root_ = parent;
  } else {
    nodes_[grand].child[nodes_[grand].child[0] == sibling ? 0 : 1] = parent;
  }
  for (int p = grand; p >= 0; p = nodes_[p].parent) ++nodes_[p].leaf_count;
  Invalidate(parent);
}

// Unlinks a leaf; its sibling takes the parent's place and the parent is freed.
void Treemap::Impl::Detach(int leaf_node) {
  const int parent = nodes_[leaf_node].parent;
  if (parent < 0) {
    root_ = -1;
    return;
  }
  const Node& p = nodes_[parent];
  const int sibling = p.child[0] == leaf_node ? p.child[1] : p.child[0];
  const int grand = p.parent;
  nodes_[sibling].parent = grand;
  if (grand < 0) {
    root_ = sibling;
  } else {
    nodes_[grand].child[nodes_[grand].child[0] == parent ? 0 : 1] = sibling;
  }
  for (int g = grand; g >= 0; g = nodes_[g].parent) --nodes_[g].leaf_count;
  FreeNode(parent);
}

// A variable lost the user `leaf` (still linked, lists still as before the change): starting from its old
// elimination node, follow the child whose subtree still holds all new_total users (docs/treemap.md §1.6).
int Treemap::Impl::DescendToElimination(int variable, int from, int new_total) const {
  int node = from;
  for (bool moved = true; moved && !nodes_[node].IsLeaf();) {
    moved = false;
    for (int c : nodes_[node].child) {
      const int count = PassedCount(nodes_[c].passed, variable) - (mark_[c] ? 1 : 0);
      if (count == new_total) {
        node = c;
        moved = true;
        break;
      }
    }
  }
  return node;
}

// Reference counts and dirty paths for a leaf whose variable set goes from old_vars to new_vars
// (docs/treemap.md §1.6). Must run while every node's lists are valid.
void Treemap::Impl::ChangeVariables(int leaf_node, const std::vector<int>& old_vars,
                                    const std::vector<int>& new_vars) {
  const std::vector<int> before = Sorted(old_vars), after = Sorted(new_vars);
  std::vector<int> removed, added;
  std::set_difference(before.begin(), before.end(), after.begin(), after.end(), std::back_inserter(removed));
  std::set_difference(after.begin(), after.end(), before.begin(), before.end(), std::back_inserter(added));
  for (int p = leaf_node; p >= 0; p = nodes_[p].parent) mark_[p] = 1;  // the leaf's path
  for (int v : removed) {
    const int old_node = elim_node_[v];
    const int new_total = total_[v] - 1;
    // The old elimination node passes v now (or v vanishes); the new one lies below it, maybe off the
    // leaf's path, and everything between them no longer sees v.
    const int new_node = new_total > 0 ? DescendToElimination(v, old_node, new_total) : -1;
    Invalidate(old_node);
    Invalidate(new_node);
    total_[v] = new_total;
    if (new_total == 0) elim_node_[v] = -1;
  }
  for (int p = leaf_node; p >= 0; p = nodes_[p].parent) mark_[p] = 0;
  for (int v : added) {
    EnsureVariable(v);
    // The new elimination node is the LCA of the old one and the leaf: both paths change.
    if (total_[v] > 0) Invalidate(elim_node_[v]);
    ++total_[v];
  }
  Invalidate(leaf_node);
}

int Treemap::Impl::AddLeaf(TreemapLeaf leaf, bool integrable) {
  CheckLeaf(leaf);
  const WorkClock::time_point t0 = WorkClock::now();
  const int node = NewNode();
  const int id = static_cast<int>(leaf_node_.size());
  leaf_node_.push_back(node);
  nodes_[node].leaf_id = id;
  nodes_[node].integrable = integrable;
  const std::vector<int> variables = leaf.variables;
  nodes_[node].leaf = std::move(leaf);
  Insert(node);
  // With no variables yet the leaf contributes no counts, so every other node's lists are still valid.
  ChangeVariables(node, {}, variables);
  ++leaves_;
  RefreshLists();
  if (options_.insertion == TreemapOptions::Insertion::kOptimal) PlaceNewLeaf(node);
  work_.insert_seconds += SecondsSince(t0);
  if (options_.optimize) Optimize();
  return id;
}

void Treemap::Impl::UpdateLeaf(int id, TreemapLeaf leaf) {
  CheckLeaf(leaf);
  const int node = LeafNode(id);
  if (node < 0) throw std::out_of_range("treemap: no leaf " + std::to_string(id));
  ChangeVariables(node, nodes_[node].leaf.variables, leaf.variables);
  Node& n = nodes_[node];
  n.leaf = std::move(leaf);
  // The caller's rows, kept as given. A compact leaf re-expressed (rotated) in at most one row more than
  // its columns stays compact: its factor, residual row included, holds everything those rows do, so they
  // are freed again once factored.
  n.compact = n.compact && n.leaf.a.rows() <= n.leaf.a.cols() + 1;
  n.released = n.rebuilt = false;
  RefreshLists();
}

void Treemap::Impl::RemoveLeaf(int id) {
  const int node = LeafNode(id);
  if (node < 0) throw std::out_of_range("treemap: no leaf " + std::to_string(id));
  ChangeVariables(node, nodes_[node].leaf.variables, {});
  Detach(node);
  FreeNode(node);
  leaf_node_[id] = -1;
  --leaves_;
  RefreshLists();
}

// Dirty nodes (flag `valid` clear) into *order, with every node after its descendants. The dirty set is
// closed towards the root, so a pre-order walk that only enters dirty children finds all of it. The caller
// owns *order (a member scratch: the optimiser calls this twice per tentative move).
void Treemap::Impl::DirtyPostOrder(bool Node::*valid, int from, std::vector<int>* order) {
  order->clear();
  std::vector<int>& stack = scratch_stack_;
  stack.clear();
  if (from >= 0 && !(nodes_[from].*valid)) stack.push_back(from);
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    order->push_back(n);
    if (nodes_[n].IsLeaf()) continue;
    for (int c : nodes_[n].child) {
      if (!(nodes_[c].*valid)) stack.push_back(c);
    }
  }
  std::reverse(order->begin(), order->end());
}

void Treemap::Impl::RefreshLists() {
  DirtyPostOrder(&Node::lists_valid, scope_ >= 0 ? scope_ : root_, &scratch_order_);
  for (int n : scratch_order_) ComputeLists(n);
}

// docs/treemap.md §1.3: sum the children's (or the leaf's) counts; a variable whose count reaches its total
// is eliminated here, in order of first appearance; the rest is passed up in id order.
void Treemap::Impl::ComputeLists(int node) {
  Node& n = nodes_[node];
  if (saving_) {
    if (saved_count_ == saved_.size()) saved_.emplace_back();
    SavedLists& saved = saved_[saved_count_++];
    saved.node = node;
    std::swap(saved.eliminated, n.eliminated);
    std::swap(saved.passed, n.passed);
    saved.stacked_variables = n.stacked_variables;
    saved.update_cost = n.update_cost;
    saved.worst_cost = n.worst_cost;
  }
  n.eliminated.clear();
  n.passed.clear();
  int stacked = 0;
  if (n.IsLeaf()) {
    for (int v : n.leaf.variables) {
      if (total_[v] == 1) {
        n.eliminated.push_back(v);
        elim_node_[v] = node;
      } else {
        n.passed.emplace_back(v, 1);
      }
    }
    std::sort(n.passed.begin(), n.passed.end());
    stacked = static_cast<int>(n.leaf.variables.size());
  } else {
    // One merge of the children's sorted lists. The first-appearance order is the first child's variables
    // (in its order, which is by id) and then the second's that the first does not pass: eliminated ones
    // from the first go straight into n.eliminated, those only the second passes wait in a scratch list.
    const auto& a = nodes_[n.child[0]].passed;
    const auto& b = nodes_[n.child[1]].passed;
    std::vector<int>& only_b = scratch_eliminated_;
    only_b.clear();
    auto emit = [&](int v, int count, bool from_a) {
      ++stacked;
      if (count < total_[v]) {
        n.passed.emplace_back(v, count);
        return;
      }
      (from_a ? n.eliminated : only_b).push_back(v);
      elim_node_[v] = node;
    };
    size_t i = 0, j = 0;
    while (i < a.size() || j < b.size()) {
      if (j == b.size() || (i < a.size() && a[i].first < b[j].first)) {
        emit(a[i].first, a[i].second, true);
        ++i;
      } else if (i == a.size() || b[j].first < a[i].first) {
        emit(b[j].first, b[j].second, false);
        ++j;
      } else {
        emit(a[i].first, a[i].second + b[j].second, true);
        ++i, ++j;
      }
    }
    n.eliminated.insert(n.eliminated.end(), only_b.begin(), only_b.end());
  }
  n.stacked_variables = stacked;
  n.update_cost = options_.cost(n.stacked_variables);
  n.worst_cost = n.update_cost;
  if (!n.IsLeaf()) {
    n.worst_cost += std::max(nodes_[n.child[0]].worst_cost, nodes_[n.child[1]].worst_cost);
  }
  n.lists_valid = true;
  ++list_updates_;
  bookkeeping_spent_ += options_.cost.Bookkeeping(n.stacked_variables);
  if (recording_) touched_.push_back(node);
  if (!evaluating_) Enqueue(node);
}

TreemapWork Treemap::Impl::work() const {
  TreemapWork w = work_;
  w.modelled_seconds = bookkeeping_spent_;
  w.list_updates = list_updates_;
  w.kl_runs = kl_runs_;
  w.joins = joins_;
  return w;
}

TreemapWork TreemapWork::Since(const TreemapWork& b) const {
  TreemapWork d;
  d.insert_seconds = insert_seconds - b.insert_seconds;
  d.kl_seconds = kl_seconds - b.kl_seconds;
  d.join_seconds = join_seconds - b.join_seconds;
  d.sparsify_seconds = sparsify_seconds - b.sparsify_seconds;
  d.modelled_seconds = modelled_seconds - b.modelled_seconds;
  d.budget_seconds = budget_seconds - b.budget_seconds;
  d.list_updates = list_updates - b.list_updates;
  d.kl_runs = kl_runs - b.kl_runs;
  d.joins = joins - b.joins;
  return d;
}

TreemapStats Treemap::Impl::stats() const {
  TreemapStats s;
  s.leaves = leaves_;
  s.qr_count = qr_count_;
  s.back_substitutions = back_substitutions_;
  s.worst_case_cost = WorstCaseCost();
  s.kl_runs = kl_runs_;
  s.list_updates = list_updates_;
  s.moves = moves_;
  s.joins = joins_;
  s.marginalized = marginalized_;
  s.sparsified = sparsified_;
  s.splits_refused = splits_refused_;
  CountMemory(&s);
  std::vector<std::pair<int, int>> stack;
  if (root_ >= 0) stack.emplace_back(root_, 0);
  while (!stack.empty()) {
    const auto [n, depth] = stack.back();
    stack.pop_back();
    ++s.nodes;
    s.height = std::max(s.height, depth);
    s.largest_node = std::max(s.largest_node, nodes_[n].stacked_variables);
    s.largest_passed = std::max(s.largest_passed, static_cast<int>(nodes_[n].passed.size()));
    if (nodes_[n].IsLeaf()) continue;
    for (int c : nodes_[n].child) stack.emplace_back(c, depth + 1);
  }
  return s;
}

std::vector<int> Treemap::Impl::LeafIds() const {
  std::vector<int> ids;
  for (int id = 0; id < static_cast<int>(leaf_node_.size()); ++id) {
    if (leaf_node_[id] >= 0) ids.push_back(id);
  }
  return ids;
}

// The users of a variable all lie below its elimination node, in the subtrees that pass it up.
std::vector<int> Treemap::Impl::LeavesUsing(int variable) const {
  std::vector<int> ids, stack;
  if (UseCount(variable) > 0) stack.push_back(elim_node_[variable]);
  while (!stack.empty()) {
    const Node& n = nodes_[stack.back()];
    stack.pop_back();
    if (n.IsLeaf()) {
      ids.push_back(n.leaf_id);
      continue;
    }
    for (int c : n.child) {
      if (PassedCount(nodes_[c].passed, variable) > 0) stack.push_back(c);
    }
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

bool Treemap::Impl::HasLeaf(int id) const { return LeafNode(id) >= 0; }

const std::vector<int>& Treemap::Impl::LeafVariables(int id) const {
  const int node = LeafNode(id);
  if (node < 0) throw std::out_of_range("treemap: no leaf " + std::to_string(id));
  return nodes_[node].leaf.variables;  // kept when the rows are released
}

const TreemapLeaf& Treemap::Impl::leaf(int id) const {
  const int node = LeafNode(id);
  if (node < 0) throw std::out_of_range("treemap: no leaf " + std::to_string(id));
  return LeafRows(node);  // released rows are rebuilt into the node, freed again by the next Update()
}

int Treemap::Impl::UseCount(int variable) const {
  return variable >= 0 && variable < static_cast<int>(total_.size()) ? total_[variable] : 0;
}

int Treemap::Impl::LeafNode(int leaf_id) const {
  return leaf_id >= 0 && leaf_id < static_cast<int>(leaf_node_.size()) ? leaf_node_[leaf_id] : -1;
}

int Treemap::Impl::Parent(int node) const { return nodes_.at(node).parent; }

std::pair<int, int> Treemap::Impl::Children(int node) const {
  return {nodes_.at(node).child[0], nodes_.at(node).child[1]};
}

int Treemap::Impl::EliminationNode(int variable) const {
  return UseCount(variable) > 0 ? elim_node_[variable] : -1;
}

int Treemap::Impl::Depth(int node) const {
  int depth = 0;
  for (int p = nodes_.at(node).parent; p >= 0; p = nodes_[p].parent) ++depth;
  return depth;
}

}  // namespace loopbench
