#pragma once

// The generic treemap backend (Frese 2006): incremental linear least squares on a binary tree whose leaves
// hold whitened linearised measurements [A | b] over scalar variable ids (docs/treemap.md §1.1-§1.2).
// Bookkeeping (where each variable is eliminated, what a change invalidates; §1.3, §1.6) is refreshed after
// every change and costs no floating point; QRs run only in Update(), the upward pass (§1.4). Estimate() is
// the downward pass, full or selective (§1.5); Optimize() the tree partitioning optimiser (§1.7, §1.8);
// JoinSubtree() and SparsifyOut() the approximations (§1.9, §1.10), the latter offered to the driver through
// Options::sparsification. Unlike the original: double arithmetic (factors stored in single precision only
// with Options::storage, §4), and leaves are removable.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "loopbench/treemap/cost_model.h"

namespace loopbench {

// One leaf: a whitened linearised measurement, ||a x_variables - b||^2. Variable ids are distinct and
// non-negative; a.cols() == variables.size(), b.size() == a.rows().
struct TreemapLeaf {
  std::vector<int> variables;
  Eigen::MatrixXd a;
  Eigen::VectorXd b;
};

class Treemap;

struct TreemapOptions {
  enum class Insertion {
    // Descend from the root into the child with fewer leaves and pair the new leaf with the leaf reached:
    // the tree stays weight-balanced (height about log2(leaves)) but ignores which variables are shared.
    kBalanced,
    // A new root over the old root and the new leaf (docs/treemap.md §1.7 step 1, before the optimiser moves
    // it): a chain of height = leaves - 1.
    kNewRoot,
    // kNewRoot, then the leaf moved above the node, among those sharing a variable with it, that gives the
    // lowest worst-case cost (§1.7; a greedy descent into the child sharing more variables).
    kOptimal,
  };
  Insertion insertion = Insertion::kOptimal;
  // Run Optimize() after every AddLeaf().
  bool optimize = true;
  TreemapCostModel cost;
  // Optimize(): non-improving moves allowed in one Kernighan-Lin run before it gives up (§1.8).
  int max_unsuccessful_moves = 3;
  // Optimize(): keep running KL runs while the modelled cost spent in this call stays below
  // budget_factor x the root's worst-case cost (§1.8, optimizeFullRuns).
  double budget_factor = 2.0;
  // The optimiser weighs joining two integrable leaves (a leaf with its sibling, or with a leaf elsewhere
  // that shares a variable, moved beside it) like a move, and takes a join only when it lowers the
  // worst-case cost (§1.9). The joined leaf is priced at join_factor x the cost model of its variables
  // (the original's JOINFACTOR); above 1 joins are rarer. Off: leaves are joined only by JoinSubtree().
  bool join = true;
  double join_factor = 1.0;
  // How the node factors (the conditionals and marginals of §1.4) are stored. kFloat rounds them to single
  // precision when a QR stores them (half the bytes, as the original's packed R); every QR, back-substitution
  // and estimate still computes in double from the widened values, and a node's rank test then allows for
  // the rounding (§4). Leaf rows stay double. docs/treemap.md §1.13.
  enum class Storage { kDouble, kFloat };
  Storage storage = Storage::kDouble;
  // Called at the end of Optimize() with the variables eliminated at the nodes the optimiser finished
  // with in that call (IS_OPTIMIZED, §1.10); the driver may call SparsifyOut() on some of them.
  std::function<void(Treemap&, const std::vector<int>& candidates)> sparsification;
};

struct TreemapStats {
  int leaves = 0;
  int nodes = 0;
  int height = 0;                       // edges on the longest root-to-leaf path (a single leaf: 0)
  int largest_node = 0;                 // most variables stacked at one node (the N of the cost model, §1.3)
  int largest_passed = 0;               // most variables passed up by one node (the "k" of the complexity)
  std::int64_t qr_count = 0;            // node QRs since construction (deterministic work counter)
  std::int64_t back_substitutions = 0;  // nodes visited by Estimate() since construction
  double worst_case_cost = 0.0;         // modelled seconds of the root's worst leaf-to-root path (§1.3)
  std::int64_t list_updates = 0;        // node bookkeeping recomputations (the optimiser's work counter)
  std::int64_t kl_runs = 0;             // Optimize(): Kernighan-Lin runs since construction
  std::int64_t moves = 0;               // subtree moves kept
  std::int64_t joins = 0;               // JoinSubtree() calls (including the optimiser's)
  std::int64_t marginalized = 0;        // variables dropped for good by joins
  std::int64_t sparsified = 0;          // variables split and dropped by SparsifyOut()
  std::int64_t splits_refused = 0;      // SparsifyOut() calls refused: the split would have lost rank
  // Bytes held by the tree, by part (docs/treemap.md §1.13); memory_bytes is the sum of the four.
  std::size_t memory_bytes = 0;
  std::size_t leaf_bytes = 0;         // the leaves' [A | b] and variable lists
  std::size_t conditional_bytes = 0;  // packed conditionals [R_ee R_ep | d_e]
  std::size_t marginal_bytes = 0;     // packed marginals [R_pp | d_p]
  // Node records (free ones included), eliminated and passed lists, the per-variable and per-leaf arrays,
  // the optimiser's and the passes' scratch.
  std::size_t bookkeeping_bytes = 0;
  // Not in memory_bytes: allocated but unused capacity (the node array's and the lists' spare room).
  std::size_t spare_capacity_bytes = 0;
};

// Where the backend's time went since construction, by part (steady-clock seconds; on an idle machine the
// thread's CPU time), beside the optimiser's modelled spending and its budget. O(1) to read, so a driver
// can take the difference around each step (docs/treemap.md §1.8, "what a step spends").
struct TreemapWork {
  double insert_seconds = 0;    // AddLeaf: the insertion search (joins taken there included)
  double kl_seconds = 0;        // Optimize: Kernighan-Lin runs
  double join_seconds = 0;      // Optimize: TryJoin (the partner search and the join's QR)
  double sparsify_seconds = 0;  // Optimize: the sparsification hook (the driver's rule and SparsifyOut)
  double modelled_seconds = 0;  // the optimiser's modelled spending: list recomputations and join QRs
  double budget_seconds = 0;    // sum of the budgets Optimize() was given (budget_factor x worst-case cost)
  std::int64_t list_updates = 0;
  std::int64_t kl_runs = 0;
  std::int64_t joins = 0;

