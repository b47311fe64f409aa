#pragma once

// The 2-D SLAM driver on top of the treemap backend (docs/treemap.md §1.11, §1.12, §2): it owns the SLAM
// meaning (poses, landmarks, measurements, linearisation points, which variables may be dropped) and feeds
// the backend one leaf per robot step. One class covers the original's TmSlamDriver2DL (landmarks with
// odometry: marginalize_poses and sparsify on) and TmSlamDriver2DP (pose graphs: marginalize_poses off,
// the step's links in one leaf that takes part in the window) (§1.12). Differences from the original, on
// purpose: g2o's errors (treemap/linearize.h), the first pose's prior in the first step's leaf (§4), and
// relinearisation of the newest `window` leaves every step, and optionally of drifted leaves (§1.11). Per
// step: new variables, first linearisation, Update(), a selective estimate of the level and window (§1.5).

#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include "loopbench/geometry/se2.h"
#include "loopbench/model/step.h"
#include "loopbench/treemap/backend.h"

namespace loopbench {

struct Slam2DOptions {
  // The backend's options. The driver calls Optimize() itself (see `optimize`) and installs its own
  // sparsification hook, so backend.optimize and backend.sparsification are ignored; backend.join holds
  // only with marginalize_poses.
  TreemapOptions backend;
  bool optimize = true;  // Treemap::Optimize() after every AddLeaf (part of the step's bookkeeping)
  // Prior on the first pose (the 1 M test's diag(1e-4, 1e-4, 1e-4)).
  Matrix3 first_pose_covariance = 1e-4 * Matrix3::Identity();
  int window = 3;  // newest leaves kept relinearisable (nrOfNonlinearLeaves)
  // Poses may be dropped for good by joins once nothing else uses them (CAN_BE_MARGINALIZED_OUT). A link to
  // a dropped pose is then an error, so keep this off for pose graphs with loop closures.
  bool marginalize_poses = true;
  // Pose sparsification (§1.10) from the backend's hook. Needs Treemap::SparsifyOut.
  bool sparsify = false;
  double sparsification_distance = 4.0;  // m of odometric path behind the current pose
  // Revisits keep the map's couplings (docs/treemap.md §1.9; needs sparsify). A landmark first seen
  // settle_steps steps ago is settled (Treemap::SetSettled). A step that sees only settled landmarks, all in
  // leaves outside the window, keeps only its observations of the landmarks of the leaf holding most of
  // them (at least two), and drops its links when that leaf lacks a landmark the last such step kept.
  // Loses those measurements.
  bool filter_revisits = false;
  int settle_steps = 1000;
  enum class StepEstimate {
    kLevel,   // the current level's variables and the window's (every variable when only level 0 is used)
    kWindow,  // the window's variables only
  };
  StepEstimate step_estimate = StepEstimate::kLevel;
  // Keep the raw measurements of leaves outside the window, so that RelinearizeAll() can relinearise them.
  bool keep_measurements = true;
  // Fluid relinearisation (docs/treemap.md §1.11), 0 = off: before each step's Update, every leaf whose raw
  // measurements are still held and one of whose variables' estimate is more than this (m or rad) from that
  // leaf's linearisation point is relinearised at the current estimate.
  double relinearize_threshold = 0.0;
  // The same round triggered by the leaf's linearisation error instead (0 = off): a held leaf is
  // relinearised when LinearizationError() > this, the squared whitened distance
  // between its measurements' residuals and the frozen linear model of them. relinearize_threshold then
  // only spaces the checks: a leaf's error is evaluated once its variables moved more than that (m or rad)
  // since its last check or linearisation (0: whenever they moved).
  double relinearize_error = 0.0;
  // With relinearize_error: a held leaf is relinearised anyway once one of its variables is more than this
  // (m or rad) from its linearisation point, so that a soft mode the error does not see still moves the
  // leaves (0: no such bound).
  double relinearize_max_drift = 0.0;
  // At most this many such leaves a step, the most drifted (or erroneous) first; the rest wait for the next
  // (0: no cap).
  int relinearize_max_leaves = 0;
  // Rounds a step may take: after the step's estimate, while the last round relinearised a leaf and fewer
  // than this many ran, another round, Update and estimate (Gauss-Newton iterations of the drifted leaves
  // within the step). 1: one round a step.
  int relinearize_rounds = 1;
  bool fluid() const { return relinearize_threshold > 0 || relinearize_error > 0; }
  // Exact rotation of joined leaves (docs/treemap.md §1.11), 0 = off: before each step's Update, a joined or
  // sparsified leaf (no raw measurements left) whose positions' current estimates are rotated by more than
  // this (rad; least-squares fit) from where it was formed is re-expressed at the rotated point, which is
  // exact for its relative measurements. The gauge prior then gets a leaf of its own that is never joined
  // (when the first step observes nothing, the prior stays in its leaf and no leaf is rotated).
  double rotate_joined_threshold = 0.0;
  // At most this many rotations a step, the most turned first; the rest wait for later steps (0: no cap).
  int rotate_max_leaves = 0;
  // At most this many joined leaves fitted a step, taken in turn by leaf id from where the last step
  // stopped, so that a step's checks are bounded on any map (0: every joined leaf, every step).
  int rotate_checks_per_step = 0;
  // Record the backend's tree statistics (height, largest node, memory, worst-case cost) after every step.
  // Costs a walk over the tree, outside the timed parts: O(n) per step, so off for the million-landmark run.
  bool record_tree_stats = true;
  // Keep every step's record in trace(). Off: only the last step's record is kept (long runs aggregate it
  // themselves).
  bool keep_trace = true;

