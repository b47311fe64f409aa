#include "loopbench/sgd/incremental.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>

#include "sgd_common.h"

namespace loopbench {
namespace {

using Vec = std::array<double, 3>;

// A constraint in arrival order (a < b, b the pose whose step brought it) and the diag(W) it added to the
// information of the increments it spans.
struct Link {
  sgd_internal::Constraint c;
  Vec w;
  int refreshed = 0;  // refresh updates so far
};

// Below this fraction of an increment's information, what is left without a constraint's own share is
// rounding: the increment counts as held by that constraint alone.
constexpr double kAlone = 1e-9;
constexpr int kNone = std::numeric_limits<int>::max();

}  // namespace

class SgdIncremental::Impl {
 public:
  explicit Impl(const SgdIncrementalOptions& options) : options_(options) {}

  int size() const { return static_cast<int>(poses_.size()); }

  const Vec& PoseAt(int r) const { return poses_[static_cast<size_t>(r)]; }

  void Apply(const Step& step) {
    if (!step.observations.empty()) {
      throw std::invalid_argument("sgd-incremental: pose graphs only (pose " + std::to_string(step.pose) +
                                  " observes landmarks)");
    }
    if (rank_of_.count(step.pose)) {
      throw std::invalid_argument("sgd-incremental: pose " + std::to_string(step.pose) + " added twice");
    }
    last_updates_ = 0;
    last_increments_ = 0;
    last_relaxations_ = 0;
    const int n = size();
    if (n == 0) {
      if (!step.links.empty()) throw std::invalid_argument("sgd-incremental: the first step has links");
      const SE2& x = step.first_pose;
      AddPose(step.pose, {x.x(), x.y(), x.theta()});
      return;
    }
    std::vector<sgd_internal::Constraint> links = Orient(step);
    // The new pose starts where its link to the newest earlier pose puts it (the odometry, usually).
    size_t init = 0;
    for (size_t i = 1; i < links.size(); ++i)
      if (links[i].a > links[init].a) init = i;
    const sgd_internal::Constraint& c0 = links[init];
    const Vec pa = PoseAt(c0.a);  // a copy: AddPose grows poses_
    const double ca = std::cos(pa[2]), sa = std::sin(pa[2]);
    AddPose(step.pose, {pa[0] + ca * c0.z.x() - sa * c0.z.y(), pa[1] + sa * c0.z.x() + ca * c0.z.y(),
                        pa[2] + c0.z.theta()});
    Append(c0);
    for (size_t i = 0; i < links.size(); ++i) {
      if (i == init) continue;
      Update(links[i], /*with_own=*/false, 1.0);  // the loop's information before this constraint
      Append(links[i]);
      next_from_ = std::min(next_from_, links[i].a);
    }
    Refresh(options_.updates_per_step);
    RelaxPoses(options_.relaxations_per_step);
  }

  // Each pass: every constraint once (unless updates_per_step is 0), then every pose relaxed once (unless
  // relaxations_per_step is 0).
  void Refine(int passes) {
    for (int p = 0; p < passes; ++p) {
      if (options_.updates_per_step > 0)
        for (Link& l : links_) Update(l.c, /*with_own=*/true, options_.relaxation, &l.w, l.refreshed++);
      if (options_.relaxations_per_step > 0) RelaxPoses(size() - 1);
    }
  }

  std::vector<SE2> Poses() const {
    std::vector<SE2> out(poses_.size());
    for (size_t r = 0; r < poses_.size(); ++r) out[r] = SE2(poses_[r][0], poses_[r][1], poses_[r][2]);
    return out;
  }

  int Rank(int id) const {
    const auto it = rank_of_.find(id);
    if (it == rank_of_.end()) throw std::out_of_range("sgd-incremental: no pose " + std::to_string(id));
    return it->second;
  }

  std::vector<int> ids_;
  int last_updates_ = 0, last_relaxations_ = 0;
  long long last_increments_ = 0, updates_ = 0, increments_ = 0, relaxations_ = 0;

 private:
  void AddPose(int id, const Vec& p) {
    const int n = size();
    poses_.push_back(p);
    info_.push_back(Vec{});
    links_at_.emplace_back();
    rank_of_[id] = n;
    ids_.push_back(id);
  }

