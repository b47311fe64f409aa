#include "loopbench/ceres/ground_truth.h"

#include <ceres/manifold_test_utils.h>
#include <ceres/solver.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "../core/src/ceres/cost_functions.h"  // internal header: no public include path
#include "loopbench/geometry/angles.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/problem2d_builder.h"
#include "loopbench/model/residuals.h"

namespace loopbench {
namespace {

using internal::CeresProblem2D;
using internal::ObservationCostFunction;
using internal::PoseEdgeCostFunction;
using internal::PoseManifold;

// Anisotropic, with off-diagonal terms: for it U^T U = Omega but L^T L != Omega (the Ceres-example trap).
Matrix3 Anisotropic() {
  Matrix3 info;
  info << 40.0, 7.0, 2.0,  //
      7.0, 300.0, -5.0,    //
      2.0, -5.0, 900.0;
  return info;
}

Matrix2 AnisotropicPoint() {
  Matrix2 info;
  info << 25.0, -6.0, -6.0, 4.0;
  return info;
}

// Central differences of f: R^n -> R^m at x, step h.
Eigen::MatrixXd CentralDifferences(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& f,
                                   const Eigen::VectorXd& x, double h = 1e-6) {
  const Eigen::VectorXd f0 = f(x);
  Eigen::MatrixXd J(f0.size(), x.size());
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    Eigen::VectorXd plus = x, minus = x;
    plus[k] += h;
    minus[k] -= h;
    J.col(k) = (f(plus) - f(minus)) / (2.0 * h);
  }
  return J;
}

// Evaluates a 2-block cost function; returns the residual and fills the two row-major Jacobians.
template <int R, int A, int B>
Eigen::Matrix<double, R, 1> EvaluateCost(const ceres::CostFunction& cost,
                                         const Eigen::Matrix<double, A, 1>& a,
                                         const Eigen::Matrix<double, B, 1>& b,
                                         Eigen::Matrix<double, R, A, Eigen::RowMajor>* J_a = nullptr,
                                         Eigen::Matrix<double, R, B, Eigen::RowMajor>* J_b = nullptr) {
  const double* parameters[2] = {a.data(), b.data()};
  double* jacobians[2] = {J_a ? J_a->data() : nullptr, J_b ? J_b->data() : nullptr};
  Eigen::Matrix<double, R, 1> r;
  EXPECT_TRUE(cost.Evaluate(parameters, r.data(), J_a || J_b ? jacobians : nullptr));
  return r;
}

TEST(SqrtInformation, IsTheUpperFactorOfTheInformation) {
  const Matrix3 omega = Anisotropic();
  const Matrix3 U = internal::SqrtInformation(omega);
  EXPECT_TRUE(U.isUpperTriangular());
  EXPECT_LT((U.transpose() * U - omega).norm(), 1e-12);
  // The Ceres pose_graph_2d whitening r = L e minimises e^T L^T L e, which is not e^T Omega e here.
  const Matrix3 L = omega.llt().matrixL();
  EXPECT_GT((L.transpose() * L - omega).norm(), 1.0);
}

TEST(SqrtInformation, RejectsAnIndefiniteMatrix) {
  Matrix3 bad = Matrix3::Identity();
  bad(2, 2) = -1.0;
  EXPECT_THROW(internal::SqrtInformation(bad), std::invalid_argument);
  EXPECT_THROW(PoseEdgeCostFunction(SE2(), bad), std::invalid_argument);
}

TEST(PoseEdgeCostFunction, ResidualNormSquaredIsTheChi2Term) {
  const SE2 z(1.0, 0.3, 0.4);
  const PoseEdgeCostFunction cost(z, Anisotropic());
  const Vector3 xi(0.2, -0.1, 0.3), xj(1.1, 0.5, 1.0);
  const Vector3 r = EvaluateCost<3, 3, 3>(cost, xi, xj);
  const Vector3 e = PoseEdgeError(SE2::FromVector(xi), SE2::FromVector(xj), z);
  ASSERT_GT(e.norm(), 0.1);
  EXPECT_NEAR(r.squaredNorm(), e.dot(Anisotropic() * e), 1e-9 * e.dot(Anisotropic() * e));
  // The L-whitened residual of the Ceres example would be off by far more than rounding.
  const Matrix3 L = Anisotropic().llt().matrixL();
  EXPECT_GT(std::abs((L * e).squaredNorm() - e.dot(Anisotropic() * e)), 1e-3);
}

TEST(PoseEdgeCostFunction, JacobiansMatchCentralDifferences) {
  const SE2 z(-0.7, 1.2, 2.9);
  const PoseEdgeCostFunction cost(z, Anisotropic());
  const Vector3 xi(0.4, -1.3, 2.2), xj(-0.5, 0.9, -2.8);  // heading difference across +-pi
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> J_r_xi, J_r_xj;
  EvaluateCost<3, 3, 3>(cost, xi, xj, &J_r_xi, &J_r_xj);
  const auto r_of_xi = [&](const Eigen::VectorXd& x) -> Eigen::VectorXd {
    return EvaluateCost<3, 3, 3>(cost, Vector3(x), xj);
  };
  const auto r_of_xj = [&](const Eigen::VectorXd& x) -> Eigen::VectorXd {
    return EvaluateCost<3, 3, 3>(cost, xi, Vector3(x));
  };
  EXPECT_LT((J_r_xi - CentralDifferences(r_of_xi, xi)).norm(), 1e-6 * J_r_xi.norm());
  EXPECT_LT((J_r_xj - CentralDifferences(r_of_xj, xj)).norm(), 1e-6 * J_r_xj.norm());
}

TEST(PoseEdgeCostFunction, FillsOnlyTheRequestedJacobians) {
  const PoseEdgeCostFunction cost(SE2(1.0, 0.0, 0.2), Anisotropic());
  const Vector3 xi(0.1, 0.2, 0.3), xj(1.0, 0.4, 0.6);
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> J_full, J_only;
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> J_i;
  EvaluateCost<3, 3, 3>(cost, xi, xj, &J_i, &J_full);
  J_only.setConstant(42.0);
  const double* parameters[2] = {xi.data(), xj.data()};
  double* jacobians[2] = {nullptr, J_only.data()};
  Vector3 r;
  ASSERT_TRUE(cost.Evaluate(parameters, r.data(), jacobians));
  EXPECT_EQ(J_only, J_full);
}

TEST(ObservationCostFunction, ResidualNormSquaredIsTheChi2Term) {
  const Vector2 z(2.0, -0.5);
  const ObservationCostFunction cost(z, AnisotropicPoint());
  const Vector3 x(0.3, 0.1, -0.8);
  const Vector2 l(1.0, 2.5);
  const Vector2 r = EvaluateCost<2, 3, 2>(cost, x, l);
  const Vector2 e = ObservationError(SE2::FromVector(x), l, z);
  ASSERT_GT(e.norm(), 0.1);
  EXPECT_NEAR(r.squaredNorm(), e.dot(AnisotropicPoint() * e), 1e-9 * e.dot(AnisotropicPoint() * e));
}

TEST(ObservationCostFunction, JacobiansMatchCentralDifferences) {
  const ObservationCostFunction cost(Vector2(2.0, -0.5), AnisotropicPoint());
  const Vector3 x(0.3, 0.1, 3.0);
  const Vector2 l(-1.0, 2.5);
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J_r_xi;
  Eigen::Matrix<double, 2, 2, Eigen::RowMajor> J_r_l;
  EvaluateCost<2, 3, 2>(cost, x, l, &J_r_xi, &J_r_l);
  const auto r_of_x = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
    return EvaluateCost<2, 3, 2>(cost, Vector3(v), l);
  };
  const auto r_of_l = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
    return EvaluateCost<2, 3, 2>(cost, x, Vector2(v));
  };
  EXPECT_LT((J_r_xi - CentralDifferences(r_of_x, x)).norm(), 1e-6 * J_r_xi.norm());
  EXPECT_LT((J_r_l - CentralDifferences(r_of_l, l)).norm(), 1e-6 * J_r_l.norm());
}

