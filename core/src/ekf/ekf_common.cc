#include "ekf/ekf_common.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace loopbench::ekf_internal {
namespace {

template <int N>
Eigen::Matrix<double, N, N> Inverse(const Eigen::Matrix<double, N, N>& information, const char* who) {
  Eigen::LLT<Eigen::Matrix<double, N, N>> llt(information);
  if (llt.info() != Eigen::Success || !information.isApprox(information.transpose()))
    throw std::invalid_argument(std::string(who) + ": information matrix is not symmetric positive-definite");
  return llt.solve(Eigen::Matrix<double, N, N>::Identity());
}

// Each block's noise floor (EkfSlam2D::Update): S = H P H^T + R is computed with an error of a few
// roundings of |H| |P| |H|^T, which a block covariance below that floor drowns in (S indefinite, or a gain
// of rounding noise over a tiny pivot). kNoiseFloor is the safety factor over the rounding bound.
constexpr double kNoiseFloor = 64.0;

// |H_r| sqrt(|P_rr|) + |H_l| sqrt(|P_ll|) (Frobenius norms): the square root of the scale of H P H^T's
// block, which bounds the rounding of its entries against another block's (Cauchy-Schwarz).
double BlockScale(const EkfUpdateBlock& b, const Eigen::Ref<const Eigen::MatrixXd>& P, int at) {
  return b.H_r.norm() * std::sqrt(P.topLeftCorner<3, 3>().norm()) +
         b.H_l.norm() * std::sqrt(P.block<2, 2>(at, at).norm());
}

// Row i of H P H^T is computed to within a few roundings of a_i * sum_j a_j (BlockScale), so each block
// covariance is kept at least kNoiseFloor times that: an observation finer than the covariance can
// resolve in double precision (information 1e200 beside 1) then acts as a constraint to that precision.
// Above the floor, as every ordinary observation is, the block is used as given. Returns how many were
// raised.
int AddBlockCovariances(const std::vector<EkfUpdateBlock>& blocks, const std::vector<int>& at,
                        const Eigen::Ref<const Eigen::MatrixXd>& P, Eigen::MatrixXd* S) {
  std::vector<double> scale(blocks.size());
  double sum = 0.0;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    scale[i] = BlockScale(blocks[i], P, at[i]);
    sum += scale[i];
  }
  int floored = 0;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const Eigen::Index r = 2 * static_cast<Eigen::Index>(i);
    const double floor = kNoiseFloor * std::numeric_limits<double>::epsilon() * scale[i] * sum;
    S->block<2, 2>(r, r) += blocks[i].covariance;
    if (Eigen::SelfAdjointEigenSolver<Matrix2>(blocks[i].covariance, Eigen::EigenvaluesOnly)
            .eigenvalues()(0) < floor) {
      S->block<2, 2>(r, r) += floor * Matrix2::Identity();
      ++floored;
    }
  }
  return floored;
}

}  // namespace

Matrix2 CovarianceOf(const Matrix2& information, const char* who) { return Inverse<2>(information, who); }
Matrix3 CovarianceOf(const Matrix3& information, const char* who) { return Inverse<3>(information, who); }

PosePrediction PredictionOf(const SE2& pose, const SE2& odometry, const Matrix3& information,
                            const char* who) {
  PosePrediction p;
  Matrix3 G;
  const SE2 next = EkfPredictPose(pose, odometry, &p.F, &G);
  p.mean = Vector3(next.x(), next.y(), next.theta());
  p.Q = G * CovarianceOf(information, who) * G.transpose();
  return p;
}

void PredictCovariance(const Matrix3& F, const Matrix3& Q, Eigen::Ref<Eigen::MatrixXd> P) {
  const Eigen::Index rest = P.rows() - 3;
  const Matrix3 Prr = P.topLeftCorner<3, 3>();
  P.topLeftCorner<3, 3>() = F * Prr * F.transpose() + Q;
  if (rest > 0) {
    // Rows and columns of the pose against every landmark: O(n).
    P.block(0, 3, 3, rest) = (F * P.block(0, 3, 3, rest)).eval();
    P.block(3, 0, rest, 3) = P.block(0, 3, 3, rest).transpose();
  }
}

void AugmentCovariance(const Matrix23& G_r, const Matrix2& noise, Eigen::Ref<Eigen::MatrixXd> P) {
  const Eigen::Index k = P.rows() - 2;
  // P_l* = G_r P_r* over the old state, then P_ll.
  P.block(k, 0, 2, k) = G_r * P.topLeftCorner(3, k);
  P.block(0, k, k, 2) = P.block(k, 0, 2, k).transpose();
  P.block<2, 2>(k, k) = G_r * P.block(0, k, 3, 2) + noise;
  P.block<2, 2>(k, k) = (0.5 * (P.block<2, 2>(k, k) + P.block<2, 2>(k, k).transpose())).eval();
}

