// The treemap backend's structural operations against independent answers: the optimiser's moves, joins
// with permanent marginalisation and sparsification leave the estimate equal to a dense solve of the
// equivalent problem; the bookkeeping equals a brute-force recount over the tree's own leaves; the
// optimiser never raises the worst-case cost it reports.

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "loopbench/treemap/backend.h"
#include "loopbench/treemap/cost_model.h"

namespace loopbench {
namespace {

TreemapLeaf RandomLeaf(std::vector<int> variables, int rows, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  std::shuffle(variables.begin(), variables.end(), rng);
  TreemapLeaf leaf;
  leaf.variables = std::move(variables);
  leaf.a.resize(rows, static_cast<Eigen::Index>(leaf.variables.size()));
  leaf.b.resize(rows);
  for (Eigen::Index i = 0; i < leaf.a.size(); ++i) leaf.a.data()[i] = normal(rng);
  for (int i = 0; i < rows; ++i) leaf.b[i] = 3.0 * normal(rng);
  return leaf;
}

// Minimum-norm least squares over every variable of `leaves` (by id; unused ids NaN). Private copies left
// undetermined by sparsification do not matter: every original variable keeps a prior row, so the
// remaining variables are unique.
Eigen::VectorXd SolveMinimumNorm(const std::vector<TreemapLeaf>& leaves, int size) {
  std::map<int, int> column;
  Eigen::Index rows = 0;
  for (const TreemapLeaf& leaf : leaves) {
    rows += leaf.a.rows();
    for (int v : leaf.variables) column.emplace(v, static_cast<int>(column.size()));
  }
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(rows, static_cast<Eigen::Index>(column.size()));
  Eigen::VectorXd b(rows);
  Eigen::Index row = 0;
  for (const TreemapLeaf& leaf : leaves) {
    for (size_t j = 0; j < leaf.variables.size(); ++j) {
      a.block(row, column[leaf.variables[j]], leaf.a.rows(), 1) = leaf.a.col(static_cast<Eigen::Index>(j));
    }
    b.segment(row, leaf.b.size()) = leaf.b;
    row += leaf.a.rows();
  }
  const Eigen::VectorXd x = a.completeOrthogonalDecomposition().solve(b);
  Eigen::VectorXd out = Eigen::VectorXd::Constant(size, std::nan(""));
  for (const auto& [v, c] : column) {
    if (v < size) out[v] = x[c];
  }
  return out;
}

// Use counts and elimination nodes recounted from the tree's own leaves: the lowest common ancestor of
// each variable's users.
void ExpectBookkeeping(const Treemap& t) {
  // A tree: every child points back at its parent, and the walk from the root ends.
  int visited = 0;
  std::vector<int> stack;
  if (t.root() >= 0) stack.push_back(t.root());
  ASSERT_TRUE(t.root() < 0 || t.Parent(t.root()) < 0);
  while (!stack.empty()) {
    const int node = stack.back();
    stack.pop_back();
    ASSERT_LE(++visited, 2 * static_cast<int>(t.LeafIds().size())) << "not a tree";
    const auto [a, b] = t.Children(node);
    if (a < 0) continue;
    ASSERT_EQ(t.Parent(a), node);
    ASSERT_EQ(t.Parent(b), node);
    stack.push_back(a);
    stack.push_back(b);
  }
  std::map<int, std::vector<int>> users;
  for (int id : t.LeafIds()) {
    for (int v : t.leaf(id).variables) users[v].push_back(id);
  }
  for (const auto& [v, ids] : users) {
    ASSERT_EQ(t.UseCount(v), static_cast<int>(ids.size())) << "variable " << v;
    ASSERT_EQ(t.LeavesUsing(v), ids) << "variable " << v;
    std::vector<int> common;
    for (int p = t.LeafNode(ids[0]); p >= 0; p = t.Parent(p)) common.push_back(p);
    for (int id : ids) {
      std::set<int> path;
      for (int p = t.LeafNode(id); p >= 0; p = t.Parent(p)) path.insert(p);
      std::erase_if(common, [&](int n) { return !path.count(n); });
    }
    ASSERT_FALSE(common.empty());
    ASSERT_EQ(t.EliminationNode(v), common.front()) << "variable " << v;
  }
  const TreemapStats s = t.stats();
  EXPECT_EQ(s.leaves, static_cast<int>(t.LeafIds().size()));
  EXPECT_EQ(s.nodes, 2 * s.leaves - 1);
}

class TreemapStructure : public ::testing::TestWithParam<std::uint64_t> {};

// Adds, updates and removals with the optimiser on, explicit and automatic joins of marginalisable
// variables, and sparsification; after each operation the estimate of every surviving variable equals a
// dense solve of the original leaves (joins marginalise exactly) with each sparsified variable split into
// one private copy per leaf (what SparsifyOut promises).
TEST_P(TreemapStructure, MatchesTheEquivalentDenseProblemAfterMovesJoinsAndSparsification) {
  const int n = 30;
  std::mt19937_64 rng(GetParam());
  Treemap t;
  std::map<int, TreemapLeaf> reference;  // by treemap leaf id while pristine; joined ones under -1, -2, ...
  std::vector<TreemapLeaf> frozen;       // originals whose treemap leaf was joined or sparsified
  std::set<int> dead;                    // variables dropped by a join or split by sparsification
  int next_copy = 1000;
  for (int v = 0; v < n; ++v) {
    if (v % 2 == 0) t.SetMarginalizable(v);
    TreemapLeaf prior = RandomLeaf({v}, 1, rng);
    prior.a *= 0.3;
    reference[t.AddLeaf(prior)] = prior;
  }
  auto settle = [&] {
    // Leaves the optimiser joined have vanished: their originals stay in the problem, frozen.
    for (auto it = reference.begin(); it != reference.end();) {
      if (!t.HasLeaf(it->first)) {
        frozen.push_back(it->second);
        it = reference.erase(it);
      } else {
        ++it;
      }
    }
    for (int v = 0; v < n; ++v) {
      if (t.UseCount(v) == 0) dead.insert(v);
    }
  };
  auto check = [&](int op) {
    settle();
    ExpectBookkeeping(t);
    std::vector<TreemapLeaf> all = frozen;
    for (const auto& [id, leaf] : reference) all.push_back(leaf);
    const Eigen::VectorXd expected = SolveMinimumNorm(all, n);
    const Eigen::VectorXd x = t.Estimate();
    for (int v = 0; v < n; ++v) {
      if (dead.count(v)) {
        ASSERT_TRUE(v >= x.size() || std::isnan(x[v])) << "dropped variable " << v << " after op " << op;
      } else {
        ASSERT_NEAR(x[v], expected[v], 1e-9 * (1.0 + std::abs(expected[v])))
            << "variable " << v << " op " << op;
      }
    }
    // A selective estimate of a few live variables (it reuses a scratch vector between calls).
    std::vector<int> some;
    for (int v = static_cast<int>(rng() % 5); v < n; v += 5) {
      if (!dead.count(v)) some.push_back(v);
    }
    const std::vector<double> values = t.Estimate(some);
    for (size_t i = 0; i < some.size(); ++i) {
      ASSERT_NEAR(values[i], expected[some[i]], 1e-9 * (1.0 + std::abs(expected[some[i]])))
          << "selective, variable " << some[i] << " op " << op;
    }
  };
  for (int op = 0; op < 160; ++op) {
    settle();
    std::vector<int> pristine;
    for (const auto& [id, leaf] : reference) pristine.push_back(id);
    const int kind = pristine.empty() ? 0 : static_cast<int>(rng() % 12);
    if (kind < 6) {
      std::set<int> vars;
      const int centre = static_cast<int>(rng() % n);
      const int count = 1 + static_cast<int>(rng() % 4);
      for (int k = 0; k < 12 && static_cast<int>(vars.size()) < count; ++k) {
        const int v = (centre + static_cast<int>(rng() % 7) - 3 + n) % n;
        if (!dead.count(v)) vars.insert(v);
      }
      if (vars.empty()) continue;
      TreemapLeaf leaf = RandomLeaf({vars.begin(), vars.end()}, 1 + static_cast<int>(rng() % 4), rng);
      reference[t.AddLeaf(leaf)] = leaf;
    } else if (kind < 8) {
      const int id = pristine[rng() % pristine.size()];
      TreemapLeaf leaf = RandomLeaf(reference[id].variables, static_cast<int>(reference[id].a.rows()), rng);
      t.UpdateLeaf(id, leaf);
      reference[id] = leaf;
    } else if (kind < 9) {
      const int id = pristine[rng() % pristine.size()];
      if (reference[id].variables.size() == 1) continue;  // keep the priors
      t.RemoveLeaf(id);
      reference.erase(id);
    } else if (kind < 10) {
      // Join the subtree above a random leaf.
      const int id = pristine[rng() % pristine.size()];
      int node = t.LeafNode(id);
      for (int up = static_cast<int>(rng() % 3); up > 0 && t.Parent(node) >= 0; --up) node = t.Parent(node);
      t.JoinSubtree(node);
    } else {
      // Sparsify a live variable all of whose leaves are pristine.
      std::vector<int> candidates;
      for (int v = 0; v < n; ++v) {
        const std::vector<int> users = t.LeavesUsing(v);
        if (!dead.count(v) &&
            std::all_of(users.begin(), users.end(), [&](int id) { return reference.count(id); })) {
          candidates.push_back(v);
        }
      }
      if (candidates.empty()) continue;
      const int v = candidates[rng() % candidates.size()];
      const std::vector<int> users = t.LeavesUsing(v);
      // A refused split changes nothing, which the check below sees against the unchanged reference.
      if (t.SparsifyOut({v})) {
        for (int id : users) {
          TreemapLeaf copy = reference[id];
          std::replace(copy.variables.begin(), copy.variables.end(), v, next_copy++);
          frozen.push_back(copy);
          reference.erase(id);
        }
      }
    }
    check(op);
    if (HasFatalFailure()) return;
  }
  const TreemapStats s = t.stats();
  EXPECT_GT(s.joins, 0);
  EXPECT_GT(s.marginalized, 0);
  EXPECT_GT(s.sparsified, 0);
  EXPECT_GT(s.moves, 0);
}

INSTANTIATE_TEST_SUITE_P(Seeds, TreemapStructure, ::testing::Values(1, 2, 3, 4));

// The worst-case cost recomputed from the leaves alone (docs/treemap.md §1.3): a node stacks what its
// children pass up (a leaf: its variables); a subtree passes a variable some leaf outside it also uses.
struct CostRecount {
  const Treemap& t;
  const TreemapCostModel& c;
  std::map<int, int> total;
  double Worst(int node, std::map<int, int>* used) {
    const auto [a, b] = t.Children(node);
    std::set<int> stacked;
    double worst_child = 0.0;
    if (a < 0) {
      for (int v : t.leaf(LeafId(node)).variables) {
        stacked.insert(v);
        ++(*used)[v];
      }
    } else {
      for (int child : {a, b}) {
        std::map<int, int> below;
        worst_child = std::max(worst_child, Worst(child, &below));
        for (const auto& [v, k] : below) {
          if (k < total[v]) stacked.insert(v);
          (*used)[v] += k;
        }
      }
    }
    return c(static_cast<int>(stacked.size())) + worst_child;
  }
  int LeafId(int node) const {
    for (int id : t.LeafIds()) {
      if (t.LeafNode(id) == node) return id;
    }
    return -1;
  }
};

double RecountWorstCost(const Treemap& t, const TreemapCostModel& c) {
  CostRecount r{t, c, {}};
  for (int id : t.LeafIds()) {
    for (int v : t.leaf(id).variables) ++r.total[v];
  }
  std::map<int, int> used;
  return t.root() < 0 ? 0.0 : r.Worst(t.root(), &used);
}

// A robot-shaped linear problem: step i holds the odometry between poses i-1 and i (3 scalar variables
// each) and observations of the few landmarks (2 each) near its place on a loop of `places` landmarks.
TreemapLeaf Step(int i, int steps, int places, std::mt19937_64& rng) {
  const int pose = 2 * places + 3 * i;
  std::vector<int> vars;
  for (int k = (i > 0 ? -3 : 0); k < 3; ++k) vars.push_back(pose + k);
  const int first = (i * places * 3 / steps) % places;  // three laps
  for (int l = first; l < first + 4; ++l) {
    vars.push_back(2 * (l % places));
    vars.push_back(2 * (l % places) + 1);
  }
  return RandomLeaf(vars, static_cast<int>(vars.size()) - (i > 0 ? 3 : 0), rng);
}

TEST(TreemapOptimizer, NeverRaisesTheWorstCaseCostItReports) {
  std::mt19937_64 rng(11);
  TreemapOptions options;
  options.optimize = false;  // Optimize() by hand, to see its effect alone
  Treemap t(options);
  int lowered = 0;
  std::vector<int> window;  // the newest three leaves stay unjoinable, as a driver keeps them
  for (int i = 0; i < 240; ++i) {
    const int id = t.AddLeaf(Step(i, 240, 40, rng));
    for (int k = 0; k < 3; ++k) t.SetMarginalizable(80 + 3 * i + k);
    t.SetIntegrable(id, false);
    window.push_back(id);
    if (window.size() > 3) {
      t.SetIntegrable(window.front(), true);
      window.erase(window.begin());
    }
    const double before = t.WorstCaseCost();
    ASSERT_NEAR(before, RecountWorstCost(t, options.cost), 1e-12) << "step " << i;
    t.Optimize();
    const double after = t.WorstCaseCost();
    ASSERT_LE(after, before + 1e-15) << "step " << i;
    ASSERT_NEAR(after, RecountWorstCost(t, options.cost), 1e-12) << "step " << i;
    lowered += after < before;
  }
  EXPECT_GT(lowered, 20);
  EXPECT_GT(t.stats().joins, 0);
}

// Without the optimiser a new root per step makes a chain as tall as the run; with it the tree stays
// shallow and the worst path far cheaper, and the estimate is the same.
TEST(TreemapOptimizer, KeepsARobotRunShallowAndCheap) {
  const int steps = 400;
  TreemapOptions plain;
  plain.insertion = TreemapOptions::Insertion::kNewRoot;
  plain.optimize = false;
  Treemap chain(plain), optimised;
  std::mt19937_64 rng_a(5), rng_b(5);
  for (int i = 0; i < steps; ++i) {
    chain.AddLeaf(Step(i, steps, 60, rng_a));
    optimised.AddLeaf(Step(i, steps, 60, rng_b));
  }
  const TreemapStats a = chain.stats(), b = optimised.stats();
  EXPECT_EQ(a.height, steps - 1);
  EXPECT_LE(b.height, 4 * static_cast<int>(std::ceil(std::log2(steps))));
  EXPECT_LT(b.worst_case_cost, 0.05 * a.worst_case_cost);
  const Eigen::VectorXd xa = chain.Estimate(), xb = optimised.Estimate();
  ASSERT_EQ(xa.size(), xb.size());
  for (Eigen::Index v = 0; v < xa.size(); ++v) ASSERT_NEAR(xa[v], xb[v], 1e-8 * (1.0 + std::abs(xa[v])));
}

// Two leaves sharing an old pose are joined only when the joined leaf is cheaper than the node over them,
// counting the variables each leaf eliminates itself: with those left out, leaves used to snowball past 100
// variables. join_factor prices the joined leaf; `join` off leaves joins to JoinSubtree().
TEST(TreemapOptimizer, JoinsLeavesOnlyWhenTheJoinedLeafIsCheaper) {
  auto joins = [](std::vector<int> private_a, std::vector<int> private_b, TreemapOptions options) {
    std::mt19937_64 rng(3);
    Treemap t(options);
    for (int v : {0, 1, 2}) t.SetMarginalizable(v);  // the shared pose
    private_a.insert(private_a.begin(), {0, 1, 2});
    private_b.insert(private_b.begin(), {0, 1, 2});
    t.AddLeaf(RandomLeaf(private_a, static_cast<int>(private_a.size()) + 1, rng));
    t.AddLeaf(RandomLeaf(private_b, static_cast<int>(private_b.size()) + 1, rng));  // Optimize() runs
    return std::make_pair(t.stats().joins, t.leaf_count());
  };
  const TreemapOptions defaults;
  const TreemapCostModel& c = defaults.cost;
  // Joined: 2 + 2 landmark variables, c(4) against c(3) + c(5) for the node over the two leaves.
  ASSERT_LT(c(4), c(3) + c(5));
  EXPECT_EQ(joins({10, 11}, {20, 21}, defaults), std::make_pair(std::int64_t{1}, 1));
  // Not joined: 6 + 6 private variables make a 12-variable leaf, dearer than c(3) + c(9), although the
  // node stacks only the 3 shared ones (all dropped).
  ASSERT_GT(c(12), c(3) + c(9));
  EXPECT_EQ(joins({10, 11, 12, 13, 14, 15}, {20, 21, 22, 23, 24, 25}, defaults),
            std::make_pair(std::int64_t{0}, 2));
  TreemapOptions dear = defaults;
  dear.join_factor = (c(3) + c(5)) / c(4) * 1.01;
  EXPECT_EQ(joins({10, 11}, {20, 21}, dear), std::make_pair(std::int64_t{0}, 2));
  TreemapOptions off = defaults;
  off.join = false;
  EXPECT_EQ(joins({10, 11}, {20, 21}, off), std::make_pair(std::int64_t{0}, 2));
}

// Settled variables (SetSettled) keep their couplings. Two leaves share an old pose; each also holds a
// young landmark and a pair of landmarks that two older leaves hold as well. While the pairs are young the
// two leaves are joined (the pose dropped), coupling the pairs in one leaf; once they are settled, no leaf
// comes to hold both pairs.
TEST(TreemapOptimizer, JoinsNoSettledLandmarkIntoALeafThatLacksIt) {
  auto leaves_coupling_the_pairs = [](bool settle) {
    std::mt19937_64 rng(3);
    Treemap t;
    for (int v : {0, 1, 2}) t.SetMarginalizable(v);  // the shared pose
    if (settle) {
      for (int v : {10, 11, 20, 21}) t.SetSettled(v);
    }
    for (std::vector<int> older :
         {std::vector<int>{10, 11, 12, 13}, {10, 11, 14, 15}, {20, 21, 22, 23}, {20, 21, 24, 25}}) {
      t.AddLeaf(RandomLeaf(older, 5, rng));
    }
    const int a = t.AddLeaf(RandomLeaf({0, 1, 2, 10, 11, 30}, 7, rng), false);
    const int b = t.AddLeaf(RandomLeaf({0, 1, 2, 20, 21, 31}, 7, rng), false);
    t.SetIntegrable(a, true);
    t.SetIntegrable(b, true);
    t.Optimize();
    int both = 0;
    for (int id : t.LeafIds()) {
      const std::vector<int>& v = t.LeafVariables(id);
      both += std::count(v.begin(), v.end(), 10) > 0 && std::count(v.begin(), v.end(), 20) > 0;
    }
    return both;
  };
  EXPECT_EQ(leaves_coupling_the_pairs(false), 1);
  EXPECT_EQ(leaves_coupling_the_pairs(true), 0);
}

// A later lap's landmark-only leaf over what an old leaf already holds is joined into it once the
// landmarks are settled (a join that drops nothing is otherwise never weighed), and the estimate stays that
// of every leaf added.
TEST(TreemapOptimizer, AbsorbsASettledLeafThatAnotherLeafHolds) {
  auto run = [](bool settle, int* copies, double* error) {
    std::mt19937_64 rng(5);
    Treemap t;
    if (settle) {
      for (int v = 10; v < 20; ++v) t.SetSettled(v);
    }
    std::vector<TreemapLeaf> added;
    for (std::vector<int> vars : {std::vector<int>{10, 11, 12, 13},
                                  {12, 13, 14, 15},
                                  {14, 15, 16, 17},
                                  {16, 17, 18, 19},
                                  {18, 19, 10, 11},
                                  {10, 11, 12, 13}}) {
      added.push_back(RandomLeaf(vars, 6, rng));
      t.AddLeaf(added.back());
    }
    t.Optimize();
    *copies = 0;
    for (int id : t.LeafIds()) {
      std::vector<int> v = t.LeafVariables(id);
      std::sort(v.begin(), v.end());
      *copies += v == std::vector<int>{10, 11, 12, 13};
    }
    const Eigen::VectorXd x = t.Estimate(), dense = SolveMinimumNorm(added, 20);
    *error = (x.segment(10, 10) - dense.segment(10, 10)).cwiseAbs().maxCoeff();
  };
  int copies = 0;
  double error = 0.0;
  run(false, &copies, &error);
  EXPECT_EQ(copies, 2);
  EXPECT_LT(error, 1e-9);
  run(true, &copies, &error);
  EXPECT_EQ(copies, 1);
  EXPECT_LT(error, 1e-9);
}

TEST(TreemapCostModel, FitRecoversAKnownCubic) {
  TreemapCostModel truth;
  truth.c0 = 2e-6, truth.c1 = 1e-6, truth.c2 = 5e-8, truth.c3 = 2e-9;
  std::vector<QrTiming> samples;
  for (int n : {4, 8, 16, 32, 64, 128}) samples.push_back({n, truth(n)});
  const TreemapCostModel fit = FitTreemapCostModel(samples);
  for (int n : {1, 10, 50, 100, 200}) EXPECT_NEAR(fit(n), truth(n), 1e-9 * truth(n)) << n;
  EXPECT_THROW(FitTreemapCostModel({{4, 1e-6}, {8, 2e-6}}), std::invalid_argument);
  EXPECT_THROW(FitTreemapCostModel({{4, 0.0}, {8, 1e-6}, {16, 1e-6}, {32, 1e-6}}), std::invalid_argument);
  const std::vector<QrTiming> measured = MeasureQrTimes({4, 16}, 3);
  ASSERT_EQ(measured.size(), 2u);
  EXPECT_GT(measured[1].seconds, 0.0);
}

}  // namespace
}  // namespace loopbench