TEST(PoseManifold, PlusAndMinusWrapTheHeading) {
  const PoseManifold manifold;
  const double x[3] = {1.0, 2.0, 3.0};
  const double delta[3] = {0.5, -0.5, 0.5};
  double y[3];
  ASSERT_TRUE(manifold.Plus(x, delta, y));
  EXPECT_DOUBLE_EQ(y[0], 1.5);
  EXPECT_DOUBLE_EQ(y[1], 1.5);
  EXPECT_NEAR(y[2], 3.5 - 2.0 * std::numbers::pi, 1e-15);
  double d[3];
  ASSERT_TRUE(manifold.Minus(y, x, d));
  EXPECT_NEAR(d[0], 0.5, 1e-15);
  EXPECT_NEAR(d[1], -0.5, 1e-15);
  EXPECT_NEAR(d[2], 0.5, 1e-15);
}

TEST(PoseManifold, CeresInvariantsHold) {
  using namespace ceres;  // the macro names ceres' matchers and Vector unqualified
  const PoseManifold manifold;
  Vector x(3), delta(3), y(3);
  x << 0.3, -1.2, 2.9;
  delta << 0.1, 0.4, 0.2;
  y << -2.0, 0.5, -3.0;  // across the wrap from x
  EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, 1e-9);
}