  bool IsValid(std::string* error) const;
};

// One row of the per-step trace. Times are steady-clock seconds.
struct Slam2DStepRecord {
  int step = 0;
  int pose = 0;
  int level = 0;
  int leaves = 0;                  // live leaves after the step
  int estimated_variables = 0;     // scalar variables the step's estimate computed
  double bookkeeping_seconds = 0;  // linearising the new leaf, AddLeaf, Optimize (incl. sparsification)
  double relinearize_seconds = 0;  // UpdateLeaf on the window and on drifted leaves
  int drift_relinearized = 0;      // leaves outside the window relinearised by the fluid policy
  int rotated_leaves = 0;          // joined leaves rotated (rotate_joined_threshold)
  int rotation_fits = 0;           // joined leaves fitted for their rotation (rotate_checks_per_step)
  double update_seconds = 0;       // Treemap::Update (the QRs)
  double estimate_seconds = 0;     // Treemap::Estimate (back-substitution)
  TreemapWork work;                // the backend's parts of bookkeeping_seconds in this step
  // Tree after the step (record_tree_stats; zero otherwise).
  int height = 0;
  int largest_node = 0;
  std::size_t memory_bytes = 0;
  double worst_case_cost = 0;  // modelled seconds (TreemapCostModel)

  double total_seconds() const {
    return bookkeeping_seconds + relinearize_seconds + update_seconds + estimate_seconds;
  }
};

struct Slam2DStats {
  int steps = 0;
  int poses = 0;
  int landmarks = 0;
  int links = 0;
  int observations = 0;
  std::int64_t relinearizations = 0;        // UpdateLeaf calls
  std::int64_t drift_relinearizations = 0;  // of which by the fluid policy (threshold or error)
  std::int64_t drift_checks = 0;            // held leaves whose drift the fluid policy examined
  std::int64_t rotated_leaves = 0;          // joined leaves rotated (rotate_joined_threshold)
  int dropped_poses = 0;                    // no leaf uses them any more (marginalised or sparsified)
  int sparsified_poses = 0;
  std::int64_t revisit_observations_dropped = 0;  // filter_revisits
  std::int64_t revisit_links_dropped = 0;
  TreemapStats backend;
};

class Slam2DDriver {
 public:
  // Throws std::invalid_argument when !options.IsValid().
  explicit Slam2DDriver(const Slam2DOptions& options = {});
  Slam2DDriver(const Slam2DDriver&) = delete;  // the backend's hook points at this driver
  Slam2DDriver& operator=(const Slam2DDriver&) = delete;

  // Adds one robot step (one leaf) and updates the estimate. Throws std::invalid_argument when the pose is
  // not new, a link does not join it to a known pose that is still represented, an observation's landmark
  // id is negative, or (first step) links are given / (later steps) none are.
  const Slam2DStepRecord& Step(const loopbench::Step& step);

  // Room for this many poses and landmarks in all (optional; as std::vector::reserve, see
  // Treemap::Reserve): a run that knows its size has no step pay for growing the per-variable arrays.
  void Reserve(int poses, int landmarks);

