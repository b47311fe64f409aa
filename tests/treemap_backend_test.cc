#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <ostream>
#include <random>
#include <set>
#include <stdexcept>
#include <vector>

#include "loopbench/testing/dense_reference.h"
#include "loopbench/treemap/backend.h"

namespace loopbench {
namespace {

using Insertion = TreemapOptions::Insertion;

TreemapLeaf Scalar(int variable, double weight, double value) {
  TreemapLeaf leaf;
  leaf.variables = {variable};
  leaf.a = Eigen::MatrixXd::Constant(1, 1, weight);
  leaf.b = Eigen::VectorXd::Constant(1, weight * value);
  return leaf;
}

// Random linear problems: a weak prior leaf per variable (never removed, so every variable stays
// determined) plus measurement leaves over 1-4 variables near a random centre (some locality, as in SLAM).
class RandomProblem {
 public:
  RandomProblem(int variables, std::uint64_t seed) : n_(variables), rng_(seed) {}

  TreemapLeaf Prior(int variable) { return Scalar(variable, 0.3, normal_(rng_)); }

  TreemapLeaf Measurement() {
    const int count = 1 + static_cast<int>(rng_() % 4);
    const int centre = static_cast<int>(rng_() % n_);
    std::set<int> variables;
    while (static_cast<int>(variables.size()) < count) {
      variables.insert((centre + static_cast<int>(rng_() % 9) - 4 + n_) % n_);
    }
    return WithValues(std::vector<int>(variables.begin(), variables.end()));
  }

  TreemapLeaf WithValues(std::vector<int> variables) {
    std::shuffle(variables.begin(), variables.end(), rng_);
    const int rows = 1 + static_cast<int>(rng_() % 5);
    TreemapLeaf leaf;
    leaf.variables = std::move(variables);
    leaf.a.resize(rows, static_cast<Eigen::Index>(leaf.variables.size()));
    leaf.b.resize(rows);
    for (int i = 0; i < rows; ++i) {
      for (Eigen::Index j = 0; j < leaf.a.cols(); ++j) leaf.a(i, j) = normal_(rng_);
      leaf.b[i] = 3.0 * normal_(rng_);
    }
    return leaf;
  }

  std::mt19937_64& rng() { return rng_; }