// ---- SolveGroundTruth ----

// A loop of n poses on a circle (headings tangent), odometry, the closure and a chord; measurements with
// Gaussian noise of `sigma`; estimates at the truth. Points, when asked for, inside the loop and observed
// from every other pose.
struct LoopSpec {
  int poses = 10;
  int points = 0;
  double sigma = 0.0;
  Matrix3 info = Anisotropic();
  unsigned seed = 3;
};

struct Truth {
  std::vector<SE2> poses;
  std::vector<Vector2> points;
};

Problem2D MakeLoop(const LoopSpec& spec, Truth* truth = nullptr) {
  std::mt19937 rng(spec.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  Truth t;
  for (int k = 0; k < spec.poses; ++k) {
    const double phi = 2.0 * std::numbers::pi * k / spec.poses;
    t.poses.emplace_back(4.0 * std::cos(phi), 4.0 * std::sin(phi),
                         NormalizeAngle(phi + std::numbers::pi / 2));
  }
  for (int l = 0; l < spec.points; ++l) {
    const double phi = 2.0 * std::numbers::pi * (l + 0.5) / spec.points;
    t.points.emplace_back(2.5 * std::cos(phi), 2.5 * std::sin(phi));
  }
  Problem2DBuilder builder("loop");
  for (int k = 0; k < spec.poses; ++k) builder.AddPose(k, t.poses[k], 0);
  for (int l = 0; l < spec.points; ++l) builder.AddPoint(1000 + l, t.points[l], 0);
  const auto add_edge = [&](int i, int j) {
    const SE2 z = Between(t.poses[i], t.poses[j]);
    builder.AddEdge(i, j,
                    SE2(z.x() + spec.sigma * noise(rng), z.y() + spec.sigma * noise(rng),
                        z.theta() + spec.sigma * noise(rng)),
                    spec.info, 0);
  };
  for (int k = 0; k + 1 < spec.poses; ++k) add_edge(k, k + 1);
  add_edge(spec.poses - 1, 0);
  add_edge(spec.poses / 2, 1);  // a chord, given backwards
  for (int k = 0; k < spec.poses; k += 2) {
    for (int l = 0; l < spec.points; ++l) {
      const Vector2 z = InverseTransformPoint(t.poses[k], t.points[l]);
      builder.AddObservation(k, 1000 + l, z + spec.sigma * Vector2(noise(rng), noise(rng)),
                             AnisotropicPoint(), 0);
    }
  }
  if (truth) *truth = t;
  return std::move(builder).Build();
}

void Perturb(double sigma, unsigned seed, Problem2D* problem) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  for (int p = 1; p < static_cast<int>(problem->poses.size()); ++p) {
    const SE2& x = problem->poses[p].estimate;
    problem->poses[p].estimate = SE2(x.x() + noise(rng), x.y() + noise(rng), x.theta() + noise(rng));
  }
  for (PointVertex& point : problem->points) point.estimate += Vector2(noise(rng), noise(rng));
}

