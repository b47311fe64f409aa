#include "loopbench/treemap/linearize.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <stdexcept>

#include "loopbench/geometry/angles.h"
#include "loopbench/model/residuals.h"

namespace loopbench {
namespace {

template <typename Matrix>
Matrix UpperCholesky(const Matrix& information) {
  if (!information.allFinite() || !information.isApprox(information.transpose(), 1e-12)) {
    throw std::invalid_argument("information matrix is not symmetric");
  }
  const Eigen::LLT<Matrix> llt(information);
  if (llt.info() != Eigen::Success)
    throw std::invalid_argument("information matrix is not positive-definite");
  return llt.matrixU();
}

// A = U J, b = U (J x0 - e(x0)).
template <int Rows, int Cols>
LinearRows Whiten(const Eigen::Matrix<double, Rows, Rows>& U, const Eigen::Matrix<double, Rows, Cols>& J,
                  const Eigen::Matrix<double, Cols, 1>& x0, const Eigen::Matrix<double, Rows, 1>& e) {
  LinearRows rows;
  rows.a = U * J;
  rows.b = U * (J * x0 - e);
  return rows;
}

}  // namespace

Matrix3 UpperSqrtInformation(const Matrix3& information) { return UpperCholesky(information); }
Matrix2 UpperSqrtInformation(const Matrix2& information) { return UpperCholesky(information); }

LinearRows LinearizePoseEdge(const SE2& xi, const SE2& xj, const SE2& z, const Matrix3& information) {
  Matrix3 J_e_xi, J_e_xj;
  const Vector3 e = PoseEdgeError(xi, xj, z, &J_e_xi, &J_e_xj);  // theta error wrapped at (xi, xj)
  Eigen::Matrix<double, 3, 6> J;
  J << J_e_xi, J_e_xj;
  Eigen::Matrix<double, 6, 1> x0;
  x0 << xi.x(), xi.y(), xi.theta(), xj.x(), xj.y(), xj.theta();  // unwrapped, as the variables are
  return Whiten<3, 6>(UpperSqrtInformation(information), J, x0, e);
}

LinearRows LinearizeObservation(const SE2& xi, const Vector2& l, const Vector2& z,
                                const Matrix2& information) {
  Matrix23 J_e_xi;
  Matrix2 J_e_l;
  const Vector2 e = ObservationError(xi, l, z, &J_e_xi, &J_e_l);
  Eigen::Matrix<double, 2, 5> J;
  J << J_e_xi, J_e_l;
  Eigen::Matrix<double, 5, 1> x0;
  x0 << xi.x(), xi.y(), xi.theta(), l.x(), l.y();
  return Whiten<2, 5>(UpperSqrtInformation(information), J, x0, e);
}

LinearRows LinearizePosePrior(const SE2& x, const SE2& mean, const Matrix3& information) {
  const Vector3 e(x.x() - mean.x(), x.y() - mean.y(), NormalizeAngle(x.theta() - mean.theta()));
  const Vector3 x0(x.x(), x.y(), x.theta());
  return Whiten<3, 3>(UpperSqrtInformation(information), Matrix3::Identity(), x0, e);
}

void LeafBuilder::Add(const std::vector<int>& variables, const LinearRows& rows) {
  if (static_cast<Eigen::Index>(variables.size()) != rows.a.cols() || rows.b.size() != rows.a.rows()) {
    throw std::invalid_argument("LeafBuilder: rows do not match their variables");
  }
  pieces_.push_back({variables, rows});
}

TreemapLeaf LeafBuilder::Build() const {
  TreemapLeaf leaf;
  Eigen::Index rows = 0;
  for (const Piece& p : pieces_) {
    rows += p.rows.a.rows();
    for (int v : p.variables) {
      if (std::find(leaf.variables.begin(), leaf.variables.end(), v) == leaf.variables.end()) {
        leaf.variables.push_back(v);
      }
    }
  }
  leaf.a = Eigen::MatrixXd::Zero(rows, static_cast<Eigen::Index>(leaf.variables.size()));
  leaf.b.resize(rows);
  Eigen::Index row = 0;
  for (const Piece& p : pieces_) {
    const Eigen::Index n = p.rows.a.rows();
    for (size_t k = 0; k < p.variables.size(); ++k) {
      const auto column =
          std::find(leaf.variables.begin(), leaf.variables.end(), p.variables[k]) - leaf.variables.begin();
      leaf.a.block(row, column, n, 1) += p.rows.a.col(static_cast<Eigen::Index>(k));
    }
    leaf.b.segment(row, n) = p.rows.b;
    row += n;
  }
  return leaf;
}

}  // namespace loopbench
