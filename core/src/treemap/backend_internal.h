#pragma once

// Treemap's internals behind loopbench/treemap/backend.h (pimpl): the nodes with their lists and factors,
// the optimiser's state and the scratch space. Treemap forwards every public call to the method of the same
// name here (backend_public.cc); backend.h documents them. Only core/src/treemap/backend*.cc include this.

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <utility>
#include <vector>

#include "loopbench/treemap/backend.h"
#include "treemap/chunked_vector.h"

namespace loopbench {

// The clock of TreemapWork's parts: the steady clock, which the vDSO reads without a system call (this
// thread's CPU clock is a system call here, a few per cent of a million-loop run at these call rates).
struct WorkClock {
  using time_point = double;
  static double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }
};
inline double SecondsSince(double t0) { return WorkClock::now() - t0; }

// The leaf count a passed list (sorted by variable) gives a variable; 0 when it does not pass it.
inline int PassedCount(const std::vector<std::pair<int, int>>& passed, int variable) {
  auto it = std::lower_bound(passed.begin(), passed.end(), std::make_pair(variable, 0));
  return it != passed.end() && it->first == variable ? it->second : 0;
}

// The column a (variable, column) list sorted by variable gives a variable it holds.
inline int ColumnOf(const std::vector<std::pair<int, int>>& columns, int variable) {
  return std::lower_bound(columns.begin(), columns.end(), std::make_pair(variable, 0))->second;
}

class Treemap::Impl {
 public:
  // owner: the Treemap handed to Options::sparsification (kept current by Treemap's copies and moves).
  Impl(const TreemapOptions& options, Treemap* owner) : options_(options), owner_(owner) {}
  void set_owner(Treemap* owner) { owner_ = owner; }

  int AddLeaf(TreemapLeaf leaf, bool integrable);
  void UpdateLeaf(int id, TreemapLeaf leaf);
  void RemoveLeaf(int id);
  void Reserve(int variables, int leaves);
  void SetMarginalizable(int variable);
  void SetSettled(int variable);
  void SetIntegrable(int leaf_id, bool integrable);
  int JoinSubtree(int node);
  bool SparsifyOut(const std::vector<int>& variables);
  void Optimize();
  void Update();
  Eigen::VectorXd Estimate();
  int EstimateInto(std::span<double> x);
  std::vector<double> Estimate(const std::vector<int>& variables);
  int EstimateInto(const std::vector<int>& variables, std::span<double> x);
  double MinimumCost();

  TreemapStats stats() const;
  TreemapWork work() const;
  int leaf_count() const { return leaves_; }
  int leaf_id_bound() const { return static_cast<int>(leaf_node_.size()); }
  bool HasLeaf(int id) const;
  const TreemapLeaf& leaf(int id) const;
  const std::vector<int>& LeafVariables(int id) const;
  int UseCount(int variable) const;
  int root() const { return root_; }
  int LeafNode(int leaf_id) const;
  int Parent(int node) const;
  std::pair<int, int> Children(int node) const;
  int EliminationNode(int variable) const;
  int Depth(int node) const;
  std::vector<int> LeafIds() const;
  std::vector<int> LeavesUsing(int variable) const;
  double WorstCaseCost(int node = -1) const;

 private:
  // An upper-trapezoidal matrix (entries below the diagonal zero) stored row by row from the diagonal on:
  // row i holds columns i .. cols - 1. Half the memory of a dense triangle. The tree's Options::storage
  // decides the precision: kDouble keeps one entry per slot of `values` (read them through Row()), kFloat
  // two floats per slot, copied in and out bytewise (Assign(), Unpack()), so that the record's size is the
  // same either way.
  struct PackedUpper {
    int rows = 0, cols = 0;
    std::vector<double> values;
    // (i, j) for j >= i; double storage only.
    const double* Row(int i) const { return values.data() + Offset(i) - i; }
    double* Row(int i) { return values.data() + Offset(i) - i; }
    std::size_t Offset(int i) const {
      return static_cast<std::size_t>(i) * static_cast<std::size_t>(cols) -
             static_cast<std::size_t>(i) * static_cast<std::size_t>(i - 1) / 2;
    }
    std::size_t Entries() const { return Offset(rows); }
    // The upper part of m (m.rows() <= m.cols()), rounded to float when `single`.
    void Assign(const Eigen::Ref<const Eigen::MatrixXd>& m, bool single);
    // The entries as doubles in packed order (Row()'s layout from `out`): the stored values themselves
    // (double storage, `out` untouched) or widened into `out`, resized as needed (float storage).
    const double* Unpack(bool single, std::vector<double>* out) const;
  };