// A dense Gauss-Newton on the whitened residuals, with central-difference Jacobians (independent of the
// analytic ones), iterated to a step below 1e-13. Pose 0 (the gauge) is held.
void DenseGaussNewton(Problem2D* problem) {
  const int np = static_cast<int>(problem->poses.size()), nl = static_cast<int>(problem->points.size());
  const auto unpack = [&](const Eigen::VectorXd& v, Problem2D* out) {
    for (int p = 1; p < np; ++p) out->poses[p].estimate = SE2::FromVector(v.segment<3>(3 * (p - 1)));
    for (int l = 0; l < nl; ++l) out->points[l].estimate = v.segment<2>(3 * (np - 1) + 2 * l);
  };
  const auto residuals = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
    Problem2D x = *problem;
    unpack(v, &x);
    Eigen::VectorXd r(3 * x.edges.size() + 2 * x.observations.size());
    Eigen::Index k = 0;
    for (const PoseEdge& e : x.edges) {
      const Vector3 err = PoseEdgeError(x.poses[e.from].estimate, x.poses[e.to].estimate, e.measurement);
      r.segment<3>(k) = Matrix3(e.information.llt().matrixU()) * err;
      k += 3;
    }
    for (const Observation& o : x.observations) {
      const Vector2 err =
          ObservationError(x.poses[o.pose].estimate, x.points[o.point].estimate, o.measurement);
      r.segment<2>(k) = Matrix2(o.information.llt().matrixU()) * err;
      k += 2;
    }
    return r;
  };
  Eigen::VectorXd v(3 * (np - 1) + 2 * nl);
  for (int p = 1; p < np; ++p) {
    const SE2& x = problem->poses[p].estimate;
    v.segment<3>(3 * (p - 1)) = Vector3(x.x(), x.y(), x.theta());
  }
  for (int l = 0; l < nl; ++l) v.segment<2>(3 * (np - 1) + 2 * l) = problem->points[l].estimate;
  for (int it = 0; it < 100; ++it) {
    const Eigen::MatrixXd J = CentralDifferences(residuals, v);
    const Eigen::VectorXd step = (J.transpose() * J).ldlt().solve(-J.transpose() * residuals(v));
    v += step;
    if (step.norm() < 1e-13) break;
  }
  unpack(v, problem);
}

void ExpectSameEstimates(const Problem2D& expected, const Problem2D& actual, double tol) {
  for (std::size_t p = 0; p < expected.poses.size(); ++p) {
    const SE2& a = expected.poses[p].estimate;
    const SE2& b = actual.poses[p].estimate;
    EXPECT_NEAR(a.x(), b.x(), tol) << "pose " << p;
    EXPECT_NEAR(a.y(), b.y(), tol) << "pose " << p;
    EXPECT_NEAR(NormalizeAngle(a.theta() - b.theta()), 0.0, tol) << "pose " << p;
  }
  for (std::size_t l = 0; l < expected.points.size(); ++l) {
    EXPECT_LT((expected.points[l].estimate - actual.points[l].estimate).norm(), tol) << "point " << l;
  }
}

// Ceres stops on a relative cost decrease below function_tolerance (1e-12 by default), which leaves the
// states ~1e-8 from the optimum while chi2 is exact to ~1e-15; tests that compare states ask for more.
GroundTruthOptions TightOptions() {
  GroundTruthOptions options;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  return options;
}

GroundTruthOptions BestOptions() {
  GroundTruthOptions options;
  options.initialisations = GroundTruthOptions::Best();
  return options;
}

TEST(GroundTruthOptions, BestIsFileOdometryTreeChordalIncremental) {
  const std::vector<Initialisation> expected = {Initialisation::kFile, Initialisation::kOdometry,
                                                Initialisation::kTree, Initialisation::kChordal,
                                                Initialisation::kIncremental};
  EXPECT_EQ(GroundTruthOptions::Best(), expected);
  std::string error;
  EXPECT_TRUE(BestOptions().IsValid(&error)) << error;
  EXPECT_TRUE(GroundTruthOptions().IsValid(nullptr));
}

TEST(GroundTruthOptions, IsValidRejectsBadOptions) {
  std::vector<std::function<void(GroundTruthOptions*)>> breakers = {
      [](GroundTruthOptions* o) { o->initialisations.clear(); },
      [](GroundTruthOptions* o) { o->max_iterations = 0; },
      [](GroundTruthOptions* o) { o->function_tolerance = -1.0; },
      [](GroundTruthOptions* o) { o->gradient_tolerance = std::nan(""); },
      [](GroundTruthOptions* o) { o->parameter_tolerance = -1e-3; },
      [](GroundTruthOptions* o) { o->minima_tolerance = -1.0; },
      [](GroundTruthOptions* o) { o->num_threads = 0; },
  };
  for (std::size_t k = 0; k < breakers.size(); ++k) {
    GroundTruthOptions options;
    breakers[k](&options);
    std::string error;
    EXPECT_FALSE(options.IsValid(&error)) << k;
    EXPECT_FALSE(error.empty()) << k;
    EXPECT_FALSE(options.IsValid(nullptr)) << k;
    Problem2D problem = MakeLoop({});
    EXPECT_THROW(SolveGroundTruth(options, &problem), std::invalid_argument) << k;
  }
}

