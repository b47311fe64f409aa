// The treemap's bytes by part (TreemapStats, docs/treemap.md §1.13): leaf rows, conditionals, marginals and
// bookkeeping, counted from the element sizes of what the tree holds; spare capacity is reported apart.

#include "treemap/backend_internal.h"

namespace loopbench {
namespace {

template <typename T>
std::size_t Bytes(const std::vector<T>& v) {
  return sizeof(T) * v.size();
}

template <typename T>
std::size_t Spare(const std::vector<T>& v) {
  return sizeof(T) * (v.capacity() - v.size());
}

template <typename T>
std::size_t Capacity(const std::vector<T>& v) {
  return sizeof(T) * v.capacity();
}

}  // namespace

void Treemap::Impl::CountMemory(TreemapStats* s) const {
  std::size_t leaf = 0, conditional = 0, marginal = 0, spare = 0;
  // Every node record, live or free (a free one holds nothing beyond its record).
  std::size_t bookkeeping = sizeof(Treemap) + sizeof(Impl) + sizeof(Node) * nodes_.size();
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const Node& n = nodes_[i];
    // A released leaf (§1.13) holds only its variable list: a and b are empty, its rows are the factor's.
    leaf += sizeof(double) * static_cast<std::size_t>(n.leaf.a.size() + n.leaf.b.size()) +
            Bytes(n.leaf.variables);
    conditional += Bytes(n.conditional.values);
    marginal += Bytes(n.marginal.values);
    bookkeeping += Bytes(n.eliminated) + Bytes(n.passed);
    spare += Spare(n.leaf.variables) + Spare(n.eliminated) + Spare(n.passed);
  }
  // Per variable, per leaf id, per free node.
  bookkeeping +=
      Bytes(total_) + Bytes(elim_node_) + Bytes(marginalizable_) + Bytes(settled_) + Bytes(leaf_node_) +
      Bytes(free_nodes_);
  spare += sizeof(Node) * (nodes_.capacity() - nodes_.size()) + Spare(total_) + Spare(elim_node_) +
           Spare(marginalizable_) + Spare(leaf_node_) + Spare(free_nodes_);
  // Scratch, as allocated: the passes' and the optimiser's (its queue, saved lists, touched nodes).
  bookkeeping += Capacity(mark_) + sizeof(int) * queue_.size() + Capacity(touched_) +
                 sizeof(double) * static_cast<std::size_t>(scratch_.size()) + Capacity(scratch_eliminated_) +
                 Capacity(scratch_columns_) + Capacity(scratch_child_column_) +
                 Capacity(scratch_eliminated_columns_) + Capacity(scratch_order_) + Capacity(scratch_stack_) +
                 Capacity(scratch_widened_) + Capacity(saved_) + Capacity(rebuilt_) +
                 Capacity(scratch_undo_) + Capacity(scratch_values_);
  for (const SavedLists& saved : saved_) bookkeeping += Capacity(saved.eliminated) + Capacity(saved.passed);
  s->leaf_bytes = leaf;
  s->conditional_bytes = conditional;
  s->marginal_bytes = marginal;
  s->bookkeeping_bytes = bookkeeping;
  s->memory_bytes = leaf + conditional + marginal + bookkeeping;
  s->spare_capacity_bytes = spare;
}

}  // namespace loopbench