  struct Node {
    int parent = -1;
    int child[2] = {-1, -1};
    int leaf_id = -1;  // >= 0 for a leaf
    int leaf_count = 0;
    bool integrable = true;     // leaves: CAN_BE_INTEGRATED
    bool queued = false;        // waiting in the optimiser's FIFO (IS_OPTIMIZED clear, §1.8)
    bool locked = false;        // moved in the current KL run (CAN_BE_MOVED clear)
    bool lists_valid = false;   // eliminated / passed (bookkeeping, §1.3)
    bool factor_valid = false;  // conditional / marginal (QR, §1.4)
    // Leaves whose rows are a triangle [R | d] from a join or sparsification (Marginalize) hold the same
    // information as their factor: once factored (and integrable) their a and b are freed (`released`) and
    // rebuilt from the factor when read (LeafRows, §1.13). `rebuilt`: LeafRows refilled them through the
    // const leaf(); the next Update() frees them again while the factor is still valid.
    bool compact = false;
    mutable bool released = false;
    mutable bool rebuilt = false;
    mutable TreemapLeaf leaf;     // rows empty while released; variables in the factor's column order then
    std::vector<int> eliminated;  // column order
    std::vector<std::pair<int, int>> passed;  // (variable, leaf count in this subtree), sorted by id
    int stacked_variables = 0;
    double update_cost = 0.0;  // c(stacked_variables)
    double worst_cost = 0.0;   // update_cost + max over the children's worst_cost (§1.3)
    PackedUpper conditional;   // [R_ee R_ep | d_e], eliminated.size() rows when full rank
    PackedUpper marginal;      // [R_pp | d_p] over the passed variables in sorted order
    bool full_rank = false;    // the conditional passed the rank test when it was factorised (§4)
    bool IsLeaf() const { return leaf_id >= 0; }
  };

  // A subtree move (§1.8): s and its parent p left (grand, side_p), p was re-inserted above another node.
  struct Move {
    int s, p, sib, side_s, grand, side_p;
  };
  // Leaf s joined with leaf d, and the worst-case cost that gives.
  struct Candidate {
    int s = -1, d = -1;
    double cost = std::numeric_limits<double>::infinity();
  };

  int NewNode();
  void FreeNode(int node);
  void Insert(int leaf_node);
  void Detach(int leaf_node);
  void Invalidate(int node);
  void ChangeVariables(int leaf_node, const std::vector<int>& old_vars, const std::vector<int>& new_vars);
  int DescendToElimination(int variable, int from, int new_total) const;
  void DirtyPostOrder(bool Node::*valid, int from, std::vector<int>* order);
  void RefreshLists();
  void ComputeLists(int node);
  void Factorize(int node);
  const TreemapLeaf& LeafRows(int node) const;  // the leaf's rows, rebuilt from its factor if released
  void ReleaseRows(int node);                   // after Factorize: free a compact leaf's rows
  void ReleaseRebuilt();                        // free again the rows leaf() rebuilt
  bool ConditionalFullRank(const PackedUpper& conditional, int eliminated);
  void InvalidateLists(int node);
  Move MoveSubtree(int s, int d);
  void UndoMove(const Move& m);
  void Link(int parent, int side, int child);
  void AddLeafCount(int from, int delta);
  double TryMove(int s, int d, int lca, double* join_cost = nullptr);
  void RefreshListsSaving();
  void RestoreLists();
  bool BestMove(int lca, int* s, int* d, double* cost, Candidate* join);
  void PlaceNewLeaf(int leaf_node);
  bool KlRun(int lca);
  bool Joinable(int a, int b) const;
  bool Absorbs(int a, int b) const;
  std::vector<int> Holders(const std::vector<int>& variables) const;
  void AddHolders(int s, std::vector<int>* partners) const;
  std::vector<int> KeptVariables(int leaf_node) const;
  bool HeldByAnotherLeaf(const std::vector<int>& variables, int a, int b) const;
  bool KeepsSettledCouplings(int a, int b) const;
  int JoinedVariables(int node) const;
  double JoinedLeafCost(int node) const;
  double WorstCostWith(int node, double worst, int top) const;
  std::vector<int> JoinPartners(int s) const;
  double JoinGain(int s, int d);
  void JoinLeaves(int s, int d);
  bool TryJoin(int node);
  int ReplaceByLeaf(int node, TreemapLeaf leaf);
  void Enqueue(int node);
  void BackSubstitute(int node, double* x, std::vector<double>* rhs, std::vector<double>* widened) const;
  void SolvePaths(const std::vector<int>& variables, double* x, std::vector<std::pair<int, double>>* undo);
  bool single() const { return options_.storage == TreemapOptions::Storage::kFloat; }
  void CountMemory(TreemapStats* stats) const;  // the byte fields (backend_memory.cc)
  void EnsureVariable(int variable);