  std::vector<sgd_internal::Constraint> Orient(const Step& step) const {
    const int b = size();
    std::vector<sgd_internal::Constraint> out;
    for (const PoseEdge& e : step.links) {
      const bool forward = e.to == step.pose;
      const int other = forward ? e.from : e.to;
      const auto it = rank_of_.find(other);
      if ((!forward && e.from != step.pose) || it == rank_of_.end()) {
        throw std::invalid_argument("sgd-incremental: a link of pose " + std::to_string(step.pose) +
                                    " does not join it to an earlier pose");
      }
      if (forward) {
        out.push_back({it->second, b, e.measurement, e.information});
      } else {
        const SE2 z = Inverse(e.measurement);
        out.push_back({it->second, b, z, Adjoint(z).transpose() * e.information * Adjoint(z)});
      }
    }
    if (out.empty()) {
      throw std::invalid_argument("sgd-incremental: pose " + std::to_string(step.pose) + " has no link");
    }
    return out;
  }

  // Records the constraint and adds its diag(W), at the current heading, to the increments it spans.
  void Append(const sgd_internal::Constraint& c) {
    const double theta = PoseAt(c.a)[2] + c.z.theta();
    const Vector3 w = sgd_internal::WorldInformationDiagonal(c.information, std::cos(theta), std::sin(theta));
    links_.push_back({c, {w.x(), w.y(), w.z()}, 0});
    links_at_[c.a].push_back(static_cast<int>(links_.size()) - 1);
    links_at_[c.b].push_back(static_cast<int>(links_.size()) - 1);
    for (int k = c.a + 1; k <= c.b; ++k)
      for (int j = 0; j < 3; ++j) info_[k][j] += w[j];
    last_increments_ += c.b - c.a;
    increments_ += c.b - c.a;
  }

  // Bounded: `budget` updates of earlier constraints whose loops reach past the lowest pose that moved
  // (docs/sgd.md §5.3).
  void Refresh(int budget) {
    for (int u = 0; u < budget; ++u) {
      if (cursor_ >= links_.size()) {
        if (next_from_ == kNone) return;
        const int from = next_from_;

        next_from_ = kNone;
        cursor_ = static_cast<size_t>(
            std::partition_point(links_.begin(), links_.end(), [&](const Link& l) { return l.c.b <= from; }) -
            links_.begin());
        if (cursor_ >= links_.size()) return;
      }
      Link& l = links_[cursor_++];
      if (Update(l.c, /*with_own=*/true, options_.relaxation, &l.w, l.refreshed++))
        next_from_ = std::min(next_from_, l.c.a);
    }
  }

  // Bounded: `budget` single-pose relaxations, cycling from the newest pose to the oldest (docs/sgd.md
  // §5.3). Each costs the pose's links, not the poses after it.
  void RelaxPoses(int budget) {
    for (int u = 0; u < budget && size() > 1; ++u) {
      if (relax_cursor_ <= 1) relax_cursor_ = poses_.size();  // pose 0 is the gauge
      Relax(static_cast<int>(--relax_cursor_));
    }
  }

  // Gauss-Newton on pose i alone, the others held: the 3x3 step of the constraints at i with their true
  // Jacobians, including the lever arm of i's heading that the increments ignore (docs/sgd.md §5.3).
  void Relax(int i) {
    Matrix3 h = Matrix3::Zero();
    Vector3 g = Vector3::Zero();
    for (int li : links_at_[i]) {
      const sgd_internal::Constraint& c = links_[li].c;
      const sgd_internal::Residual res = sgd_internal::ResidualAt(c, poses_[c.a], poses_[c.b]);
      const Matrix3 w = sgd_internal::WorldInformation(c.information, poses_[c.a][2] + c.z.theta());
      Matrix3 J_r_p = -Matrix3::Identity();  // the residual's Jacobian in pose i (i = b)
      if (c.a == i) {
        J_r_p = Matrix3::Identity();
        J_r_p(0, 2) = -res.q.y();
        J_r_p(1, 2) = res.q.x();
      }
      h += J_r_p.transpose() * w * J_r_p;
      g += J_r_p.transpose() * w * res.r;
    }
    const Vector3 step = -h.ldlt().solve(g);
    ++last_relaxations_;
    ++relaxations_;
    if (!step.allFinite()) return;
    for (int j = 0; j < 3; ++j) poses_[i][j] += step[j];
  }

