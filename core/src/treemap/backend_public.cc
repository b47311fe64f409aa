// Treemap's public interface: each call forwards to Treemap::Impl (backend_internal.h), which holds the tree.

#include <utility>

#include "treemap/backend_internal.h"

namespace loopbench {

Treemap::Treemap(const TreemapOptions& options) : impl_(std::make_unique<Impl>(options, this)) {}
Treemap::~Treemap() = default;
Treemap::Treemap(const Treemap& other) : impl_(std::make_unique<Impl>(*other.impl_)) {
  impl_->set_owner(this);
}
// Member-wise into the existing Impl (as the implicit assignment of the old inline members did): the
// vectors keep their capacity, so a tree reset from a copy allocates no more than before.
Treemap& Treemap::operator=(const Treemap& other) {
  if (this == &other) return *this;
  if (impl_) {
    *impl_ = *other.impl_;
  } else {
    impl_ = std::make_unique<Impl>(*other.impl_);
  }
  impl_->set_owner(this);
  return *this;
}
Treemap::Treemap(Treemap&& other) noexcept : impl_(std::move(other.impl_)) {
  if (impl_) impl_->set_owner(this);
}
Treemap& Treemap::operator=(Treemap&& other) noexcept {
  impl_ = std::move(other.impl_);
  if (impl_) impl_->set_owner(this);
  return *this;
}

int Treemap::AddLeaf(TreemapLeaf leaf, bool integrable) {
  return impl_->AddLeaf(std::move(leaf), integrable);
}
void Treemap::UpdateLeaf(int id, TreemapLeaf leaf) { impl_->UpdateLeaf(id, std::move(leaf)); }
void Treemap::RemoveLeaf(int id) { impl_->RemoveLeaf(id); }
void Treemap::Reserve(int variables, int leaves) { impl_->Reserve(variables, leaves); }
void Treemap::SetMarginalizable(int variable) { impl_->SetMarginalizable(variable); }
void Treemap::SetSettled(int variable) { impl_->SetSettled(variable); }
void Treemap::SetIntegrable(int leaf_id, bool integrable) { impl_->SetIntegrable(leaf_id, integrable); }
int Treemap::JoinSubtree(int node) { return impl_->JoinSubtree(node); }
bool Treemap::SparsifyOut(const std::vector<int>& variables) { return impl_->SparsifyOut(variables); }
void Treemap::Optimize() { impl_->Optimize(); }
void Treemap::Update() { impl_->Update(); }
Eigen::VectorXd Treemap::Estimate() { return impl_->Estimate(); }
int Treemap::EstimateInto(std::span<double> x) { return impl_->EstimateInto(x); }
int Treemap::EstimateInto(const std::vector<int>& variables, std::span<double> x) {
  return impl_->EstimateInto(variables, x);
}
std::vector<double> Treemap::Estimate(const std::vector<int>& variables) {
  return impl_->Estimate(variables);
}
double Treemap::MinimumCost() { return impl_->MinimumCost(); }

TreemapStats Treemap::stats() const { return impl_->stats(); }
TreemapWork Treemap::work() const { return impl_->work(); }
int Treemap::leaf_count() const { return impl_->leaf_count(); }
int Treemap::leaf_id_bound() const { return impl_->leaf_id_bound(); }
bool Treemap::HasLeaf(int id) const { return impl_->HasLeaf(id); }
const TreemapLeaf& Treemap::leaf(int id) const { return impl_->leaf(id); }
const std::vector<int>& Treemap::LeafVariables(int id) const { return impl_->LeafVariables(id); }
int Treemap::UseCount(int variable) const { return impl_->UseCount(variable); }
int Treemap::root() const { return impl_->root(); }
int Treemap::LeafNode(int leaf_id) const { return impl_->LeafNode(leaf_id); }
int Treemap::Parent(int node) const { return impl_->Parent(node); }
std::pair<int, int> Treemap::Children(int node) const { return impl_->Children(node); }
int Treemap::EliminationNode(int variable) const { return impl_->EliminationNode(variable); }
int Treemap::Depth(int node) const { return impl_->Depth(node); }
std::vector<int> Treemap::LeafIds() const { return impl_->LeafIds(); }
std::vector<int> Treemap::LeavesUsing(int variable) const { return impl_->LeavesUsing(variable); }
double Treemap::WorstCaseCost(int node) const { return impl_->WorstCaseCost(node); }

}  // namespace loopbench
