#include "loopbench/model/initialise.h"

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "loopbench/geometry/angles.h"
#include "report/enum_names.h"

namespace loopbench {
namespace {

// The poses every initialisation starts from and keeps: the gauge poses, or, when the gauge is made of fixed
// points only (GaugePoses() is then empty), the lowest-id pose, whose estimate anchors the start although
// the solvers do not hold it.
std::vector<int> Anchors(const Problem2D& problem) {
  std::vector<int> anchors = problem.GaugePoses();
  if (anchors.empty() && !problem.poses.empty()) anchors.push_back(problem.PosesById().front());
  return anchors;
}

// Which vertices an initialisation may overwrite: everything except the anchors and the fixed points (which
// every engine holds constant, so moving them would change the problem).
struct Held {
  std::vector<int> anchors;
  std::vector<bool> pose;
  std::vector<bool> point;
};

Held HeldVertices(const Problem2D& problem) {
  Held held{Anchors(problem), std::vector<bool>(problem.poses.size(), false),
            std::vector<bool>(problem.points.size(), false)};
  for (int p : held.anchors) held.pose[p] = true;
  for (int l : problem.fixed_points) held.point[l] = true;
  return held;
}

// Pose edges incident to each pose, in edge order.
std::vector<std::vector<int>> PoseAdjacency(const Problem2D& problem) {
  std::vector<std::vector<int>> adjacency(problem.poses.size());
  for (int e = 0; e < static_cast<int>(problem.edges.size()); ++e) {
    adjacency[problem.edges[e].from].push_back(e);
    adjacency[problem.edges[e].to].push_back(e);
  }
  return adjacency;
}

SE2 Wrapped(const SE2& x) { return SE2(x.translation(), NormalizeAngle(x.theta())); }

// Sets the other end of `edge` from the pose `known`: X_to = X_from * Z, or X_from = X_to * Z^-1.
int ComposeAcross(const PoseEdge& edge, int known, Problem2D* problem) {
  if (known == edge.from) {
    problem->poses[edge.to].estimate = Wrapped(problem->poses[edge.from].estimate * edge.measurement);
    return edge.to;
  }
  problem->poses[edge.from].estimate = Wrapped(problem->poses[edge.to].estimate * Inverse(edge.measurement));
  return edge.from;
}

// Breadth-first search over pose edges from the poses in `queue` (all marked in *set); neighbours are
// visited in edge order. visit(edge, known) is called once for each newly reached pose, before it is marked.
template <typename Visit>
void BreadthFirst(const Problem2D& problem, std::deque<int> queue, std::vector<bool>* set, Visit visit) {
  const std::vector<std::vector<int>> adjacency = PoseAdjacency(problem);
  while (!queue.empty()) {
    const int p = queue.front();
    queue.pop_front();
    for (int e : adjacency[p]) {
      const PoseEdge& edge = problem.edges[e];
      const int other = edge.from == p ? edge.to : edge.from;
      if ((*set)[other]) continue;
      visit(edge, p);
      (*set)[other] = true;
      queue.push_back(other);
    }
  }
}

// Spanning-tree composition from the set poses in `queue`. Poses no pose edge reaches keep their estimates.
void SpanningTree(std::deque<int> queue, std::vector<bool>* set, Problem2D* problem) {
  BreadthFirst(*problem, std::move(queue), set,
               [problem](const PoseEdge& edge, int known) { ComposeAcross(edge, known, problem); });
}

// Every free point from its first observation: l = R_i z + t_i.
void PointsFromFirstObservation(const Held& held, Problem2D* problem) {
  std::vector<bool> set = held.point;
  for (const Observation& obs : problem->observations) {
    if (set[obs.point]) continue;
    problem->points[obs.point].estimate = TransformPoint(problem->poses[obs.pose].estimate, obs.measurement);
    set[obs.point] = true;
  }
}

void InitialiseTree(Problem2D* problem) {
  const Held held = HeldVertices(*problem);
  std::vector<bool> set = held.pose;
  SpanningTree(std::deque<int>(held.anchors.begin(), held.anchors.end()), &set, problem);
  PointsFromFirstObservation(held, problem);
}

void InitialiseOdometry(Problem2D* problem) {
  const Held held = HeldVertices(*problem);
  const std::vector<int> by_id = problem->PosesById();
  const int n = static_cast<int>(by_id.size());
  std::vector<int> rank(problem->poses.size());
  for (int k = 0; k < n; ++k) rank[by_id[k]] = k;

  // link[k]: the first odometry edge between the k-th and (k+1)-th pose in id order, or -1.
  std::vector<int> link(n > 0 ? n - 1 : 0, -1);
  const std::vector<bool> odometry = problem->OdometryMask();
  for (int e = 0; e < static_cast<int>(problem->edges.size()); ++e) {
    if (!odometry[e]) continue;
    const int a = rank[problem->edges[e].from];
    const int b = rank[problem->edges[e].to];
    if (std::abs(a - b) != 1) continue;
    const int k = std::min(a, b);
    if (link[k] < 0) link[k] = e;
  }

  // Walk the chain forwards, then backwards, from each gauge pose until it breaks or meets a set pose.
  std::vector<bool> set = held.pose;
  std::deque<int> order;  // set poses, in the order they were set: the seeds of the spanning tree
  for (int g : held.anchors) {
    order.push_back(g);
    for (int k = rank[g]; k + 1 < n && link[k] >= 0 && !set[by_id[k + 1]]; ++k) {
      ComposeAcross(problem->edges[link[k]], by_id[k], problem);
      set[by_id[k + 1]] = true;
      order.push_back(by_id[k + 1]);
    }
    for (int k = rank[g]; k > 0 && link[k - 1] >= 0 && !set[by_id[k - 1]]; --k) {
      ComposeAcross(problem->edges[link[k - 1]], by_id[k], problem);
      set[by_id[k - 1]] = true;
      order.push_back(by_id[k - 1]);
    }
  }
  SpanningTree(std::move(order), &set, problem);
  PointsFromFirstObservation(held, problem);
}

// Weighted linear least squares over 2-vector unknowns: minimise sum |sum_k A_k x_k - b|^2_W over the
// free variables; held variables enter with their values. Solved through the normal equations
// H x = g (H = sum A_k^T W A_l, g = sum A_k^T W b) with a sparse LDL^T.
class LinearLeastSquares2 {
 public:
  // index[v]: the unknown of variable v, or -1 when v is held at value[v].
  LinearLeastSquares2(std::vector<int> index, std::vector<Vector2> value)
      : index_(std::move(index)), value_(std::move(value)) {
    int n = 0;
    for (int i : index_) n = std::max(n, i + 1);
    rhs_ = Eigen::VectorXd::Zero(2 * n);
  }