KalmanGain GainOf(const std::vector<EkfUpdateBlock>& blocks, const std::vector<int>& at,
                  const Eigen::Ref<const Eigen::MatrixXd>& P, const char* who) {
  const int q = static_cast<int>(blocks.size()), m = 2 * q;
  const Eigen::Index n = P.rows();
  // PHt = P H^T (n x m): H is sparse (each block touches the pose and one landmark), so O(q n).
  Eigen::MatrixXd PHt(n, m);
  for (int i = 0; i < q; ++i) {
    const EkfUpdateBlock& b = blocks[static_cast<std::size_t>(i)];
    PHt.middleCols<2>(2 * i).noalias() = P.leftCols<3>() * b.H_r.transpose();
    PHt.middleCols<2>(2 * i).noalias() +=
        P.middleCols<2>(at[static_cast<std::size_t>(i)]) * b.H_l.transpose();
  }
  // S = H P H^T + R (m x m).
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(m, m);
  Eigen::VectorXd y(m);
  for (int i = 0; i < q; ++i) {
    const EkfUpdateBlock& b = blocks[static_cast<std::size_t>(i)];
    S.middleRows<2>(2 * i).noalias() = b.H_r * PHt.topRows<3>();
    S.middleRows<2>(2 * i).noalias() += b.H_l * PHt.middleRows<2>(at[static_cast<std::size_t>(i)]);
    y.segment<2>(2 * i) = b.innovation;
  }
  KalmanGain g;
  g.floored_blocks = AddBlockCovariances(blocks, at, P, &S);
  S = (0.5 * (S + S.transpose())).eval();
  g.llt.compute(S);
  // Not reached with the floor unless P itself has lost definiteness beyond it (or holds NaN).
  if (g.llt.info() != Eigen::Success)
    throw std::runtime_error(std::string(who) + ": innovation covariance not positive-definite");
  // With S = L L^T and W = PHt L^-T: K y = W (L^-1 y) and K S K^T = W W^T, so the covariance update is one
  // symmetric rank-m product (the O(q n^2) part).
  g.W = g.llt.matrixL().solve(PHt.transpose()).transpose();
  g.v = g.llt.matrixL().solve(y);
  return g;
}

void ApplyGain(const KalmanGain& gain, Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> P) {
  x.noalias() += gain.W * gain.v;
  P.noalias() -= gain.W * gain.W.transpose();
}

const PoseEdge* OdometryLink(const Step& step, int pose_id, const char* who, const char* name) {
  const std::string where = std::string(who) + "::Apply (pose " + std::to_string(step.pose) + "): ";
  if (pose_id < 0) {
    if (!step.links.empty()) throw std::invalid_argument(where + "the first step has no earlier pose");
    return nullptr;
  }
  if (step.links.size() != 1) {
    throw std::invalid_argument(where + "the " + name + " takes one link per step (odometry), got " +
                                std::to_string(step.links.size()) +
                                "; loop closures need a pose graph engine");
  }
  const PoseEdge& link = step.links.front();
  if (link.from != pose_id || link.to != step.pose) {
    throw std::invalid_argument(where + "the link must run from the previous pose " +
                                std::to_string(pose_id) + " to the new one");
  }
  return &link;
}

void CheckLandmarkIds(const std::vector<Observation>& observations, const char* who) {
  for (const Observation& o : observations)
    if (o.point < 0) throw std::invalid_argument(std::string(who) + ": negative landmark id");
}

void GrowStorage(int dimension, Eigen::Index keep, double growth_factor, bool zero, Eigen::VectorXd* mean,
                 Eigen::MatrixXd* cov, EkfSummary* summary) {
  const Eigen::Index capacity = cov->rows();
  if (dimension <= capacity) return;
  const Eigen::Index grown = std::max<Eigen::Index>(
      dimension, static_cast<Eigen::Index>(std::ceil(growth_factor * static_cast<double>(capacity))));
  if (capacity == 0) keep = 0;  // before the first allocation there is nothing to keep
  Eigen::MatrixXd c(grown, grown);
  if (zero) c.setZero();
  c.topLeftCorner(keep, keep) = cov->topLeftCorner(keep, keep);
  const std::size_t held = sizeof(double) * static_cast<std::size_t>(grown * grown);
  summary->peak_allocated_bytes = std::max(summary->peak_allocated_bytes, held + summary->allocated_bytes);
  cov->swap(c);
  Eigen::VectorXd m(grown);
  if (zero) m.setZero();
  m.head(keep) = mean->head(keep);
  mean->swap(m);
  summary->allocated_bytes = held;
  if (capacity > 0) ++summary->reallocations;
}

void StartStorage(const EkfOptions& options, const SE2& first_pose, bool zero, Eigen::VectorXd* mean,
                  Eigen::MatrixXd* cov, EkfSummary* summary) {
  GrowStorage(3 + 2 * options.reserve_landmarks, 0, options.growth_factor, zero, mean, cov, summary);
  mean->head<3>() << first_pose.x(), first_pose.y(), first_pose.theta();
  cov->topLeftCorner<3, 3>() = options.first_pose_covariance;
}

}  // namespace loopbench::ekf_internal