  // Part by part difference, for the work done between two readings.
  TreemapWork Since(const TreemapWork& before) const;
};

class Treemap {
 public:
  explicit Treemap(const TreemapOptions& options = {});
  ~Treemap();
  Treemap(const Treemap& other);
  Treemap& operator=(const Treemap& other);
  // A moved-from Treemap may only be assigned to or destroyed.
  Treemap(Treemap&& other) noexcept;
  Treemap& operator=(Treemap&& other) noexcept;

  // Returns the leaf id (ids are never reused). Throws std::invalid_argument on a malformed leaf. A leaf
  // added integrable may be joined at once, while it is placed: its id is then gone on return.
  int AddLeaf(TreemapLeaf leaf, bool integrable = true);
  // Replaces a leaf's rows and variables in place (relinearisation, rotation). Throws std::out_of_range on
  // an unknown id, std::invalid_argument on a malformed leaf. A joined leaf given at most one row more
  // than its columns keeps its rows freed once factored (§1.13).
  void UpdateLeaf(int id, TreemapLeaf leaf);
  void RemoveLeaf(int id);
  // Room for variable ids below `variables` and for `leaves` leaf ids (as std::vector::reserve; optional,
  // never shrinks). The per-variable arrays otherwise grow by doubling, and each doubling copies them whole:
  // a pause of tens of milliseconds in one step at a few million variables.
  void Reserve(int variables, int leaves);

