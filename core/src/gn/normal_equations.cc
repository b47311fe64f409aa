#include "gn/normal_equations.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "gn/cholmod_factor.h"
#include "loopbench/geometry/angles.h"
#include "loopbench/gn/jacobians.h"

namespace loopbench::internal {
namespace {

// A neighbour block of a column block: its variable offset and size.
struct Neighbour {
  int var, size;
  bool operator<(const Neighbour& o) const { return var < o.var; }
  bool operator==(const Neighbour& o) const { return var == o.var; }
};

}  // namespace

NormalEquations::NormalEquations(const Problem2D& problem) {
  const int np = static_cast<int>(problem.poses.size()), nl = static_cast<int>(problem.points.size());
  // Blocks: the free vertices, poses then points (vertex v = pose v or point v - np).
  std::vector<int> block_of(np + nl, 0), vertex_of;
  for (int p : problem.GaugePoses()) block_of.at(p) = -1;
  for (int l : problem.fixed_points) block_of.at(np + l) = -1;
  for (int v = 0; v < np + nl; ++v)
    if (block_of[v] == 0)
      block_of[v] = static_cast<int>(vertex_of.size()), vertex_of.push_back(v);
    else
      block_of[v] = -1;
  auto pose = [&](int p) {
    if (p < 0 || p >= np) throw std::invalid_argument("gn: pose index out of range in " + problem.source);
    return p;
  };
  auto point = [&](int l) {
    if (l < 0 || l >= nl) throw std::invalid_argument("gn: point index out of range in " + problem.source);
    return np + l;
  };
  std::vector<std::pair<int, int>> links;
  auto add_link = [&](int u, int v) {
    if (block_of[u] >= 0 && block_of[v] >= 0) links.emplace_back(block_of[u], block_of[v]);
  };
  for (const PoseEdge& e : problem.edges) add_link(pose(e.from), pose(e.to));
  for (const Observation& o : problem.observations) add_link(pose(o.pose), point(o.point));

  // Variable offsets in the fill-reducing block order.
  pose_var_.assign(np, -1);
  point_var_.assign(nl, -1);
  std::vector<int> block_size;  // per variable offset: the size of the block starting there
  for (int b : BlockOrder(static_cast<int>(vertex_of.size()), links)) {
    const int v = vertex_of[b], size = v < np ? 3 : 2;
    (v < np ? pose_var_[v] : point_var_[v - np]) = size_;
    block_size.resize(size_ + size, 0);
    block_size[size_] = size;
    size_ += size;
  }

  // Neighbours of each column block (higher offsets only: the lower triangle).
  std::vector<std::vector<Neighbour>> neighbours(size_);
  auto link = [&](int a, int sa, int b, int sb) {
    if (a < 0 || b < 0) return;
    if (a > b) std::swap(a, b), std::swap(sa, sb);
    neighbours[a].push_back({b, sb});
  };
  for (const PoseEdge& e : problem.edges) link(pose_var_[e.from], 3, pose_var_[e.to], 3);
  for (const Observation& o : problem.observations) link(pose_var_[o.pose], 3, point_var_[o.point], 2);
  for (auto& n : neighbours) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }

  // Columns: block k's column a holds rows k + a .. k + size - 1, then each neighbour's rows.
  col_ptr_.assign(size_ + 1, 0);
  diagonal_.assign(size_, 0);
  for (int k = 0; k < size_; k += block_size[k]) {
    int below = 0;
    for (const Neighbour& n : neighbours[k]) below += n.size;
    for (int a = 0; a < block_size[k]; ++a) {
      const int col = k + a;
      diagonal_[col] = col_ptr_[col];
      col_ptr_[col + 1] = col_ptr_[col] + (block_size[k] - a) + below;
      for (int r = col; r < k + block_size[k]; ++r) row_index_.push_back(r);
      for (const Neighbour& n : neighbours[k])
        for (int r = 0; r < n.size; ++r) row_index_.push_back(n.var + r);
    }
  }

  // Each edge's off-diagonal block: its rows' position within the lower end's columns.
  auto within = [&](int a, int b) {
    if (a < 0 || b < 0) return -1;
    if (a > b) std::swap(a, b);
    const auto& n = neighbours[a];
    int offset = block_size[a];
    for (auto it = n.begin(); it->var != b; ++it) offset += it->size;
    return offset;
  };
  for (const PoseEdge& e : problem.edges) {
    const int i = pose_var_[e.from], j = pose_var_[e.to];
    edge_slots_.push_back({i, j, within(i, j)});
  }
  for (const Observation& o : problem.observations) {
    const int i = pose_var_[o.pose], l = point_var_[o.point];
    observation_slots_.push_back({i, l, within(i, l)});
  }
}

// values of the diagonal block at `var` += block (lower triangle), block(r, c) = block[r * ld + c].
void NormalEquations::AddDiagonal(int var, int size, const double* block, int ld, double* values) const {
  for (int a = 0; a < size; ++a) {
    double* column = values + diagonal_[var + a] - a;  // index of row var + r is column + r
    for (int r = a; r < size; ++r) column[r] += block[r * ld + a];
  }
}