TEST(SolveGroundTruth, TwoConflictingEdgesMeetAtTheWeightedMean) {
  // min over x of 1 (x - 1)^2 + 3 (x - 2)^2: x = (1 + 6) / 4 = 1.75, chi2 = 0.75^2 + 3 * 0.25^2 = 0.75.
  Problem2DBuilder builder("two edges");
  builder.AddPose(0, SE2(), 0);
  builder.AddPose(1, SE2(0.3, -0.2, 0.4), 0);
  builder.AddEdge(0, 1, SE2(1.0, 0.0, 0.0), Matrix3::Identity(), 0);
  builder.AddEdge(0, 1, SE2(2.0, 0.0, 0.0), 3.0 * Matrix3::Identity(), 0);
  builder.Fix(0, 0);
  Problem2D problem = std::move(builder).Build();
  const GroundTruthSummary summary = SolveGroundTruth(GroundTruthOptions(), &problem);
  ASSERT_EQ(summary.runs.size(), 1u);
  EXPECT_TRUE(summary.best().converged) << summary.best().termination;
  // A state error d raises chi2 by 4 d^2: at chi2 = 0.75 a cost-based stop cannot resolve d below
  // ~sqrt(eps * 0.75 / 4) ~ 4e-9, so the states are checked to 1e-8 and chi2 to 1e-12.
  EXPECT_NEAR(problem.poses[1].estimate.x(), 1.75, 1e-8);
  EXPECT_NEAR(problem.poses[1].estimate.y(), 0.0, 1e-8);
  EXPECT_NEAR(problem.poses[1].estimate.theta(), 0.0, 1e-8);
  EXPECT_NEAR(summary.best().final_chi2, 0.75, 1e-12);
  EXPECT_NEAR(Chi2(problem), 0.75, 1e-12);
  EXPECT_FALSE(summary.distinct_minima);
}

TEST(SolveGroundTruth, NoiseFreeLoopFromAPerturbedStartReachesZero) {
  Truth truth;
  Problem2D problem = MakeLoop({.poses = 12, .points = 3}, &truth);
  Perturb(0.2, 11, &problem);
  const GroundTruthSummary summary = SolveGroundTruth(GroundTruthOptions(), &problem);
  EXPECT_GT(summary.best().initial_chi2, 1.0);
  EXPECT_LT(summary.best().final_chi2, 1e-16);
  EXPECT_TRUE(summary.best().converged) << summary.best().termination;
  Problem2D expected = problem;
  for (std::size_t p = 0; p < truth.poses.size(); ++p) expected.poses[p].estimate = truth.poses[p];
  for (std::size_t l = 0; l < truth.points.size(); ++l) expected.points[l].estimate = truth.points[l];
  ExpectSameEstimates(expected, problem, 1e-8);
}

TEST(SolveGroundTruth, LandmarkProblemMatchesDenseGaussNewton) {
  Problem2D problem = MakeLoop({.poses = 8, .points = 4, .sigma = 0.05});
  Problem2D reference = problem;
  DenseGaussNewton(&reference);
  Perturb(0.05, 5, &problem);
  const GroundTruthSummary summary = SolveGroundTruth(TightOptions(), &problem);
  EXPECT_GT(summary.best().final_chi2, 1.0);  // noisy: a real optimum, not zero
  EXPECT_NEAR(summary.best().final_chi2, Chi2(reference), 1e-9 * Chi2(reference));
  ExpectSameEstimates(reference, problem, 1e-8);
}