 private:
  int n_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_;
};

std::vector<int> PathToRoot(const Treemap& t, int node) {
  std::vector<int> path;
  for (int p = node; p >= 0; p = t.Parent(p)) path.push_back(p);
  return path;
}

// Brute-force lowest common ancestor of the leaves using `variable`.
int BruteForceEliminationNode(const Treemap& t, const std::map<int, TreemapLeaf>& model, int variable) {
  std::vector<int> common;
  bool first = true;
  for (const auto& [id, leaf] : model) {
    if (std::find(leaf.variables.begin(), leaf.variables.end(), variable) == leaf.variables.end()) continue;
    const std::vector<int> path = PathToRoot(t, t.LeafNode(id));
    if (first) {
      common = path;
      first = false;
    } else {
      std::erase_if(common, [&](int n) { return std::find(path.begin(), path.end(), n) == path.end(); });
    }
  }
  return common.empty() ? -1 : common.front();  // paths run leaf -> root: the first common node is lowest
}

void ExpectMatchesReference(Treemap* t, const std::map<int, TreemapLeaf>& model, std::mt19937_64* rng) {
  std::vector<TreemapLeaf> leaves;
  std::map<int, int> uses;
  for (const auto& [id, leaf] : model) {
    leaves.push_back(leaf);
    for (int v : leaf.variables) ++uses[v];
  }
  const DenseSolution dense = SolveDense(leaves);
  const Eigen::VectorXd x = t->Estimate();
  ASSERT_GE(x.size(), dense.estimate.size());
  for (Eigen::Index v = 0; v < x.size(); ++v) {
    if (uses.count(static_cast<int>(v))) {
      ASSERT_NEAR(x[v], dense.estimate[v], 1e-9 * (1.0 + std::abs(dense.estimate[v]))) << "variable " << v;
    } else {
      EXPECT_TRUE(std::isnan(x[v])) << "unused variable " << v;
    }
  }
  EXPECT_NEAR(t->MinimumCost(), dense.minimum_cost, 1e-9 * (1.0 + dense.minimum_cost));

  // In place, over an array holding other values: the used variables get the estimate, the rest stay.
  std::vector<double> in_place(static_cast<size_t>(x.size()) + 2, -7.0);
  EXPECT_EQ(t->EstimateInto(in_place), static_cast<int>(uses.size()));
  for (size_t v = 0; v < in_place.size(); ++v) {
    if (uses.count(static_cast<int>(v))) {
      ASSERT_NEAR(in_place[v], dense.estimate[v], 1e-9 * (1.0 + std::abs(dense.estimate[v]))) << v;
    } else {
      ASSERT_EQ(in_place[v], -7.0) << "unused variable " << v;
    }
  }
  if (x.size() > 0) {
    std::vector<double> too_small(static_cast<size_t>(x.size()) - 1);
    EXPECT_THROW(t->EstimateInto(too_small), std::invalid_argument);
  }

  // Restricted estimate of a few random variables.
  std::vector<int> used;
  for (const auto& [v, c] : uses) used.push_back(v);
  std::vector<int> chosen;
  for (int k = 0; k < 3; ++k) chosen.push_back(used[(*rng)() % used.size()]);
  const std::vector<double> values = t->Estimate(chosen);
  for (size_t i = 0; i < chosen.size(); ++i) {
    const int v = chosen[i];
    ASSERT_NEAR(values[i], dense.estimate[v], 1e-9 * (1.0 + std::abs(dense.estimate[v]))) << "variable " << v;
  }
  // The same, in place: only the chosen entries change, though the paths pass through others.
  std::vector<double> selective(static_cast<size_t>(x.size()), -7.0);
  EXPECT_EQ(t->EstimateInto(chosen, selective), static_cast<int>(chosen.size()));
  for (size_t v = 0; v < selective.size(); ++v) {
    if (std::find(chosen.begin(), chosen.end(), static_cast<int>(v)) != chosen.end()) {
      ASSERT_NEAR(selective[v], dense.estimate[v], 1e-9 * (1.0 + std::abs(dense.estimate[v]))) << v;
    } else {
      ASSERT_EQ(selective[v], -7.0) << "variable not asked for " << v;
    }
  }
  if (x.size() > 0) {
    std::vector<double> too_small(static_cast<size_t>(x.size()) - 1, -7.0);
    EXPECT_THROW(t->EstimateInto(chosen, too_small), std::invalid_argument);
    EXPECT_EQ(std::count(too_small.begin(), too_small.end(), -7.0), static_cast<long>(too_small.size()));
  }

  // Bookkeeping against a brute-force recount.
  for (const auto& [v, c] : uses) {
    ASSERT_EQ(t->UseCount(v), c) << "variable " << v;
    ASSERT_EQ(t->EliminationNode(v), BruteForceEliminationNode(*t, model, v)) << "variable " << v;
  }
  const TreemapStats s = t->stats();
  EXPECT_EQ(s.leaves, static_cast<int>(model.size()));
  EXPECT_EQ(s.nodes, 2 * s.leaves - 1);
}

TEST(TreemapBackend, AveragesTwoScalarMeasurements) {
  Treemap t;
  const int a = t.AddLeaf(Scalar(0, 1.0, 1.0));
  const int b = t.AddLeaf(Scalar(0, 1.0, 3.0));
  EXPECT_NEAR(t.Estimate()[0], 2.0, 1e-14);
  EXPECT_NEAR(t.Estimate({0}).at(0), 2.0, 1e-14);
  EXPECT_NEAR(t.MinimumCost(), 2.0, 1e-13);  // (2 - 1)^2 + (3 - 2)^2
  EXPECT_EQ(t.EliminationNode(0), t.root());
  t.UpdateLeaf(b, Scalar(0, std::sqrt(3.0), 3.0));  // weight 3: (1 + 3 * 3) / 4
  EXPECT_NEAR(t.Estimate()[0], 2.5, 1e-14);
  t.RemoveLeaf(a);
  EXPECT_NEAR(t.Estimate()[0], 3.0, 1e-14);
  EXPECT_NEAR(t.MinimumCost(), 0.0, 1e-20);
  EXPECT_EQ(t.EliminationNode(0), t.LeafNode(b));
  t.RemoveLeaf(b);
  EXPECT_EQ(t.stats().nodes, 0);
  EXPECT_EQ(t.Estimate().size(), 1);
  EXPECT_TRUE(std::isnan(t.Estimate()[0]));
}

// A chain p - q over scalar variables: a prior on p and a relative measurement q - p. Splitting p would
// leave q undetermined (the relative leaf's copy of p is free), so SparsifyOut refuses and changes
// nothing. The test is local to the leaves using p: a prior on q in another leaf does not change it. Once
// the relative leaf holds a row on q of its own, splitting p loses no rank there and goes ahead; q is then
// set by its two priors alone.
TEST(TreemapBackend, SparsifyOutRefusesASplitThatLeavesAVariableUndetermined) {
  Treemap t;
  t.AddLeaf(Scalar(0, 2.0, 1.0));  // p = 1
  TreemapLeaf relative;
  relative.variables = {0, 1};
  relative.a = (Eigen::MatrixXd(1, 2) << -1.0, 1.0).finished();
  relative.b = Eigen::VectorXd::Constant(1, 3.0);  // q - p = 3
  const int relative_id = t.AddLeaf(relative);
  EXPECT_FALSE(t.SparsifyOut({0}));
  EXPECT_EQ(t.stats().splits_refused, 1);
  EXPECT_EQ(t.UseCount(0), 2);
  Eigen::VectorXd x = t.Estimate();
  EXPECT_NEAR(x[0], 1.0, 1e-12);
  EXPECT_NEAR(x[1], 4.0, 1e-12);

  t.AddLeaf(Scalar(1, 1.0, 10.0));  // q = 10 in a leaf without p
  EXPECT_FALSE(t.SparsifyOut({0}));
  EXPECT_EQ(t.stats().splits_refused, 2);
  EXPECT_NEAR(t.Estimate()[1], 22.0 / 3.0, 1e-12);  // 4 (p - 1)^2 + (q - p - 3)^2 + (q - 10)^2

  relative.a = (Eigen::MatrixXd(2, 2) << -1.0, 1.0, 0.0, 1.0).finished();
  relative.b = (Eigen::VectorXd(2) << 3.0, 10.0).finished();  // and q = 10 beside it
  t.UpdateLeaf(relative_id, relative);
  EXPECT_TRUE(t.SparsifyOut({0}));
  EXPECT_EQ(t.stats().sparsified, 1);
  EXPECT_EQ(t.stats().splits_refused, 2);
  x = t.Estimate();
  EXPECT_TRUE(std::isnan(x[0]));
  EXPECT_NEAR(x[1], 10.0, 1e-12);
}

TEST(TreemapBackend, RejectsBadInput) {
  Treemap t;
  TreemapLeaf bad = Scalar(0, 1.0, 1.0);
  bad.variables = {0, 1};
  EXPECT_THROW(t.AddLeaf(bad), std::invalid_argument);
  bad.variables = {-1};
  EXPECT_THROW(t.AddLeaf(bad), std::invalid_argument);
  TreemapLeaf twice;
  twice.variables = {2, 2};
  twice.a = Eigen::MatrixXd::Identity(2, 2);
  twice.b = Eigen::VectorXd::Zero(2);
  EXPECT_THROW(t.AddLeaf(twice), std::invalid_argument);
  EXPECT_THROW(t.RemoveLeaf(0), std::out_of_range);
  const int id = t.AddLeaf(Scalar(0, 1.0, 1.0));
  EXPECT_THROW(t.Estimate({5}), std::out_of_range);
  t.RemoveLeaf(id);
  EXPECT_THROW(t.RemoveLeaf(id), std::out_of_range);
  EXPECT_THROW(t.UpdateLeaf(id, Scalar(0, 1.0, 1.0)), std::out_of_range);

  // One row over two variables: the root cannot eliminate both (§4).
  TreemapLeaf under;
  under.variables = {0, 1};
  under.a = Eigen::MatrixXd::Ones(1, 2);
  under.b = Eigen::VectorXd::Ones(1);
  t.AddLeaf(under);
  EXPECT_THROW(t.Estimate(), std::runtime_error);
  EXPECT_THROW(SolveDense({under}), std::runtime_error);
  // In place, the failed back-substitution leaves the caller's array as it was.
  std::vector<double> kept(2, -7.0);
  EXPECT_THROW(t.EstimateInto({0}, kept), std::runtime_error);
  EXPECT_THROW(t.EstimateInto({5}, kept), std::out_of_range);
  EXPECT_EQ(kept, std::vector<double>(2, -7.0));
}

struct RandomCase {
  Insertion insertion;
  std::uint64_t seed;
};

void PrintTo(const RandomCase& c, std::ostream* os) {
  *os << (c.insertion == Insertion::kBalanced ? "balanced" : "new_root") << "_seed" << c.seed;
}

class TreemapRandom : public ::testing::TestWithParam<RandomCase> {};

TEST_P(TreemapRandom, MatchesDenseReferenceAfterAddsUpdatesAndRemovals) {
  const int n = 24;
  RandomProblem problem(n, GetParam().seed);
  std::mt19937_64& rng = problem.rng();
  TreemapOptions options;
  options.insertion = GetParam().insertion;
  Treemap t(options);
  std::map<int, TreemapLeaf> model;
  std::vector<int> measurements;
  auto add = [&](TreemapLeaf leaf) {
    const int id = t.AddLeaf(leaf);
    model[id] = std::move(leaf);
    return id;
  };
  for (int v = 0; v < n; ++v) {
    add(problem.Prior(v));
    if (v % 6 == 5) ExpectMatchesReference(&t, model, &rng);
  }
  for (int op = 0; op < 200; ++op) {
    const int kind = static_cast<int>(rng() % 10);
    if (kind < 4 || measurements.size() < 3) {
      measurements.push_back(add(problem.Measurement()));
    } else if (kind < 7) {
      const int id = measurements[rng() % measurements.size()];
      // Half the time keep the variables (relinearisation), else new ones.
      TreemapLeaf leaf = rng() % 2 ? problem.WithValues(model[id].variables) : problem.Measurement();
      t.UpdateLeaf(id, leaf);
      model[id] = std::move(leaf);
    } else {
      const size_t k = rng() % measurements.size();
      t.RemoveLeaf(measurements[k]);
      model.erase(measurements[k]);
      measurements.erase(measurements.begin() + static_cast<long>(k));
    }
    ExpectMatchesReference(&t, model, &rng);
    if (HasFatalFailure()) FAIL() << "after operation " << op;
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, TreemapRandom,
                         ::testing::Values(RandomCase{Insertion::kBalanced, 1},
                                           RandomCase{Insertion::kBalanced, 2},
                                           RandomCase{Insertion::kBalanced, 3},
                                           RandomCase{Insertion::kNewRoot, 4},
                                           RandomCase{Insertion::kNewRoot, 5}));

// |union of the root paths of `nodes`| in the current tree (negative entries skipped).
int PathUnionSize(const Treemap& t, const std::vector<int>& nodes) {
  std::set<int> all;
  for (int n : nodes) {
    if (n < 0) continue;
    for (int p : PathToRoot(t, n)) all.insert(p);
  }
  return static_cast<int>(all.size());
}

TEST(TreemapBackend, UpdateRecomputesOnlyTheInvalidatedPaths) {
  const int n = 40;
  RandomProblem problem(n, 7);
  std::mt19937_64& rng = problem.rng();
  TreemapOptions options;  // a fixed tree: no optimiser moving leaves between the counts
  options.insertion = Insertion::kBalanced;
  options.optimize = false;
  Treemap t(options);
  std::vector<int> measurements;
  for (int v = 0; v < n; ++v) t.AddLeaf(problem.Prior(v));
  for (int i = 0; i < 80; ++i) measurements.push_back(t.AddLeaf(problem.Measurement()));
  t.Update();
  const TreemapStats s = t.stats();
  EXPECT_EQ(s.qr_count, s.nodes) << "a lazy pass from scratch factors every node once";
  EXPECT_LE(s.height, 8);  // 120 leaves, weight-balanced
  auto qrs = [&] {
    const std::int64_t before = t.stats().qr_count;
    t.Update();
    return t.stats().qr_count - before;
  };
  EXPECT_EQ(qrs(), 0);

  // Back-substitution: a full estimate visits every node; a restricted one only the root paths of the
  // chosen variables' elimination nodes.
  auto visits = [&](auto&& estimate) {
    const std::int64_t before = t.stats().back_substitutions;
    estimate();
    return t.stats().back_substitutions - before;
  };
  EXPECT_EQ(visits([&] { t.Estimate(); }), s.nodes);
  for (int v : {0, 17, 33}) {
    EXPECT_EQ(visits([&] { t.Estimate({v}); }), t.Depth(t.EliminationNode(v)) + 1);
  }
  EXPECT_EQ(visits([&] {
              t.Estimate({3, 4, 30});
            }),
            PathUnionSize(t, {t.EliminationNode(3), t.EliminationNode(4), t.EliminationNode(30)}));
  EXPECT_EQ(qrs(), 0);

  // Same variables, new values: exactly the leaf's root path.
  for (int trial = 0; trial < 10; ++trial) {
    const int id = measurements[rng() % measurements.size()];
    t.UpdateLeaf(id, problem.WithValues(t.leaf(id).variables));
    EXPECT_EQ(qrs(), t.Depth(t.LeafNode(id)) + 1);
  }

  // New variables: plus the old elimination nodes of gained variables and the new ones of lost variables.
  bool lost_off_path = false;
  for (int trial = 0; trial < 40; ++trial) {
    const int id = measurements[rng() % measurements.size()];
    const std::vector<int> before = t.leaf(id).variables;
    const TreemapLeaf leaf = problem.Measurement();
    std::vector<int> nodes = {t.LeafNode(id)};
    for (int v : leaf.variables) {
      if (std::find(before.begin(), before.end(), v) == before.end()) nodes.push_back(t.EliminationNode(v));
    }
    t.UpdateLeaf(id, leaf);
    const std::vector<int> path = PathToRoot(t, t.LeafNode(id));
    for (int v : before) {
      if (std::find(leaf.variables.begin(), leaf.variables.end(), v) != leaf.variables.end()) continue;
      nodes.push_back(t.EliminationNode(v));
      lost_off_path |= std::find(path.begin(), path.end(), t.EliminationNode(v)) == path.end();
    }
    const int expected = PathUnionSize(t, nodes);
    EXPECT_EQ(qrs(), expected);
    EXPECT_LE(expected, (s.height + 1) * static_cast<int>(nodes.size()));
  }
  EXPECT_TRUE(lost_off_path) << "the test never exercised an elimination node moving off the leaf's path";

  // Adding: the new leaf's path and the old elimination nodes of its variables.
  for (int trial = 0; trial < 10; ++trial) {
    const TreemapLeaf leaf = problem.Measurement();
    std::vector<int> nodes;
    for (int v : leaf.variables) nodes.push_back(t.EliminationNode(v));
    const int id = t.AddLeaf(leaf);
    nodes.push_back(t.LeafNode(id));
    measurements.push_back(id);
    EXPECT_EQ(qrs(), PathUnionSize(t, nodes));
  }

  // Removing: the old grandparent's path and the new elimination nodes of the leaf's variables.
  for (int trial = 0; trial < 10; ++trial) {
    const size_t k = rng() % measurements.size();
    const int id = measurements[k];
    measurements.erase(measurements.begin() + static_cast<long>(k));
    const int node = t.LeafNode(id), parent = t.Parent(node);
    const int grand = t.Parent(parent);
    const std::vector<int> variables = t.leaf(id).variables;
    std::vector<int> nodes = {grand};
    for (int v : variables) {
      const int e = t.EliminationNode(v);
      if (e != node && e != parent) nodes.push_back(e);
    }
    t.RemoveLeaf(id);
    for (int v : variables) nodes.push_back(t.EliminationNode(v));
    EXPECT_EQ(qrs(), PathUnionSize(t, nodes));
  }
  EXPECT_LT(s.height + 1, s.nodes / 10);
}

}  // namespace
}  // namespace loopbench
