// The structural half of the treemap backend: the HTP optimiser (treemap.md §1.8), joining with
// permanent marginalisation (§1.9) and sparsification (§1.10).

#include <stdexcept>
#include <string>

#include "loopbench/treemap/backend.h"

namespace loopbench {

void Treemap::SetMarginalizable(int variable) {
  if (variable < 0) throw std::invalid_argument("treemap: negative variable id");
  EnsureVariable(variable);
  marginalizable_[variable] = 1;
}

void Treemap::SetIntegrable(int leaf_id, bool integrable) {
  const int node = LeafNode(leaf_id);
  if (node < 0) throw std::out_of_range("treemap: no leaf " + std::to_string(leaf_id));
  nodes_[node].integrable = integrable;
}

int Treemap::JoinSubtree(int /*node*/) { throw std::logic_error("treemap: JoinSubtree not implemented yet"); }

void Treemap::SparsifyOut(const std::vector<int>& /*variables*/) {
  throw std::logic_error("treemap: SparsifyOut not implemented yet");
}

void Treemap::Optimize() {}

double Treemap::WorstCaseCost(int node) const {
  if (node < 0) node = root_;
  return node < 0 ? 0.0 : nodes_.at(node).worst_cost;
}

}  // namespace loopbench