TEST(SolveGroundTruth, FinalChi2IsTwiceTheCeresFinalCost) {
  Problem2D problem = MakeLoop({.poses = 10, .points = 3, .sigma = 0.1});
  Initialise(Initialisation::kChordal, &problem);
  const double initial_chi2 = Chi2(problem);
  const GroundTruthOptions options;
  ceres::Solver::Summary ceres_summary;
  {
    CeresProblem2D ceres_problem(problem);
    double cost = 0.0;
    ceres_problem.problem().Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
    EXPECT_NEAR(2.0 * cost, initial_chi2, 1e-12 * initial_chi2);
    ceres::Solve(internal::MakeSolverOptions(options), &ceres_problem.problem(), &ceres_summary);
    ceres_problem.CopyEstimatesTo(&problem);
  }
  ASSERT_TRUE(ceres_summary.IsSolutionUsable()) << ceres_summary.message;
  EXPECT_NEAR(2.0 * ceres_summary.initial_cost, initial_chi2, 1e-12 * initial_chi2);
  EXPECT_NEAR(2.0 * ceres_summary.final_cost, Chi2(problem), 1e-12 * Chi2(problem));

  // SolveGroundTruth runs the same solve.
  Problem2D again = MakeLoop({.poses = 10, .points = 3, .sigma = 0.1});
  GroundTruthOptions chordal;
  chordal.initialisations = {Initialisation::kChordal};
  const GroundTruthSummary summary = SolveGroundTruth(chordal, &again);
  EXPECT_NEAR(summary.best().initial_chi2, initial_chi2, 1e-12 * initial_chi2);
  EXPECT_NEAR(summary.best().final_chi2, 2.0 * ceres_summary.final_cost, 1e-9 * summary.best().final_chi2);
  // Ceres' own iteration count; its step counters also count iteration 0.
  EXPECT_EQ(summary.best().iterations + 1, static_cast<int>(ceres_summary.iterations.size()));
  EXPECT_EQ(summary.best().iterations + 1,
            ceres_summary.num_successful_steps + ceres_summary.num_unsuccessful_steps);
}

// A noise-free loop of n poses whose file estimate has the right positions but headings wound once more
// around the loop (theta_k + 2 pi k / n). Descent cannot unwind it: each edge keeps a heading error of
// 2 pi / n, the positions settle on a doubly wound circle where every translation error vanishes, and chi2
// stalls at n * w * (2 pi / n)^2 = 4 pi^2 w / n. Odometry, tree and chordal starts reach chi2 = 0.
Problem2D WoundLoop(int n, double w, std::vector<SE2>* truth) {
  Problem2DBuilder builder("wound loop");
  truth->clear();
  for (int k = 0; k < n; ++k) {
    const double phi = 2.0 * std::numbers::pi * k / n;
    truth->emplace_back(4.0 * std::cos(phi), 4.0 * std::sin(phi), NormalizeAngle(phi + std::numbers::pi / 2));
  }
  for (int k = 0; k < n; ++k) {
    const SE2& t = (*truth)[k];
    builder.AddPose(k, SE2(t.translation(), NormalizeAngle(t.theta() + 2.0 * std::numbers::pi * k / n)), 0);
  }
  Matrix3 info = Matrix3::Identity();
  info(2, 2) = w;
  for (int k = 0; k < n; ++k) {
    builder.AddEdge(k, (k + 1) % n, Between((*truth)[k], (*truth)[(k + 1) % n]), info, 0);
  }
  return std::move(builder).Build();
}

TEST(SolveGroundTruth, BestModeEscapesTheLocalMinimumOfAWoundStart) {
  std::vector<SE2> truth;
  Problem2D problem = WoundLoop(8, 1.0, &truth);
  const GroundTruthSummary summary = SolveGroundTruth(BestOptions(), &problem);
  ASSERT_EQ(summary.runs.size(), 5u);
  const GroundTruthRun& file = summary.runs[0];
  ASSERT_EQ(file.initialisation, Initialisation::kFile);
  EXPECT_TRUE(file.converged) << file.termination;
  EXPECT_NEAR(file.final_chi2, 4.0 * std::numbers::pi * std::numbers::pi / 8.0, 1e-9);
  for (int k = 1; k < 5; ++k) {
    EXPECT_LT(summary.runs[k].final_chi2, 1e-20) << ToString(summary.runs[k].initialisation);
  }
  EXPECT_NE(summary.best().initialisation, Initialisation::kFile);
  EXPECT_TRUE(summary.distinct_minima);
  EXPECT_NE(summary.BriefReport().find("starts ended in different minima"), std::string::npos);
  // The best run's estimates are left in the problem.
  EXPECT_LT(Chi2(problem), 1e-20);
  for (int k = 0; k < 8; ++k) {
    EXPECT_NEAR((problem.poses[k].estimate.translation() - truth[k].translation()).norm(), 0.0, 1e-8) << k;
    EXPECT_NEAR(NormalizeAngle(problem.poses[k].estimate.theta() - truth[k].theta()), 0.0, 1e-8) << k;
  }
}