  // One constraint's step (docs/sgd.md §5.2). The loop's compliance C_j = sum 1/M_kj over its increments
  // (without the constraint's own share `own` when with_own) sizes the step beta_j = eta C_j (W r)_j /
  // (1 + C_j W_jj), clamped to |r_j|, shared along the loop in proportion to 1/M_kj; the poses after the
  // loop move by beta (world-frame increments, as Olson's state). O(N - a). True when it moved a pose by
  // more than volatile_sigmas standard deviations.
  bool Update(const sgd_internal::Constraint& c, bool with_own, double eta, const Vec* own = nullptr,
              int l_updates = 0) {
    const int span = c.b - c.a;
    ++last_updates_;
    ++updates_;
    last_increments_ += size() - c.a;
    increments_ += size() - c.a;
    share_.resize(static_cast<size_t>(span));
    Vec compliance{};
    for (int k = c.a + 1; k <= c.b; ++k) {
      Vec& s = share_[static_cast<size_t>(k - c.a - 1)];
      for (int j = 0; j < 3; ++j) {
        const double m = info_[k][j];
        const double rest = with_own ? std::max(m - (*own)[j], kAlone * m) : m;
        s[j] = 1.0 / rest;
        compliance[j] += s[j];
      }
    }
    bool moved = false;
    auto step = [&](int j, const sgd_internal::Residual& res, double w) {
      const double cw = compliance[j] * w;
      double beta = std::isfinite(cw) ? eta * compliance[j] * 0.5 * res.d[j] / (1.0 + cw) : res.r[j];
      if (!(std::abs(beta) <= std::abs(res.r[j]))) beta = res.r[j];
      moved = moved || std::abs(beta) * std::sqrt(w) > options_.volatile_sigmas;
      return beta;
    };
    auto share = [&](int k, int j) {
      return std::isfinite(compliance[j]) ? share_[static_cast<size_t>(k - c.a - 1)][j] / compliance[j]
                                          : (k == c.b ? 1.0 : 0.0);
    };
    const sgd_internal::Residual res = sgd_internal::ResidualAt(c, poses_[c.a], poses_[c.b]);
    const double theta = poses_[c.a][2] + c.z.theta();
    const Vector3 w = sgd_internal::WorldInformationDiagonal(c.information, std::cos(theta), std::sin(theta));
    const double decay = with_own ? 1.0 / (1.0 + options_.decay * l_updates) : 1.0;
    const Vec beta = {decay * step(0, res, w[0]), decay * step(1, res, w[1]), decay * step(2, res, w[2])};
    Vec acc{};
    for (int k = c.a + 1; k < size(); ++k) {
      if (k <= c.b)
        for (int j = 0; j < 3; ++j) acc[j] += beta[j] * share(k, j);
      for (int j = 0; j < 3; ++j) poses_[k][j] += acc[j];
    }
    return moved;
  }

  SgdIncrementalOptions options_;
  std::unordered_map<int, int> rank_of_;
  std::vector<Vec> poses_;  // world (x, y, theta) by rank, theta unwrapped
  std::vector<Vec> info_;   // M_k: the information of increment k (k >= 1), its confidence
  std::vector<Link> links_;
  std::vector<Vec> share_;                  // scratch of Update
  std::vector<std::vector<int>> links_at_;  // the links of each pose (indices into links_)
  size_t relax_cursor_ = 0;                 // the pose after the next one to relax
  size_t cursor_ = 0;                       // the next constraint of the refresh sweep
  int next_from_ = kNone;                   // lowest pose a volatile update started at, for the next sweep
};

SgdIncremental::SgdIncremental(const SgdIncrementalOptions& options) {
  if (std::string why; !options.IsValid(&why)) throw std::invalid_argument("SgdIncrementalOptions: " + why);
  impl_ = std::make_unique<Impl>(options);
}
SgdIncremental::~SgdIncremental() = default;
void SgdIncremental::Apply(const Step& step) { impl_->Apply(step); }
void SgdIncremental::Refine(int passes) { impl_->Refine(passes); }
int SgdIncremental::size() const { return impl_->size(); }
SE2 SgdIncremental::Pose(int id) const {
  const Vec p = impl_->PoseAt(impl_->Rank(id));
  return SE2(p[0], p[1], p[2]);
}
std::vector<SE2> SgdIncremental::Poses() const { return impl_->Poses(); }
const std::vector<int>& SgdIncremental::ids() const { return impl_->ids_; }
int SgdIncremental::last_step_updates() const { return impl_->last_updates_; }
long long SgdIncremental::last_step_increments() const { return impl_->last_increments_; }
long long SgdIncremental::updates() const { return impl_->updates_; }
long long SgdIncremental::increments_touched() const { return impl_->increments_; }
int SgdIncremental::last_step_relaxations() const { return impl_->last_relaxations_; }
long long SgdIncremental::relaxations() const { return impl_->relaxations_; }

}  // namespace loopbench