  // Full estimate of every variable still represented (the "full estimate" of §3b). Returns the count.
  int EstimateAll();
  // Selective estimate of one level's variables (§1.5 onlyUpdateLevel).
  void EstimateLevel(int level);
  // One Gauss-Newton relinearisation: every leaf whose raw measurements are still held (not joined, and
  // inside the window or keep_measurements) is relinearised at the current estimates. Call EstimateAll()
  // before (so that the linearisation point is the current full estimate) and after. Returns the count.
  int RelinearizeAll();
  // The fluid policy's round (Step() runs it when options().fluid()): every leaf whose raw measurements are
  // still held and one of whose variables' estimate is more than relinearize_threshold from the leaf's
  // linearisation point (or, with relinearize_error, whose LinearizationError() exceeds it) is relinearised
  // at the current estimate. Only the leaves whose variables' estimates moved, since the leaf was last
  // examined, more than the leaf's margin to its bounds are examined (stats().drift_checks). Call
  // Treemap::Update() and an estimate after it. Returns the count.
  int RelinearizeDrifted();
  // e(x) = || r(x) - (r(x0) + J (x - x0)) ||^2 over the leaf's whitened rows at the current estimates x: r
  // the whitened residual of its raw measurements, x0 and J the point and Jacobian its rows were built at
  // (so r(x0) + J (x - x0) = A x - b). 0 right after a (re)linearisation. Throws std::out_of_range unless
  // the leaf is live and its raw measurements are held.
  double LinearizationError(int leaf_id) const;

  // The sparsification rule (§1.10) for one pose: still represented, at least sparsification_distance of
  // odometric path behind the newest pose, every leaf using it outside the window, and every pair of those
  // leaves sharing at least 2 landmarks.
  bool CanSparsify(int pose) const;

  bool HasPose(int pose) const;
  // Last estimate the driver saw; for a dropped pose that is from before it was dropped.
  SE2 PoseEstimate(int pose) const;
  bool PoseDropped(int pose) const;  // true: no leaf uses it any more, PoseEstimate is frozen
  bool HasLandmark(int landmark) const;
  Vector2 LandmarkEstimate(int landmark) const;
  // First of the scalar backend ids of a pose (x, y, theta) or landmark (x, y); -1 when unknown.
  int PoseVariable(int pose) const;
  int LandmarkVariable(int landmark) const;
  // Odometric path length from the first pose.
  double PathLength(int pose) const;

  // The backend's current leaves, in leaf id order (for the dense and Ceres oracles).
  std::vector<TreemapLeaf> Leaves() const;
  Treemap& treemap() { return treemap_; }
  const Treemap& treemap() const { return treemap_; }
  const std::vector<Slam2DStepRecord>& trace() const { return trace_; }  // empty unless keep_trace
  const Slam2DStepRecord& last_step() const { return last_; }
  Slam2DStats stats() const;
  const Slam2DOptions& options() const { return options_; }

 private:
  // The measurements of one leaf, kept for relinearisation (NonlinearLeaf).
  struct RawLeaf {
    int pose = 0;
    bool has_prior = false;
    SE2 prior_mean;
    std::vector<PoseEdge> links;
    std::vector<Observation> observations;
    // Linearisation point (options().fluid() only): the leaf's variables and their estimates then.
    std::vector<int> variables;
    std::vector<double> point;
    std::vector<double> checked;  // relinearize_error > 0: the estimates when the error was last checked
    // moved_ of each variable when the leaf was last examined, and how much further any one of them may
    // move before the leaf can be due (its drift grows by at most its variables' movement since).
    std::vector<double> moved_at;
    double margin = 0.0;  // infinite while it waits to be relinearised
    int examined = -1;    // the round that last examined it
  };