  TreemapOptions options_;
  ChunkedVector<Node> nodes_;  // growing never moves a node
  std::vector<int> free_nodes_;
  int root_ = -1;
  int leaves_ = 0;
  std::vector<int> leaf_node_;        // leaf id -> node index, -1 once removed
  std::vector<int> total_;            // variable -> number of leaves using it
  std::vector<int> elim_node_;        // variable -> node that eliminates it
  std::vector<char> marginalizable_;  // variable -> may be dropped by a join
  std::vector<char> settled_;         // variable -> SetSettled (empty until the first call)
  std::vector<char> mark_;            // per-node scratch, all zero between calls
  std::deque<int> queue_;             // nodes to optimise, FIFO
  std::vector<int> touched_;          // nodes whose lists were recomputed while recording_
  Eigen::VectorXd scratch_;           // selective Estimate()'s back-substitution values
  // Selective EstimateInto: the entries the paths overwrote with their old values, and the asked-for values.
  std::vector<std::pair<int, double>> scratch_undo_;
  std::vector<double> scratch_values_;
  std::vector<int> scratch_eliminated_;  // ComputeLists: eliminated variables only the second child passes
  // Factorize, JoinSubtree: (variable, column) of the stack, sorted by variable; a child's passed columns.
  // A stack holds a few hundred variables at most, so a binary search beats an array over every variable
  // id ever used (13 M at the million loop's end).
  std::vector<std::pair<int, int>> scratch_columns_;
  std::vector<std::pair<int, int>> scratch_eliminated_columns_;
  std::vector<int> scratch_child_column_;
  std::vector<int> scratch_order_;       // Update, RefreshLists: the dirty nodes, children first
  std::vector<int> scratch_stack_;       // DirtyPostOrder's walk
  std::vector<double> scratch_widened_;  // Factorize: a child's float-stored marginal as doubles
  mutable std::vector<int> rebuilt_;     // nodes whose released rows leaf() rebuilt (Node::rebuilt)
  // A tentative move's overwritten lists (ComputeLists swaps them out while saving_), put back by
  // RestoreLists() when the move is undone instead of being recomputed. Entries are reused across moves.
  struct SavedLists {
    int node = -1;
    std::vector<int> eliminated;
    std::vector<std::pair<int, int>> passed;
    int stacked_variables = 0;
    double update_cost = 0.0, worst_cost = 0.0;
  };
  std::vector<SavedLists> saved_;
  size_t saved_count_ = 0;
  bool saving_ = false;
  bool recording_ = false;
  bool evaluating_ = false;  // tentative moves: no queueing
  int scope_ = -1;           // during a KL run: its lca, above which bookkeeping is left alone
  std::int64_t list_updates_ = 0;
  double bookkeeping_spent_ = 0.0;  // modelled seconds of list recomputation since construction
  std::int64_t kl_runs_ = 0, moves_ = 0, joins_ = 0, marginalized_ = 0, sparsified_ = 0, splits_refused_ = 0;
  std::int64_t qr_count_ = 0;
  std::int64_t back_substitutions_ = 0;
  TreemapWork work_;  // the clocked parts and the budgets; work() adds the counters
  Treemap* owner_;
};

}  // namespace loopbench