TEST(SolveGroundTruth, SameMinimumFromEveryStartIsNotDistinct) {
  for (double sigma : {0.0, 0.05}) {  // 0: every run ends at ~1e-30, which must not count as different
    Problem2D problem = MakeLoop({.poses = 12, .points = 2, .sigma = sigma});
    Perturb(0.1, 2, &problem);
    const GroundTruthSummary summary = SolveGroundTruth(BestOptions(), &problem);
    ASSERT_EQ(summary.runs.size(), 5u);
    EXPECT_FALSE(summary.distinct_minima) << summary.BriefReport();
    const std::string report = summary.BriefReport();
    EXPECT_NE(report.find("all starts reached the same minimum"), std::string::npos) << report;
    EXPECT_EQ(std::count(report.begin(), report.end(), '\n'), 6) << report;
    for (const GroundTruthRun& run : summary.runs) {
      EXPECT_TRUE(run.converged) << run.termination;
      EXPECT_GE(summary.best().final_chi2, 0.0);
      EXPECT_LE(summary.best().final_chi2, run.final_chi2);
      // A start already at the optimum (noise-free odometry, tree, chordal) takes 0 iterations.
      EXPECT_GE(run.iterations, run.initialisation == Initialisation::kFile ? 1 : 0);
      EXPECT_GT(run.seconds, 0.0);
    }
    EXPECT_GE(summary.seconds, summary.runs[0].seconds);
  }
}

TEST(SolveGroundTruth, CountsIterationsUpToTheCap) {
  Problem2D problem = MakeLoop({.poses = 10, .points = 2, .sigma = 0.05});
  Perturb(0.5, 4, &problem);
  GroundTruthOptions options;
  options.max_iterations = 2;
  const GroundTruthSummary summary = SolveGroundTruth(options, &problem);
  EXPECT_EQ(summary.best().iterations, 2);
  EXPECT_FALSE(summary.best().converged);
  EXPECT_NE(summary.best().termination.find("Maximum number of iterations"), std::string::npos)
      << summary.best().termination;
}

TEST(SolveGroundTruth, HandlesAProblemWithNothingToOptimise) {
  Problem2DBuilder builder("all fixed");
  builder.AddPose(0, SE2(), 0);
  builder.AddPose(1, SE2(1.0, 0.0, 0.0), 0);
  builder.AddEdge(0, 1, SE2(2.0, 0.0, 0.0), Matrix3::Identity(), 0);
  builder.Fix(0, 0);
  builder.Fix(1, 0);
  Problem2D problem = std::move(builder).Build();
  const GroundTruthSummary summary = SolveGroundTruth(BestOptions(), &problem);
  for (const GroundTruthRun& run : summary.runs) {
    EXPECT_EQ(run.iterations, 0) << ToString(run.initialisation);
    EXPECT_DOUBLE_EQ(run.final_chi2, 1.0) << ToString(run.initialisation);
    EXPECT_TRUE(run.converged) << run.termination;
  }
  EXPECT_FALSE(summary.distinct_minima);
  EXPECT_EQ(summary.best_run, 0);  // ties go to the earliest run
}

TEST(SolveGroundTruth, RecordsTheChi2OfEachStart) {
  Problem2D problem = MakeLoop({.poses = 10, .points = 2, .sigma = 0.05});
  Perturb(0.3, 9, &problem);
  const GroundTruthSummary summary = SolveGroundTruth(BestOptions(), &problem);
  for (const GroundTruthRun& run : summary.runs) {
    Problem2D start = MakeLoop({.poses = 10, .points = 2, .sigma = 0.05});
    Perturb(0.3, 9, &start);
    InitialiseStart(run.initialisation, IncrementalStartOptions(), &start);
    EXPECT_DOUBLE_EQ(run.initial_chi2, Chi2(start)) << ToString(run.initialisation);
  }
}