// The block whose columns are col_var.. (col_size of them) and whose rows start `within` entries below the
// column block's own top (minus the column's position in it).
void NormalEquations::AddOffDiagonal(int col_var, int col_size, int within, int rows, const double* block,
                                     int ld, double* values) const {
  for (int a = 0; a < col_size; ++a) {
    double* column = values + diagonal_[col_var + a] - a + within;
    for (int r = 0; r < rows; ++r) column[r] += block[r * ld + a];
  }
}

template <int R, int C>
void NormalEquations::AddBlock(int var, const Eigen::Matrix<double, R, C>& J,
                               const Eigen::Matrix<double, R, 1>& We, const Eigen::Matrix<double, R, C>& WJ,
                               std::vector<double>* g, double* values) const {
  if (var < 0) return;
  Eigen::Map<Eigen::Matrix<double, C, 1>>(g->data() + var) += J.transpose() * We;
  const Eigen::Matrix<double, C, C, Eigen::RowMajor> H = J.transpose() * WJ;
  AddDiagonal(var, C, H.data(), C, values);
}

template <int R, int A, int B>
double NormalEquations::AddTerm(const Slot& s, const Eigen::Matrix<double, R, 1>& e,
                                const Eigen::Matrix<double, R, R>& W, const Eigen::Matrix<double, R, A>& J_a,
                                const Eigen::Matrix<double, R, B>& J_b, std::vector<double>* g,
                                double* values) const {
  const Eigen::Matrix<double, R, 1> We = W * e;
  if (s.first < 0 && s.second < 0) return e.dot(We);
  const Eigen::Matrix<double, R, A> WJa = W * J_a;
  const Eigen::Matrix<double, R, B> WJb = W * J_b;
  AddBlock(s.first, J_a, We, WJa, g, values);
  AddBlock(s.second, J_b, We, WJb, g, values);
  if (s.off_diagonal < 0) return e.dot(We);
  // Rows of the higher-offset end, columns of the lower.
  if (s.first < s.second) {
    const Eigen::Matrix<double, B, A, Eigen::RowMajor> H = J_b.transpose() * WJa;
    AddOffDiagonal(s.first, A, s.off_diagonal, B, H.data(), A, values);
  } else {
    const Eigen::Matrix<double, A, B, Eigen::RowMajor> H = J_a.transpose() * WJb;
    AddOffDiagonal(s.second, B, s.off_diagonal, A, H.data(), B, values);
  }
  return e.dot(We);
}

template <int R, int A, int B, typename Term, typename Linearize>
void NormalEquations::AddTerms(const std::vector<Term>& terms, const std::vector<Slot>& slots,
                               Linearize linearize, double* chi2, std::vector<double>* g,
                               double* values) const {
  Eigen::Matrix<double, R, A> J_a;
  Eigen::Matrix<double, R, B> J_b;
  for (size_t k = 0; k < terms.size(); ++k) {
    const Eigen::Matrix<double, R, 1> e = linearize(terms[k], &J_a, &J_b);
    *chi2 += AddTerm(slots[k], e, terms[k].information, J_a, J_b, g, values);
  }
}

double NormalEquations::Assemble(const Problem2D& problem, double* values, std::vector<double>* g) const {
  std::fill_n(values, row_index_.size(), 0.0);
  g->assign(size_, 0.0);
  const auto edge_error = [&problem](const PoseEdge& edge, Matrix3* J_e_xi, Matrix3* J_e_xj) {
    return gn::LinearizePoseEdge(problem.poses[edge.from].estimate, problem.poses[edge.to].estimate,
                                 edge.measurement, J_e_xi, J_e_xj);
  };
  const auto observation_error = [&problem](const Observation& obs, Matrix23* J_e_x, Matrix2* J_e_l) {
    return gn::LinearizeObservation(problem.poses[obs.pose].estimate, problem.points[obs.point].estimate,
                                    obs.measurement, J_e_x, J_e_l);
  };
  double chi2 = 0.0;
  AddTerms<3, 3, 3>(problem.edges, edge_slots_, edge_error, &chi2, g, values);
  AddTerms<2, 3, 2>(problem.observations, observation_slots_, observation_error, &chi2, g, values);
  return chi2;
}

void NormalEquations::Apply(const std::vector<double>& dx, Problem2D* problem) const {
  for (size_t p = 0; p < problem->poses.size(); ++p) {
    const int v = pose_var_[p];
    if (v < 0) continue;
    SE2& x = problem->poses[p].estimate;
    x = SE2(x.x() + dx[v], x.y() + dx[v + 1], NormalizeAngle(x.theta() + dx[v + 2]));
  }
  for (size_t l = 0; l < problem->points.size(); ++l) {
    const int v = point_var_[l];
    if (v >= 0) problem->points[l].estimate += Vector2(dx[v], dx[v + 1]);
  }
}

}  // namespace loopbench::internal
