#include "loopbench/testing/dense_reference.h"

#include <Eigen/QR>
#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

namespace loopbench {

DenseSolution SolveDense(const std::vector<TreemapLeaf>& leaves) {
  int size = 0;
  Eigen::Index rows = 0;
  for (const TreemapLeaf& leaf : leaves) {
    if (leaf.a.cols() != static_cast<Eigen::Index>(leaf.variables.size()) || leaf.b.size() != leaf.a.rows()) {
      throw std::invalid_argument("SolveDense: malformed leaf");
    }
    for (int v : leaf.variables) {
      if (v < 0) throw std::invalid_argument("SolveDense: negative variable id");
      size = std::max(size, v + 1);
    }
    rows += leaf.a.rows();
  }
  // Compact the used ids into columns.
  std::vector<int> column(size, -1), variable_of;
  for (const TreemapLeaf& leaf : leaves) {
    for (int v : leaf.variables) {
      if (column[v] < 0) {
        column[v] = static_cast<int>(variable_of.size());
        variable_of.push_back(v);
      }
    }
  }
  const Eigen::Index cols = static_cast<Eigen::Index>(variable_of.size());
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(rows, cols);
  Eigen::VectorXd b(rows);
  Eigen::Index row = 0;
  for (const TreemapLeaf& leaf : leaves) {
    for (size_t j = 0; j < leaf.variables.size(); ++j) {
      a.block(row, column[leaf.variables[j]], leaf.a.rows(), 1) += leaf.a.col(static_cast<Eigen::Index>(j));
    }
    b.segment(row, leaf.b.size()) = leaf.b;
    row += leaf.a.rows();
  }
  DenseSolution solution;
  solution.estimate = Eigen::VectorXd::Constant(size, std::numeric_limits<double>::quiet_NaN());
  if (cols == 0) {
    solution.minimum_cost = b.squaredNorm();
    return solution;
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  if (qr.rank() < cols) {
    throw std::runtime_error("SolveDense: rank " + std::to_string(qr.rank()) + " < " + std::to_string(cols));
  }
  const Eigen::VectorXd x = qr.solve(b);
  solution.minimum_cost = (a * x - b).squaredNorm();
  for (Eigen::Index j = 0; j < cols; ++j) solution.estimate[variable_of[j]] = x[j];
  return solution;
}

}  // namespace loopbench
