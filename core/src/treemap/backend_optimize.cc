// The treemap backend's HTP optimiser (docs/treemap.md §1.7, §1.8): insertion, Kernighan-Lin runs of
// subtree moves, with the joins weighed among the moves (backend_join_search.cc). Joining and sparsification
// proper live in backend_join.cc.
// Moves are evaluated for real and undone exactly (MoveSubtree, RefreshLists, UndoMove: lists and costs
// only, no floating point), so cached factors stay valid; a KL run that keeps moves invalidates the factors
// of exactly the nodes whose lists it recomputed. The candidate moves and why: docs/treemap.md §1.8.

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

#include "treemap/backend_internal.h"

namespace loopbench {
namespace {

// Improvements below this (modelled seconds) are noise (the original's eps / 2, §1.8).
constexpr double kEpsilon = 0.5e-9;
// How far below lca a KL move looks: subtrees on its worst path, destinations along the greedy descent.
constexpr int kSubtreeDepth = 6;
constexpr int kDestinationDepth = 8;

int SharedCount(const std::vector<std::pair<int, int>>& a, const std::vector<std::pair<int, int>>& b) {
  int shared = 0;
  for (size_t i = 0, j = 0; i < a.size() && j < b.size();) {
    if (a[i].first < b[j].first) {
      ++i;
    } else if (b[j].first < a[i].first) {
      ++j;
    } else {
      ++shared, ++i, ++j;
    }
  }
  return shared;
}

}  // namespace

void Treemap::Impl::SetMarginalizable(int variable) {
  if (variable < 0) throw std::invalid_argument("treemap: negative variable id");
  EnsureVariable(variable);
  marginalizable_[variable] = 1;
}

void Treemap::Impl::SetSettled(int variable) {
  if (variable < 0) throw std::invalid_argument("treemap: negative variable id");
  EnsureVariable(variable);
  if (variable >= static_cast<int>(settled_.size())) settled_.resize(total_.size(), 0);
  settled_[variable] = 1;
}

void Treemap::Impl::SetIntegrable(int leaf_id, bool integrable) {
  const int node = LeafNode(leaf_id);
  if (node < 0) throw std::out_of_range("treemap: no leaf " + std::to_string(leaf_id));
  nodes_[node].integrable = integrable;
  // A leaf leaving the window may now be joined: its parent's next run weighs that (TryJoin).
  if (integrable && nodes_[node].parent >= 0) Enqueue(nodes_[node].parent);
}

double Treemap::Impl::WorstCaseCost(int node) const {
  if (node < 0) node = root_;
  return node < 0 ? 0.0 : nodes_.at(node).worst_cost;
}

void Treemap::Impl::Enqueue(int node) {
  Node& n = nodes_[node];
  if (n.IsLeaf() || n.queued) return;
  n.queued = true;
  queue_.push_back(node);
}

// Clears the bookkeeping flag of `node` and its ancestors up to scope_ (the factors are left alone).
void Treemap::Impl::InvalidateLists(int node) {
  for (int p = node; p >= 0; p = nodes_[p].parent) {
    if (!nodes_[p].lists_valid && p != node) break;
    nodes_[p].lists_valid = false;
    if (p == scope_) break;
  }
}

void Treemap::Impl::Link(int parent, int side, int child) {
  nodes_[child].parent = parent;
  if (parent < 0) {
    root_ = child;
  } else {
    nodes_[parent].child[side] = child;
  }
}

void Treemap::Impl::AddLeafCount(int from, int delta) {
  for (int g = from; g >= 0; g = nodes_[g].parent) nodes_[g].leaf_count += delta;
}

// Takes s out with its parent p (s's sibling takes p's place) and re-inserts p above d: p's children
// become (d, s).
Treemap::Impl::Move Treemap::Impl::MoveSubtree(int s, int d) {
  Move m;
  m.s = s;
  m.p = nodes_[s].parent;
  const Node& p = nodes_[m.p];
  m.side_s = p.child[0] == s ? 0 : 1;
  m.sib = p.child[1 - m.side_s];
  m.grand = p.parent;
  m.side_p = m.grand >= 0 && nodes_[m.grand].child[1] == m.p ? 1 : 0;
  const int count = nodes_[s].leaf_count;
  Link(m.grand, m.side_p, m.sib);
  AddLeafCount(m.grand, -count);
  if (m.grand >= 0) InvalidateLists(m.grand);
  const int dg = nodes_[d].parent;
  const int side_d = dg >= 0 && nodes_[dg].child[1] == d ? 1 : 0;
  Link(dg, side_d, m.p);
  Link(m.p, 0, d);
  Link(m.p, 1, s);
  nodes_[m.p].leaf_count = nodes_[d].leaf_count + count;
  AddLeafCount(dg, count);
  InvalidateLists(m.p);
  return m;
}

void Treemap::Impl::UndoMove(const Move& m) {
  const int p = m.p;
  const int d = nodes_[p].child[0] == m.s ? nodes_[p].child[1] : nodes_[p].child[0];
  const int dg = nodes_[p].parent;
  const int side_p_now = dg >= 0 && nodes_[dg].child[1] == p ? 1 : 0;
  const int count = nodes_[m.s].leaf_count;
  Link(dg, side_p_now, d);
  AddLeafCount(dg, -count);
  if (dg >= 0) InvalidateLists(dg);
  Link(m.grand, m.side_p, p);
  Link(p, m.side_s, m.s);
  Link(p, 1 - m.side_s, m.sib);
  nodes_[p].leaf_count = nodes_[m.sib].leaf_count + count;
  AddLeafCount(m.grand, count);
  InvalidateLists(p);
}

// RefreshLists() for a tentative move, keeping the lists it overwrites for RestoreLists().
void Treemap::Impl::RefreshListsSaving() {
  saved_count_ = 0;
  saving_ = true;
  RefreshLists();
  saving_ = false;
}

// After UndoMove(): the tree is exactly as before the move, so every node the undo dirtied gets back its
// saved lists, which are what recomputing them would give (their children are unchanged or restored).
// Variables eliminated there point at them again; nodes a move leaves alone never change their lists.
// A restore is counted and charged to the budget as the recomputation it replaces, so the optimiser
// takes the same decisions as when it recomputed; only the merging is saved (about half its list work).
void Treemap::Impl::RestoreLists() {
  for (size_t k = 0; k < saved_count_; ++k) {
    SavedLists& saved = saved_[k];
    Node& n = nodes_[saved.node];
    if (n.lists_valid) continue;
    std::swap(saved.eliminated, n.eliminated);
    std::swap(saved.passed, n.passed);
    n.stacked_variables = saved.stacked_variables;
    n.update_cost = saved.update_cost;
    n.worst_cost = saved.worst_cost;
    for (int v : n.eliminated) elim_node_[v] = saved.node;
    n.lists_valid = true;
    ++list_updates_;
    bookkeeping_spent_ += options_.cost.Bookkeeping(n.stacked_variables);
  }
  saved_count_ = 0;
  RefreshLists();  // anything the undo dirtied that the move had not (none, by construction)
}

// The worst-case cost of `lca` if s moved above d (the tree is left as it was); with join_cost, also the
// cost if s were then joined with d (infinite when they cannot be joined).
double Treemap::Impl::TryMove(int s, int d, int lca, double* join_cost) {
  const Move m = MoveSubtree(s, d);
  RefreshListsSaving();
  const double cost = nodes_[lca].worst_cost;
  if (join_cost != nullptr) {
    *join_cost = Joinable(s, d) ? WorstCostWith(m.p, JoinedLeafCost(m.p), lca)
                                : std::numeric_limits<double>::infinity();
  }
  UndoMove(m);
  RestoreLists();
  return cost;
}

// The best move inside lca's subtree (§1.8), and the best join of two leaves among the same candidates
// (join->s < 0 when none); false when there is no candidate at all.
bool Treemap::Impl::BestMove(int lca, int* best_s, int* best_d, double* best_cost, Candidate* join) {
  std::vector<int> subtrees;
  // lca's worst path: descend into the child with the larger worst-case cost.
  for (int n = lca, depth = 0; !nodes_[n].IsLeaf() && depth <= kSubtreeDepth; ++depth) {
    const Node& node = nodes_[n];
    const int worse = nodes_[node.child[0]].worst_cost >= nodes_[node.child[1]].worst_cost ? 0 : 1;
    if (depth >= 1) {
      subtrees.push_back(node.child[worse]);
      subtrees.push_back(node.child[1 - worse]);
    }
    n = node.child[worse];
  }
  bool found = false;
  *best_cost = std::numeric_limits<double>::infinity();
  *join = Candidate{};
  for (int s : subtrees) {
    if (nodes_[s].locked || nodes_[s].passed.empty()) continue;
    // The side of lca that s is on; destinations come from the other side.
    int top = s;
    while (nodes_[top].parent != lca) top = nodes_[top].parent;
    const Node& l = nodes_[lca];
    int depth = 0;
    for (int d = l.child[0] == top ? l.child[1] : l.child[0]; d >= 0 && depth++ < kDestinationDepth;) {
      if (SharedCount(nodes_[d].passed, nodes_[s].passed) == 0) break;
      if (!nodes_[d].locked) {
        double join_cost = 0.0;
        const double cost = TryMove(s, d, lca, &join_cost);
        if (cost < *best_cost) {
          *best_cost = cost, *best_s = s, *best_d = d;
          found = true;
        }
        if (join_cost < join->cost) *join = {s, d, join_cost};
      }
      if (nodes_[d].IsLeaf()) break;
      const Node& dn = nodes_[d];
      const int a = SharedCount(nodes_[dn.child[0]].passed, nodes_[s].passed);
      const int b = SharedCount(nodes_[dn.child[1]].passed, nodes_[s].passed);
      d = dn.child[a >= b ? 0 : 1];
    }
  }
  return found;
}

// §1.7: the leaf was put under a new root; move it above the best node of the old tree.
void Treemap::Impl::PlaceNewLeaf(int leaf) {
  const int parent = nodes_[leaf].parent;
  if (parent < 0 || parent != root_) return;
  const int old_root = nodes_[parent].child[0] == leaf ? nodes_[parent].child[1] : nodes_[parent].child[0];
  evaluating_ = true;
  double best = nodes_[root_].worst_cost;
  int best_d = -1;
  bool join = false;
  for (int d = old_root; d >= 0;) {
    if (SharedCount(nodes_[d].passed, nodes_[leaf].passed) == 0) break;
    if (d != old_root) {
      const Move m = MoveSubtree(leaf, d);
      RefreshListsSaving();
      const double cost = nodes_[root_].worst_cost;
      // A join is priced at the root too; a tie goes to the move, which can still be undone.
      const double join_cost = Joinable(leaf, d) ? WorstCostWith(m.p, JoinedLeafCost(m.p), root_)
                                                 : std::numeric_limits<double>::infinity();
      UndoMove(m);
      RestoreLists();
      if (cost < best - kEpsilon) best = cost, best_d = d, join = false;
      if (join_cost < best - kEpsilon) best = join_cost, best_d = d, join = true;
    }
    if (nodes_[d].IsLeaf()) break;
    const Node& dn = nodes_[d];
    const int a = SharedCount(nodes_[dn.child[0]].passed, nodes_[leaf].passed);
    const int b = SharedCount(nodes_[dn.child[1]].passed, nodes_[leaf].passed);
    d = dn.child[a >= b ? 0 : 1];
  }
  evaluating_ = false;
  if (best_d < 0) return;
  if (join) {
    JoinLeaves(leaf, best_d);
    return;
  }
  const Move m = MoveSubtree(leaf, best_d);
  Invalidate(m.p);
  if (m.grand >= 0) Invalidate(m.grand);
  RefreshLists();
}

// One Kernighan-Lin run (§1.8): greedily apply the best move even when it does not improve, up to
// max_unsuccessful_moves of those; keep the sequence as soon as lca's worst-case cost drops, else undo it.
bool Treemap::Impl::KlRun(int lca) {
  ++kl_runs_;
  const double start = nodes_[lca].worst_cost;
  scope_ = lca;
  std::vector<Move> kept;
  std::vector<int> touched;
  bool improved = false;
  Candidate join;  // taken only if it improves on the start, since it cannot be undone
  evaluating_ = true;
  for (int unsuccessful = 0;;) {
    int s = -1, d = -1;
    double cost = 0.0;
    if (!BestMove(lca, &s, &d, &cost, &join)) break;
    if (join.s >= 0 && join.cost < start - kEpsilon && join.cost <= cost) {
      improved = true;
      break;
    }
    join = Candidate{};
    recording_ = true;
    touched_.clear();
    kept.push_back(MoveSubtree(s, d));
    RefreshLists();
    recording_ = false;
    touched.insert(touched.end(), touched_.begin(), touched_.end());
    nodes_[s].locked = true;
    if (nodes_[lca].worst_cost < start - kEpsilon) {
      improved = true;
      break;
    }
    if (++unsuccessful > options_.max_unsuccessful_moves) break;
  }
  for (const Move& m : kept) nodes_[m.s].locked = false;
  if (!improved) {
    for (auto it = kept.rbegin(); it != kept.rend(); ++it) UndoMove(*it);
    RefreshLists();
    evaluating_ = false;
    scope_ = -1;
    return false;
  }
  evaluating_ = false;
  scope_ = -1;
  for (int n : touched) Invalidate(n);
  RefreshLists();
  moves_ += static_cast<std::int64_t>(kept.size());
  if (join.s >= 0) JoinLeaves(join.s, join.d);
  return true;
}

void Treemap::Impl::Optimize() {
  const double start = bookkeeping_spent_;
  const double budget = options_.budget_factor * WorstCaseCost();
  work_.budget_seconds += budget;
  std::vector<int> finished;
  while (!queue_.empty() && bookkeeping_spent_ - start < budget) {
    const int n = queue_.front();
    queue_.pop_front();
    if (!nodes_[n].queued) continue;  // freed, or reused and queued again
    nodes_[n].queued = false;
    WorkClock::time_point t = WorkClock::now();
    const bool moved = KlRun(n);
    work_.kl_seconds += SecondsSince(t);
    if (moved) {
      Enqueue(n);
      continue;
    }
    t = WorkClock::now();
    const bool joined = TryJoin(n);
    work_.join_seconds += SecondsSince(t);
    if (!joined) {
      for (int v : nodes_[n].eliminated) finished.push_back(v);
    }
  }
  if (options_.sparsification && !finished.empty()) {
    const WorkClock::time_point t = WorkClock::now();
    options_.sparsification(*owner_, finished);
    work_.sparsify_seconds += SecondsSince(t);
  }
}

}  // namespace loopbench