TEST(SolveGroundTruth, HoldsTheGaugePosesAndFixedPoints) {
  Problem2DBuilder builder("gauge");
  builder.AddPose(1, SE2(0.0, 0.0, 0.0), 0);
  builder.AddPose(2, SE2(1.0, 0.0, 0.0), 0);
  builder.AddPose(3, SE2(2.5, 0.3, 0.2), 0);  // fixed, off the measurements
  builder.AddPoint(10, Vector2(1.0, 1.0), 0);
  builder.AddPoint(11, Vector2(4.0, 4.0), 0);  // fixed, off the measurements
  builder.AddEdge(1, 2, SE2(1.0, 0.0, 0.0), Matrix3::Identity(), 0);
  builder.AddEdge(2, 3, SE2(1.0, 0.0, 0.0), Matrix3::Identity(), 0);
  builder.AddObservation(1, 10, Vector2(1.0, 1.0), Matrix2::Identity(), 0);
  builder.AddObservation(2, 11, Vector2(1.0, 1.0), Matrix2::Identity(), 0);
  builder.Fix(3, 0);
  builder.Fix(11, 0);
  Problem2D problem = std::move(builder).Build();
  const SE2 fixed_pose = problem.poses[problem.FindPose(3)].estimate;
  const Vector2 fixed_point = problem.points[problem.FindPoint(11)].estimate;
  const GroundTruthSummary summary = SolveGroundTruth(BestOptions(), &problem);
  EXPECT_EQ(problem.poses[problem.FindPose(3)].estimate.translation(), fixed_pose.translation());
  EXPECT_EQ(problem.poses[problem.FindPose(3)].estimate.theta(), fixed_pose.theta());
  EXPECT_EQ(problem.points[problem.FindPoint(11)].estimate, fixed_point);
  EXPECT_GT(summary.best().final_chi2, 0.1);  // the fixed point disagrees with the measurements
  EXPECT_NEAR(summary.best().final_chi2, Chi2(problem), 1e-12);
}

TEST(SolveGroundTruth, PrintsNothingOnStdout) {
  Problem2D problem = MakeLoop({.poses = 10, .points = 2, .sigma = 0.05});
  testing::internal::CaptureStdout();
  SolveGroundTruth(BestOptions(), &problem);
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
}

TEST(GroundTruthJson, WritesTheDocumentedKeys) {
  GroundTruthOptions options = BestOptions();
  const nlohmann::json o = ToJson(options);
  EXPECT_EQ(o.at("initialisations"), nlohmann::json({"file", "odometry", "tree", "chordal", "incremental"}));
  EXPECT_EQ(o.at("incremental").at("growth"), 1.1);
  EXPECT_EQ(o.at("max_iterations"), 200);
  EXPECT_EQ(o.at("function_tolerance"), 1e-12);
  EXPECT_EQ(o.at("gradient_tolerance"), 1e-12);
  EXPECT_EQ(o.at("parameter_tolerance"), 1e-12);
  EXPECT_EQ(o.at("minima_tolerance"), 1e-6);
  EXPECT_EQ(o.at("num_threads"), 1);

  std::vector<SE2> truth;
  Problem2D problem = WoundLoop(8, 1.0, &truth);
  const GroundTruthSummary summary = SolveGroundTruth(options, &problem);
  const nlohmann::json s = ToJson(summary);
  ASSERT_EQ(s.at("runs").size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) {
    const nlohmann::json& run = s.at("runs")[k];
    EXPECT_EQ(run.contains("start"), summary.runs[k].initialisation == Initialisation::kIncremental);
    EXPECT_EQ(run.at("init"), std::string(ToString(summary.runs[k].initialisation)));
    EXPECT_EQ(run.at("initial_chi2"), summary.runs[k].initial_chi2);
    EXPECT_EQ(run.at("final_chi2"), summary.runs[k].final_chi2);
    EXPECT_EQ(run.at("iterations"), summary.runs[k].iterations);
    EXPECT_EQ(run.at("seconds"), summary.runs[k].seconds);
    EXPECT_EQ(run.at("converged"), summary.runs[k].converged);
    EXPECT_EQ(run.at("termination"), summary.runs[k].termination);
  }
  EXPECT_EQ(s.at("best_init"), std::string(ToString(summary.best().initialisation)));
  EXPECT_EQ(s.at("initial_chi2"), summary.best().initial_chi2);
  EXPECT_EQ(s.at("final_chi2"), summary.best().final_chi2);
  EXPECT_EQ(s.at("iterations"), summary.best().iterations);
  EXPECT_EQ(s.at("seconds"), summary.seconds);
  EXPECT_EQ(s.at("converged"), summary.best().converged);
  EXPECT_EQ(s.at("distinct_minima"), true);
  EXPECT_TRUE(ToJson(GroundTruthSummary()).at("best_init").is_null());
}

}  // namespace
}  // namespace loopbench
