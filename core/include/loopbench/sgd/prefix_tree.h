#pragma once

// The O(log N) structure behind Olson's SGD (Olson, Leonard & Teller, ICRA 2006, Sec. IV-D; our own
// derivation, docs/sgd.md §1.8). Poses p_0..p_{N-1} are prefix sums of world-frame increments
// d_k = p_k - p_{k-1}; a constraint between a < b adds c * w_k to every increment k in (a, b], with weights
// w_k = 1 / M_k fixed for the iteration. The pose prefix sum is P(i) = B(i) + A(i) * Wp(i) + C(i) with
// Wp(i) = sum_{k <= i} w_k and A, C point-queried range adds in one Fenwick tree shared by all three
// dimensions. Both the update and the query of one pose are O(log N).

#include <array>
#include <vector>

namespace loopbench {

class WeightedPrefixTree {
 public:
  static constexpr int kDims = 3;
  using Vec = std::array<double, kDims>;

  // base[i]: pose i at the start of the iteration; weight[k] (k >= 1): the weight of increment k per
  // dimension (weight[0] is unused). Both of size N.
  void Reset(const std::vector<Vec>& base, const std::vector<Vec>& weight);

  int size() const { return static_cast<int>(base_.size()); }

  // Current pose i (component-wise prefix sum).
  Vec Pose(int i) const;

  // Sum of the weights of increments a+1..b.
  Vec WeightSum(int a, int b) const;

  // Adds c[j] * weight[k][j] to increment k for every k in [a+1, b], for each dimension j (0 <= a < b < N).
  void AddWeighted(int a, int b, const Vec& c);

  // All poses, in O(N).
  void Flatten(std::vector<Vec>* poses) const;

 private:
  struct Node {
    Vec a{}, c{};
  };
  void PointAdd(int index, const Vec& da, const Vec& dc);

  std::vector<Vec> base_;
  std::vector<Vec> weight_prefix_;  // Wp(i)
  std::vector<Node> tree_;          // 1-based Fenwick over indices 1..N
  std::vector<Node> delta_;         // the same point adds, kept raw for Flatten
};

// ---------------------------------------------------------------------------------------------------------
// Inline: these run once or twice per constraint per iteration.

inline void WeightedPrefixTree::PointAdd(int index, const Vec& da, const Vec& dc) {
  Node& raw = delta_[index];
  for (int j = 0; j < kDims; ++j) raw.a[j] += da[j], raw.c[j] += dc[j];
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
  for (int j = 0; j < kDims; ++j) p[j] = base_[i][j] + a[j] * weight_prefix_[i][j] + c[j];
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