  void CheckStep(const loopbench::Step& step) const;
  int NewVariables(int count, int owner, int level);
  SE2 PoseAt(int pose) const;  // current stored estimate
  Vector2 LandmarkAt(int landmark) const;
  TreemapLeaf Linearize(const RawLeaf& raw) const;
  TreemapLeaf Relinearize(RawLeaf* raw);  // Linearize, recording the point when the policy is on
  // Largest |estimate - from| over the leaf's variables (from: its linearisation point or last check).
  double Drift(const RawLeaf& raw, const std::vector<double>& from) const;
  double LinearizationError(int leaf_id, const RawLeaf& raw) const;
  void WriteEstimate(int variable, double value);  // estimate_[variable] = value, noting the movement
  // Examines a held leaf once a round (ExamineLeaf), appending it to `drifted` when it is due.
  void ExamineDrift(int id, RawLeaf* raw, std::vector<std::pair<double, int>>* drifted);
  void ExamineLeaf(int id, RawLeaf* raw, std::vector<std::pair<double, int>>* drifted);
  static bool IsPoseOwner(int owner) { return owner % 2 == 0; }  // owner_: 2 pose id, 2 landmark id + 1
  void SetMargin(RawLeaf* raw, double margin);
  void ExamineOwner(int owner, std::vector<std::pair<double, int>>* drifted);
  std::vector<int> WindowVariables() const;
  int StepEstimate(int level);
  const std::vector<int>& LiveLevelVariables(int level);  // sorted, dropped ones pruned
  int EstimateVariables(std::vector<int> variables);
  int WriteEstimates(const std::vector<int>& variables);  // sorted, used ids: their estimates into estimate_
  std::vector<int> LandmarksOf(int leaf_id) const;
  void OnSparsificationCandidates(const std::vector<int>& candidates);
  void ForgetJoinedLeaves();
  // filter_revisits (slam2d_revisits.cc).
  void FilterRevisit(RawLeaf* raw);
  void SettleLandmarks();
  // rotate_joined_threshold (slam2d_rotation.cc).
  struct JoinedFrame {
    std::vector<int> xs;  // the first ids of the leaf's positions (x; y is the next id)
    std::vector<Vector2>
        point;              // where they were when first all estimated together, rotated with the leaf since
    bool anchored = false;  // point is set
  };
  int RotateJoinedLeaves(int* fitted);  // returns the leaves rotated; `fitted`: the leaves fitted
  void MarkFresh(const std::vector<int>& variables);  // just written by an estimate
  void DropUnused(JoinedFrame* frame) const;
  int AddGaugeLeaf(int pose_variable, const SE2& x, const SE2& mean);

  Slam2DOptions options_;
  Matrix3 prior_information_;
  Treemap treemap_;
  std::vector<int> pose_var_;      // pose id -> first scalar id, -1 unknown
  std::vector<int> landmark_var_;  // landmark id -> first scalar id, -1 unknown
  std::vector<int> owner_;         // scalar id -> 2 pose id (pose variables) or 2 landmark id + 1
  std::vector<double> estimate_;   // scalar id -> last estimate seen (theta unwrapped)
  std::vector<double> path_;       // pose id -> odometric path length
  std::map<int, std::vector<int>> level_vars_;  // level -> scalar ids (pruned of dropped ones lazily)
  std::unordered_map<int, RawLeaf> raw_;        // leaf id -> measurements
  std::deque<int> window_;                      // leaf ids, oldest first
  // options().fluid() only: owner id -> leaf ids with raw measurements (pruned lazily); scalar id -> the
  // distance its estimate has moved (the sum of every change written), and the value of that sum past which
  // a held leaf using it may have drifted enough to be examined.
  std::vector<std::vector<int>> owner_leaves_;
  std::vector<double> moved_;
  std::vector<double> trigger_;
  std::vector<int> due_owners_;  // owners with a variable past its trigger since the last round
  std::vector<char> owner_due_;  // owner id -> in due_owners_
  int round_ = 0;
  std::vector<int> pending_;           // drifted (or erroneous) leaves left over by relinearize_max_leaves
  std::map<int, JoinedFrame> joined_;  // rotate_joined_threshold: joined leaf id -> its frame
  int scanned_leaf_ids_ = 0;           // leaf ids below this were looked at for new joined leaves
  int rotation_cursor_ = 0;            // rotate_checks_per_step: the first leaf id the next step fits
  // rotate_joined_threshold: scalar id -> the step count when an estimate last wrote it (the previous
  // step's estimate and any made since carry counts_.steps - 1 while a step rotates).
  std::vector<int> fresh_;
  int gauge_leaf_ = -1;  // the prior's own leaf (rotate_joined_threshold)
  // filter_revisits: the landmarks the last filtered step kept (cleared by a step that sees a new one), and
  // the landmarks' first scalar ids not settled yet with the step that first saw them, oldest first.
  std::vector<int> revisit_points_;
  std::deque<std::pair<int, int>> unsettled_;
  int last_pose_ = -1;
  int next_var_ = 0;
  Slam2DStats counts_;
  std::vector<Slam2DStepRecord> trace_;
  Slam2DStepRecord last_;
};

}  // namespace loopbench