  struct Term {
    int variable;
    Matrix2 A;
  };
  void Add(const Term& t0, const Term& t1, Vector2 b, const Matrix2& W) {
    const Term terms[2] = {t0, t1};
    for (const Term& t : terms) {
      if (index_[t.variable] < 0) b -= t.A * value_[t.variable];
    }
    for (const Term& tk : terms) {
      const int k = index_[tk.variable];
      if (k < 0) continue;
      rhs_.segment<2>(2 * k) += tk.A.transpose() * W * b;
      for (const Term& tl : terms) {
        const int l = index_[tl.variable];
        if (l < 0) continue;
        const Matrix2 block = tk.A.transpose() * W * tl.A;
        for (int r = 0; r < 2; ++r) {
          for (int c = 0; c < 2; ++c) triplets_.emplace_back(2 * k + r, 2 * l + c, block(r, c));
        }
      }
    }
  }

  // The solution for every variable (held ones keep their values).
  std::vector<Vector2> Solve(const char* what) const {
    std::vector<Vector2> result = value_;
    if (rhs_.size() == 0) return result;
    Eigen::SparseMatrix<double> H(rhs_.size(), rhs_.size());
    H.setFromTriplets(triplets_.begin(), triplets_.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
    if (ldlt.info() != Eigen::Success) {
      throw std::runtime_error(std::string("chordal initialisation: singular ") + what + " system");
    }
    const Eigen::VectorXd x = ldlt.solve(rhs_);
    for (std::size_t v = 0; v < index_.size(); ++v) {
      if (index_[v] >= 0) result[v] = x.segment<2>(2 * index_[v]);
    }
    return result;
  }

 private:
  std::vector<int> index_;
  std::vector<Vector2> value_;
  std::vector<Eigen::Triplet<double>> triplets_;
  Eigen::VectorXd rhs_;
};

void InitialiseChordal(Problem2D* problem) {
  const Held held = HeldVertices(*problem);
  const int num_poses = static_cast<int>(problem->poses.size());
  const int num_points = static_cast<int>(problem->points.size());

  // Poses the anchors reach through pose edges are solved for; any other pose (tied in only through
  // landmarks) keeps its estimate, as do the anchors.
  std::vector<bool> reached = held.pose;
  BreadthFirst(*problem, std::deque<int>(held.anchors.begin(), held.anchors.end()), &reached,
               [](const PoseEdge&, int) {});
  std::vector<int> pose_index(num_poses, -1);
  int unknowns = 0;
  for (int p = 0; p < num_poses; ++p) {
    if (reached[p] && !held.pose[p]) pose_index[p] = unknowns++;
  }

  // Rotations: r_i = (cos theta_i, sin theta_i). R_j = R_i R_z reads, in the first columns,
  // r_j - R_z r_i = 0, weighted by information(2, 2).
  std::vector<Vector2> rotation_value(num_poses);
  for (int p = 0; p < num_poses; ++p) {
    const double theta = problem->poses[p].estimate.theta();
    rotation_value[p] = Vector2(std::cos(theta), std::sin(theta));
  }
  LinearLeastSquares2 rotations(pose_index, rotation_value);
  for (const PoseEdge& edge : problem->edges) {
    const double kappa = edge.information(2, 2);
    rotations.Add({edge.to, Matrix2::Identity()}, {edge.from, -edge.measurement.rotation()}, Vector2::Zero(),
                  kappa * Matrix2::Identity());
  }
  const std::vector<Vector2> r = rotations.Solve("rotation");
  std::vector<double> theta(num_poses);
  for (int p = 0; p < num_poses; ++p) {
    theta[p] = pose_index[p] >= 0 ? std::atan2(r[p].y(), r[p].x()) : problem->poses[p].estimate.theta();
  }

  // Positions with the rotations held. Variables: poses 0..num_poses-1, then points. Free points are the
  // observed, non-fixed ones.
  std::vector<int> index(num_poses + num_points, -1);
  std::vector<Vector2> value(num_poses + num_points);
  int position_unknowns = unknowns;
  std::vector<bool> observed(num_points, false);
  for (const Observation& obs : problem->observations) observed[obs.point] = true;
  for (int p = 0; p < num_poses; ++p) {
    index[p] = pose_index[p];
    value[p] = problem->poses[p].estimate.translation();
  }
  for (int l = 0; l < num_points; ++l) {
    if (observed[l] && !held.point[l]) index[num_poses + l] = position_unknowns++;
    value[num_poses + l] = problem->points[l].estimate;
  }
  LinearLeastSquares2 positions(std::move(index), std::move(value));
  for (const PoseEdge& edge : problem->edges) {
    // g2o's translation error is e_t = R_z^T (R_i^T (t_j - t_i) - t_z) = (R_i R_z)^T (t_j - t_i - R_i t_z),
    // so t_j - t_i = R_i t_z with world-frame information (R_i R_z) Omega_tt (R_i R_z)^T.
    const Matrix2 R_i = Rotation(theta[edge.from]);
    const Matrix2 R_iz = R_i * edge.measurement.rotation();
    const Matrix2 W = R_iz * edge.information.topLeftCorner<2, 2>() * R_iz.transpose();
    positions.Add({edge.to, Matrix2::Identity()}, {edge.from, -Matrix2::Identity()},
                  R_i * edge.measurement.translation(), W);
  }
  for (const Observation& obs : problem->observations) {
    // e = R_i^T (l - t_i) - z: l - t_i = R_i z with information R_i Omega R_i^T.
    const Matrix2 R_i = Rotation(theta[obs.pose]);
    positions.Add({num_poses + obs.point, Matrix2::Identity()}, {obs.pose, -Matrix2::Identity()},
                  R_i * obs.measurement, R_i * obs.information * R_i.transpose());
  }
  const std::vector<Vector2> t = positions.Solve("position");
  for (int p = 0; p < num_poses; ++p) {
    if (pose_index[p] >= 0) problem->poses[p].estimate = SE2(t[p], theta[p]);
  }
  for (int l = 0; l < num_points; ++l) {
    if (!held.point[l]) problem->points[l].estimate = t[num_poses + l];
  }
}

}  // namespace

constexpr internal::EnumNames<Initialisation, 5> kInitialisationNames{
    {{Initialisation::kFile, "file"},
     {Initialisation::kOdometry, "odometry"},
     {Initialisation::kTree, "tree"},
     {Initialisation::kChordal, "chordal"},
     {Initialisation::kIncremental, "incremental"}}};

std::string_view ToString(Initialisation init) {
  return internal::NameOf(kInitialisationNames, init, "unknown");
}

bool ParseInitialisation(std::string_view text, Initialisation* init) {
  return internal::ValueNamed(kInitialisationNames, text, init);
}

void Initialise(Initialisation init, Problem2D* problem) {
  switch (init) {
    case Initialisation::kFile:
      return;
    case Initialisation::kOdometry:
      InitialiseOdometry(problem);
      return;
    case Initialisation::kTree:
      InitialiseTree(problem);
      return;
    case Initialisation::kChordal:
      InitialiseChordal(problem);
      return;
    case Initialisation::kIncremental:
      throw std::invalid_argument(
          "Initialise: the incremental start needs a solver; call InitialiseStart "
          "(loopbench/ceres/incremental_start.h)");
  }
  throw std::invalid_argument("Initialise: unknown initialisation");
}

}  // namespace loopbench