  // A variable that a join may drop for good once no leaf outside the joined subtree uses it (an old
  // pose; CAN_BE_MARGINALIZED_OUT, §1.2). Permanent.
  void SetMarginalizable(int variable);
  // A variable whose couplings are settled (a landmark the map has held for a while, docs/treemap.md §1.9):
  // the optimiser's joins no longer spread it into a leaf that does not hold it, unless another leaf
  // already holds all of the pair's kept variables or no other integrable leaf uses it. Permanent; without
  // settled variables the joins are unrestricted.
  void SetSettled(int variable);
  // Whether a leaf may be joined (CAN_BE_INTEGRATED; the driver clears it inside its relinearisation
  // window). New leaves are integrable.
  void SetIntegrable(int leaf_id, bool integrable);
  // Collapses every leaf below `node` into one new integrable leaf (all must be integrable; throws
  // std::invalid_argument otherwise) and drops the marginalisable variables no other leaf uses. Returns
  // the new leaf's id; the old ids are gone. The dropped variables' estimates become NaN.
  int JoinSubtree(int node);
  // Splits each variable into one private copy per leaf using it and marginalises every copy inside its
  // leaf (information between the leaves through that variable is lost, §1.10). All those leaves must be
  // integrable (throws std::invalid_argument otherwise). The variables' estimates become NaN. Returns
  // false, changing nothing, where what those leaves say about their other variables would lose rank (a
  // local test: what the rest of the tree says about them is not counted), so a split never leaves a
  // variable undetermined.
  bool SparsifyOut(const std::vector<int>& variables);
  // Kernighan-Lin runs within the budget (§1.8). Never raises the root's worst-case cost.
  void Optimize();

  // The lazy upward pass: QRs every dirty node, children first.
  void Update();
  // Least-squares estimate of every variable, indexed by id (size = largest id ever used + 1; ids no leaf
  // uses are NaN). Runs Update() first. Throws std::range_error if an eliminated block is rank deficient
  // (some variable is not determined, or not in double precision, §4).
  Eigen::VectorXd Estimate();
  // The same estimate written into `x` (indexed by id, at least as large as Estimate()'s), in place: entries
  // no leaf uses are left as they are. Returns how many were written. Throws std::invalid_argument when `x`
  // is too small, and as Estimate(). A caller that keeps `x` does not allocate an array over every id ever
  // used on each call: at the million loop's 13 M ids, faulting in that fresh array cost more than the walk.
  int EstimateInto(std::span<double> x);
  // Only the given variables (values in the same order), back-substituting only the nodes on their
  // elimination nodes' root paths. Throws std::out_of_range for a variable no leaf uses.
  std::vector<double> Estimate(const std::vector<int>& variables);
  // The same values written into `x` at their ids (at least as large as Estimate()'s), every other entry
  // left as it was; returns how many were written. The back-substitution uses `x` for the values along the
  // paths and puts back the ones not asked for, so the tree keeps no array over every id ever used for it.
  // Throws as Estimate(variables), and std::invalid_argument when `x` is too small; `x` is then unchanged.
  int EstimateInto(const std::vector<int>& variables, std::span<double> x);
  // ||A x - b||^2 at the optimum, from the residual rows the root keeps. Runs Update() first.
  double MinimumCost();

  TreemapStats stats() const;  // walks the tree: O(nodes)
  TreemapWork work() const;    // O(1)
  int leaf_count() const;
  // Every leaf id ever given out is below this (ids are never reused; joins give out new ones).
  int leaf_id_bound() const;
  bool HasLeaf(int id) const;
  // A joined leaf's rows are rebuilt from its node's factor on this call (docs/treemap.md §1.13); the
  // reference is valid until the tree next changes.
  const TreemapLeaf& leaf(int id) const;
  // Its variables only, without rebuilding any rows (the same list as leaf(id).variables).
  const std::vector<int>& LeafVariables(int id) const;
  // Number of leaves using a variable (0 for an unknown id).
  int UseCount(int variable) const;

  // Read-only tree inspection, by node index (indices of removed nodes are reused). -1 means none.
  int root() const;
  int LeafNode(int leaf_id) const;
  int Parent(int node) const;
  std::pair<int, int> Children(int node) const;
  int EliminationNode(int variable) const;  // -1 for a variable no leaf uses
  int Depth(int node) const;
  std::vector<int> LeafIds() const;                  // live leaves in increasing id order
  std::vector<int> LeavesUsing(int variable) const;  // leaf ids, increasing; empty for an unknown id
  // Modelled worst-case update cost of a node's subtree (§1.3); of the root when node < 0.
  double WorstCaseCost(int node = -1) const;

  // The tree's nodes, lists, factors and scratch space (core/src/treemap/backend_internal.h).
  class Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace loopbench
