// The treemap backend alone (treemap/backend.h), on a random sparse linear problem with the locality of a
// SLAM problem, drawn with loopbench::Random: BM_TreemapBuild (AddLeaf for every leaf, Update, a full
// Estimate), BM_TreemapStep (one leaf added in the middle, Update, Estimate of its variables) and
// BM_TreemapFullEstimate (back-substitution on an up-to-date tree). Counters come from one untimed run.
// The problem's shape and the counters: docs/performance.md §perf_suite.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

#include "loopbench/sim/random.h"
#include "loopbench/treemap/backend.h"
#include "perf_support.h"
#include "treemap_counters.h"

namespace loopbench::bench {
namespace {

constexpr std::uint64_t kSeed = 2006;

class LinearProblem {
 public:
  explicit LinearProblem(int variables) : n_(variables), random_(Random::Stream(kSeed, 1)) {}

  TreemapLeaf Prior(int variable) {
    TreemapLeaf leaf;
    leaf.variables = {variable};
    leaf.a = Eigen::MatrixXd::Constant(1, 1, 0.3);
    leaf.b = Eigen::VectorXd::Constant(1, 0.3 * random_.Normal());
    return leaf;
  }

  TreemapLeaf Measurement(int centre) {
    const int count = 1 + Below(4);
    std::vector<int> variables;
    while (static_cast<int>(variables.size()) < count) {
      const int v = std::clamp(centre + Below(9) - 4, 0, n_ - 1);
      if (std::find(variables.begin(), variables.end(), v) == variables.end()) variables.push_back(v);
    }
    const int rows = 1 + Below(5);
    TreemapLeaf leaf;
    leaf.variables = std::move(variables);
    leaf.a.resize(rows, static_cast<Eigen::Index>(leaf.variables.size()));
    leaf.b.resize(rows);
    for (int i = 0; i < rows; ++i) {
      for (Eigen::Index j = 0; j < leaf.a.cols(); ++j) leaf.a(i, j) = random_.Normal();
      leaf.b[i] = 3.0 * random_.Normal();
    }
    return leaf;
  }

  // Uniform in 0..k-1, from the top bits only (no libm: the same on every CPU).
  int Below(int k) { return static_cast<int>(random_.Uniform() * k); }

 private:
  int n_;
  Random random_;
};

// Leaves in the order a SLAM front end would produce them: for each variable, its prior, then a
// measurement centred on it (so most measurements tie it to its recent neighbours).
std::vector<TreemapLeaf> Leaves(int variables) {
  LinearProblem problem(variables);
  std::vector<TreemapLeaf> leaves;
  for (int v = 0; v < variables; ++v) {
    leaves.push_back(problem.Prior(v));
    leaves.push_back(problem.Measurement(v));
  }
  return leaves;
}

// Measurements centred in the middle of the range, for the step benchmark.
std::vector<TreemapLeaf> MiddleMeasurements(int variables, int count) {
  LinearProblem problem(variables);
  std::vector<TreemapLeaf> leaves;
  for (int k = 0; k < count; ++k) leaves.push_back(problem.Measurement(variables / 2 + problem.Below(9) - 4));
  return leaves;
}

// Pinned rather than the defaults, so that the counters move only when the backend's passes change (not
// when a default does): each leaf becomes the new root, no optimiser. With the leaves in variable order that
// chain keeps the locality (a node passes up the ~9 variables around its position), so every QR is small;
// weight-balanced insertion scatters neighbours and stacks ~1400 variables at the root. The middle step's
// dirty path is then half the chain: many small node updates, the backend's passes at scale.
TreemapOptions Pinned() {
  TreemapOptions options;
  options.insertion = TreemapOptions::Insertion::kNewRoot;
  options.optimize = false;
  return options;
}

Treemap Build(const std::vector<TreemapLeaf>& leaves) {
  Treemap tree(Pinned());
  for (const TreemapLeaf& leaf : leaves) tree.AddLeaf(leaf);
  return tree;
}

// The counters of one untimed run of `work` on `tree`: the work it does and the tree after it
// (ReportTreemap), and its allocations.
template <class Work>
void ReportCountedRun(benchmark::State& state, Treemap& tree, Work work) {
  const TreemapStats before = tree.stats();
  AllocationCounts allocations;
  {
    AllocationScope scope;
    work();
    allocations = scope.counts();
  }
  ReportTreemap(state, before, tree.stats());
  ReportAllocations(state, allocations);
}

void BM_TreemapBuild(benchmark::State& state) {
  const std::vector<TreemapLeaf> leaves = Leaves(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    Treemap tree = Build(leaves);
    benchmark::DoNotOptimize(tree.Estimate().data());
  }
  Treemap tree(Pinned());  // empty: its counters are zero
  ReportCountedRun(state, tree, [&] {
    tree = Build(leaves);
    tree.Estimate();
  });
}
BENCHMARK(BM_TreemapBuild)->ArgName("variables")->Arg(1500)->Unit(benchmark::kMillisecond);

void BM_TreemapStep(benchmark::State& state) {
  const int variables = static_cast<int>(state.range(0));
  Treemap base = Build(Leaves(variables));
  base.Estimate();
  const TreemapLeaf leaf = MiddleMeasurements(variables, 1).front();
  // Every timed step starts from the same built tree (copied untimed), so that each one does the same work
  // and the time does not depend on how many iterations the run makes.
  Treemap tree = base;
  for (auto _ : state) {
    state.PauseTiming();
    tree = base;
    state.ResumeTiming();
    tree.AddLeaf(leaf);
    tree.Update();
    benchmark::DoNotOptimize(tree.Estimate(leaf.variables));
  }
  tree = base;
  ReportCountedRun(state, tree, [&] {
    tree.AddLeaf(leaf);
    tree.Update();
    tree.Estimate(leaf.variables);
  });
}
BENCHMARK(BM_TreemapStep)->ArgName("variables")->Arg(1500)->Unit(benchmark::kMicrosecond);

void BM_TreemapFullEstimate(benchmark::State& state) {
  Treemap tree = Build(Leaves(static_cast<int>(state.range(0))));
  tree.Update();
  for (auto _ : state) benchmark::DoNotOptimize(tree.Estimate().data());
  ReportCountedRun(state, tree, [&] { tree.Estimate(); });
}
BENCHMARK(BM_TreemapFullEstimate)->ArgName("variables")->Arg(1500)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace loopbench::bench
