#include "loopbench/sgd/prefix_tree.h"

#include <cstddef>
#include <stdexcept>
#include <utility>

namespace loopbench {

void WeightedPrefixTree::Reset(const std::vector<Vec>& base, const std::vector<Vec>& weight) {
  own_base_ = base;
  Reset(&own_base_, std::vector<Vec>(weight));
}

void WeightedPrefixTree::Reset(const std::vector<Vec>* base, std::vector<Vec>&& weight) {
  const size_t n = base->size();
  if (weight.size() < n) throw std::invalid_argument("WeightedPrefixTree: fewer weights than poses");
  base_ = base;
  weight_prefix_ = std::move(weight);
  if (n > 0) weight_prefix_[0] = Vec{};
  for (size_t k = 1; k < n; ++k) {
    for (int j = 0; j < kDims; ++j) weight_prefix_[k][j] = weight_prefix_[k - 1][j] + weight_prefix_[k][j];
  }
  tree_.assign(n + 1, Node{});
}

std::vector<WeightedPrefixTree::Vec> WeightedPrefixTree::ReleaseWeights() {
  base_ = nullptr;
  tree_.clear();
  return std::move(weight_prefix_);
}

void WeightedPrefixTree::Flatten(std::vector<Vec>* poses) const {
  const int n = size();
  poses->resize(n);
  for (int i = 0; i < n; ++i) (*poses)[i] = Pose(i);
}

std::size_t WeightedPrefixTree::Bytes() const {
  return (own_base_.capacity() + weight_prefix_.capacity()) * sizeof(Vec) + tree_.capacity() * sizeof(Node);
}

}  // namespace loopbench
