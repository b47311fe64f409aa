// The joins the optimiser weighs by itself (docs/treemap.md §1.9): a leaf joined with a neighbouring leaf,
// its sibling or a leaf elsewhere that shares a variable with it (moved beside it first). A join is priced
// by the cost model like a move and taken only when it lowers the worst-case cost, since it cannot be undone.

#include <algorithm>
#include <iterator>

#include "treemap/backend_internal.h"

namespace loopbench {
namespace {

// Improvements below this (modelled seconds) are noise, as for moves.
constexpr double kEpsilon = 0.5e-9;

}  // namespace

// Two integrable leaves that share a variable, one of them holding a marginalisable one: a join that can
// never drop anything would only cost the leaves their relinearisation. With settled variables, also two
// leaves of which one holds every variable of the other (Absorbs).
bool Treemap::Impl::Joinable(int a, int b) const {
  if (!options_.join || a == b) return false;
  const Node& x = nodes_[a];
  const Node& y = nodes_[b];
  if (!x.IsLeaf() || !y.IsLeaf() || !x.integrable || !y.integrable) return false;
  auto holds_marginalizable = [&](const Node& n) {
    return std::any_of(n.leaf.variables.begin(), n.leaf.variables.end(),
                       [&](int v) { return marginalizable_[v] != 0; });
  };
  if (!holds_marginalizable(x) && !holds_marginalizable(y) && !Absorbs(a, b)) return false;
  bool shared = false;
  for (const auto& [v, count] : x.passed) {
    if (PassedCount(y.passed, v) > 0) {
      shared = true;
      break;
    }
  }
  return shared && (settled_.empty() || KeepsSettledCouplings(a, b));
}

// A leaf's variables a join keeps (those not marginalisable: landmarks), sorted.
std::vector<int> Treemap::Impl::KeptVariables(int leaf_node) const {
  std::vector<int> kept;
  for (int v : nodes_[leaf_node].leaf.variables) {
    if (!marginalizable_[v]) kept.push_back(v);
  }
  std::sort(kept.begin(), kept.end());
  return kept;
}

// Whether one of two leaves keeps every variable the other keeps, once the tree has settled variables: their
// join is no larger than the larger leaf, and no node's lists grow. Revisits that keep only what one old
// leaf holds make such leaves, one a lap over the same landmarks, and a join that drops nothing is
// otherwise never weighed (docs/treemap.md §1.9).
bool Treemap::Impl::Absorbs(int a, int b) const {
  if (settled_.empty()) return false;
  std::vector<int> small = KeptVariables(a), large = KeptVariables(b);
  if (small.size() > large.size()) std::swap(small, large);
  return !small.empty() && std::includes(large.begin(), large.end(), small.begin(), small.end());
}

// The integrable leaves that keep every one of `variables` (sorted, not empty), in increasing leaf id order.
std::vector<int> Treemap::Impl::Holders(const std::vector<int>& variables) const {
  const int rarest = *std::min_element(variables.begin(), variables.end(),
                                       [&](int u, int v) { return total_[u] < total_[v]; });
  std::vector<int> holders;
  for (int id : LeavesUsing(rarest)) {
    const int node = leaf_node_[id];
    if (!nodes_[node].integrable) continue;
    const std::vector<int> held = KeptVariables(node);
    if (std::includes(held.begin(), held.end(), variables.begin(), variables.end())) holders.push_back(node);
  }
  return holders;
}

// The leaves s may join that keep every variable s keeps, wherever they hang (with settled variables only;
// JoinPartners).
void Treemap::Impl::AddHolders(int s, std::vector<int>* partners) const {
  if (settled_.empty()) return;
  const std::vector<int> kept = KeptVariables(s);
  if (kept.empty()) return;
  for (int d : Holders(kept)) {
    if (d == s || std::find(partners->begin(), partners->end(), d) != partners->end()) continue;
    if (Joinable(s, d)) partners->push_back(d);
  }
}

// Whether an integrable leaf other than a and b holds every one of `variables` (sorted, not empty).
bool Treemap::Impl::HeldByAnotherLeaf(const std::vector<int>& variables, int a, int b) const {
  for (int node : Holders(variables)) {
    if (node != a && node != b) return true;
  }
  return false;
}

// The settled-variable rule (SetSettled): joining leaves a and b must not put a settled variable of the
// smaller one into the larger, where another integrable leaf also uses it, unless one leaf's kept variables
// hold the other's or a third leaf holds them all. So revisits keep the couplings the map already has
// instead of merging leaves into ever larger ones (docs/treemap.md §1.9).
bool Treemap::Impl::KeepsSettledCouplings(int a, int b) const {
  std::vector<int> small = KeptVariables(a), large = KeptVariables(b);
  if (small.size() > large.size()) std::swap(small, large);
  if (std::includes(large.begin(), large.end(), small.begin(), small.end())) return true;
  std::vector<int> joined;
  std::set_union(small.begin(), small.end(), large.begin(), large.end(), std::back_inserter(joined));
  if (HeldByAnotherLeaf(joined, a, b)) return true;
  for (int v : small) {
    if (v >= static_cast<int>(settled_.size()) || !settled_[v]) continue;
    if (std::binary_search(large.begin(), large.end(), v)) continue;
    for (int id : LeavesUsing(v)) {
      const int node = leaf_node_[id];
      if (node != a && node != b && nodes_[node].integrable) return false;
    }
  }
  return true;
}

// A node over two leaves, priced as the one leaf joining them would be: its stacked variables, plus what
// each leaf eliminates itself, less the marginalisable variables the join drops (those eliminated at the
// node or privately in a leaf). The joined leaf passes up exactly what the node passes, so nothing above
// it changes. Leaving out the leaves' private variables let joined leaves snowball past 100 variables.
int Treemap::Impl::JoinedVariables(int node) const {
  const Node& n = nodes_[node];
  int joined = n.stacked_variables;
  for (int c : n.child) {
    for (int v : nodes_[c].eliminated) joined += marginalizable_[v] ? 0 : 1;
  }
  for (int v : n.eliminated) joined -= marginalizable_[v];
  return joined;
}

double Treemap::Impl::JoinedLeafCost(int node) const {
  return options_.join_factor * options_.cost(JoinedVariables(node));
}

// The worst-case cost of `top` (an ancestor of `node`, or node itself) if node's were `worst`.
double Treemap::Impl::WorstCostWith(int node, double worst, int top) const {
  for (int q = node; q != top;) {
    const int parent = nodes_[q].parent;
    const Node& p = nodes_[parent];
    const int other = p.child[0] == q ? p.child[1] : p.child[0];
    worst = p.update_cost + std::max(worst, nodes_[other].worst_cost);
    q = parent;
  }
  return worst;
}

// The leaves, outside the subtree that holds leaf s below their common ancestor, that share a passed
// variable with s: for each variable, one leaf reached from its elimination node through children that
// pass it. Those are the leaves holding s's landmarks and its odometry neighbours. With settled variables,
// also every leaf that keeps all s keeps (AddHolders).
std::vector<int> Treemap::Impl::JoinPartners(int s) const {
  std::vector<int> partners;
  for (const auto& entry : nodes_[s].passed) {
    const int v = entry.first;
    const int e = elim_node_[v];
    if (e < 0 || nodes_[e].IsLeaf()) continue;
    int below = s;  // e's child on s's side
    while (below >= 0 && nodes_[below].parent != e) below = nodes_[below].parent;
    if (below < 0) continue;
    int d = nodes_[e].child[0] == below ? nodes_[e].child[1] : nodes_[e].child[0];
    while (!nodes_[d].IsLeaf()) {
      const Node& n = nodes_[d];
      const int a = PassedCount(nodes_[n.child[0]].passed, v);
      d = a > 0 ? n.child[0] : n.child[1];
    }
    if (Joinable(s, d) && std::find(partners.begin(), partners.end(), d) == partners.end()) {
      partners.push_back(d);
    }
  }
  AddHolders(s, &partners);
  return partners;
}

// How much joining leaf s with leaf d would lower the worst-case cost at their common ancestor's place
// (the tree is left as it was). s is moved beside d first unless they are siblings.
double Treemap::Impl::JoinGain(int s, int d) {
  const int sp = nodes_[s].parent;
  if (sp == nodes_[d].parent) return nodes_[sp].worst_cost - JoinedLeafCost(sp);
  for (int q = s; q >= 0; q = nodes_[q].parent) mark_[q] = 1;
  int e = d;
  while (!mark_[e]) e = nodes_[e].parent;
  for (int q = s; q >= 0; q = nodes_[q].parent) mark_[q] = 0;
  // When s hangs directly below e, the move reuses e as the new parent: e's place goes to s's sibling.
  const double before = nodes_[e].worst_cost;
  const int saved_scope = scope_;
  scope_ = sp == e ? nodes_[e].parent : e;
  evaluating_ = true;
  const Move m = MoveSubtree(s, d);
  RefreshListsSaving();
  const int top = sp == e ? m.sib : e;
  const double after = WorstCostWith(m.p, JoinedLeafCost(m.p), top);
  UndoMove(m);
  RestoreLists();
  evaluating_ = false;
  scope_ = saved_scope;
  return before - after;
}

// Moves leaf s beside leaf d (unless they are siblings) and joins the two.
void Treemap::Impl::JoinLeaves(int s, int d) {
  int parent = nodes_[s].parent;
  if (parent != nodes_[d].parent) {
    const Move m = MoveSubtree(s, d);
    Invalidate(m.p);
    if (m.grand >= 0) Invalidate(m.grand);
    RefreshLists();
    parent = m.p;
  }
  bookkeeping_spent_ += options_.cost(JoinedVariables(parent));  // the QR of the join
  JoinSubtree(parent);
}

// Joins one integrable leaf below `node` with the partner that lowers the worst-case cost most, if any.
bool Treemap::Impl::TryJoin(int node) {
  const Node& n = nodes_[node];
  if (!options_.join || n.IsLeaf()) return false;
  int best_s = -1, best_d = -1;
  double best_gain = kEpsilon;
  for (int s : {n.child[0], n.child[1]}) {
    if (!nodes_[s].IsLeaf() || !nodes_[s].integrable) continue;
    std::vector<int> partners = JoinPartners(s);
    const int sibling = n.child[0] == s ? n.child[1] : n.child[0];
    if (Joinable(s, sibling) && std::find(partners.begin(), partners.end(), sibling) == partners.end()) {
      partners.push_back(sibling);
    }
    for (int d : partners) {
      const double gain = JoinGain(s, d);
      if (gain > best_gain) best_gain = gain, best_s = s, best_d = d;
    }
  }
  if (best_s < 0) return false;
  JoinLeaves(best_s, best_d);
  return true;
}

}  // namespace loopbench
