#pragma once

// The O(log N) structure behind Olson's SGD (Olson, Leonard & Teller, ICRA 2006, Sec. IV-D; our own
// derivation, docs/sgd.md §1.8). Poses p_0..p_{N-1} are prefix sums of world-frame increments
// d_k = p_k - p_{k-1}; a constraint between a < b adds c * w_k to every increment k in (a, b], with weights
// w_k = 1 / M_k fixed for the iteration. The pose prefix sum is P(i) = B(i) + A(i) * Wp(i) + C(i) with
// Wp(i) = sum_{k <= i} w_k and A, C point-queried range adds in one Fenwick tree shared by all three
// dimensions. Both the update and the query of one pose are O(log N); the tree holds 72 bytes a pose
// (Wp, A and C) besides the poses it reads.

#include <array>
#include <cstddef>
#include <vector>

namespace loopbench {

class WeightedPrefixTree {
 public:
  static constexpr int kDims = 3;
  using Vec = std::array<double, kDims>;

  // base[i]: pose i at the start of the iteration; weight[k] (k >= 1): the weight of increment k per
  // dimension (weight[0] is unused). Both of size N. Copies both.
  void Reset(const std::vector<Vec>& base, const std::vector<Vec>& weight);
  // The same without the copies: `base` is read where it is (it must stay unchanged until Flatten), and the
  // buffer `weight` (size >= N) becomes the tree's prefix sums Wp.
  void Reset(const std::vector<Vec>* base, std::vector<Vec>&& weight);
  // Hands the weight buffer back for reuse (the tree is empty until the next Reset).
  std::vector<Vec> ReleaseWeights();

  int size() const { return base_ ? static_cast<int>(base_->size()) : 0; }

  // Current pose i (component-wise prefix sum).
  Vec Pose(int i) const;

  // Sum of the weights of increments a+1..b.
  Vec WeightSum(int a, int b) const;

  // Adds c[j] * weight[k][j] to increment k for every k in [a+1, b], for each dimension j (0 <= a < b < N).
  void AddWeighted(int a, int b, const Vec& c);

  // All poses: Pose(i) for every i, O(N log N), so exactly what the queries return. `poses` may be the
  // base given to Reset (each pose is read before it is written).
  void Flatten(std::vector<Vec>* poses) const;

  // Heap bytes held (capacities).
  std::size_t Bytes() const;

 private:
  struct Node {
    Vec a{}, c{};
  };
  void PointAdd(int index, const Vec& da, const Vec& dc);

  const std::vector<Vec>* base_ = nullptr;
  std::vector<Vec> own_base_;       // the copying Reset's base
  std::vector<Vec> weight_prefix_;  // Wp(i)
  std::vector<Node> tree_;          // 1-based Fenwick over indices 1..N
};

// ---------------------------------------------------------------------------------------------------------
// Inline: these run once or twice per constraint per iteration.

inline void WeightedPrefixTree::PointAdd(int index, const Vec& da, const Vec& dc) {
  const int n = static_cast<int>(tree_.size()) - 1;
  for (int i = index; i <= n; i += i & -i) {
    Node& node = tree_[i];
    for (int j = 0; j < kDims; ++j) node.a[j] += da[j], node.c[j] += dc[j];
  }
}

inline WeightedPrefixTree::Vec WeightedPrefixTree::Pose(int i) const {
  Vec a{}, c{};
  for (int k = i; k > 0; k -= k & -k) {  // pose i is index i (pose 0 never moves)
    const Node& node = tree_[k];
    for (int j = 0; j < kDims; ++j) a[j] += node.a[j], c[j] += node.c[j];
  }
  Vec p;
  for (int j = 0; j < kDims; ++j) p[j] = (*base_)[i][j] + a[j] * weight_prefix_[i][j] + c[j];
  return p;
}

inline WeightedPrefixTree::Vec WeightedPrefixTree::WeightSum(int a, int b) const {
  Vec s;
  for (int j = 0; j < kDims; ++j) s[j] = weight_prefix_[b][j] - weight_prefix_[a][j];
  return s;
}

inline void WeightedPrefixTree::AddWeighted(int a, int b, const Vec& c) {
  Vec da_l, dc_l, da_r, dc_r;
  for (int j = 0; j < kDims; ++j) {
    da_l[j] = c[j];
    dc_l[j] = -c[j] * weight_prefix_[a][j];
    da_r[j] = -c[j];
    dc_r[j] = c[j] * weight_prefix_[b][j];
  }
  PointAdd(a + 1, da_l, dc_l);
  if (b + 1 < size()) PointAdd(b + 1, da_r, dc_r);
}

}  // namespace loopbench
