#include "loopbench/gn/gauss_newton.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <type_traits>

#include "gn/cholmod_factor.h"
#include "gn/normal_equations.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/input_error.h"
#include "loopbench/model/invalid.h"
#include "loopbench/model/validate.h"
#include "loopbench/report/json_fields.h"

namespace loopbench {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// Adds the time of `f()` to *seconds and returns its result.
template <typename F>
auto Timed(double* seconds, F&& f) {
  const auto start = Clock::now();
  if constexpr (std::is_void_v<decltype(f())>) {
    f();
    *seconds += Since(start);
  } else {
    auto r = f();
    *seconds += Since(start);
    return r;
  }
}

double MaxNorm(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

double StateMaxNorm(const Problem2D& problem) {
  double m = 0.0;
  for (const PoseVertex& v : problem.poses)
    m = std::max({m, std::abs(v.estimate.x()), std::abs(v.estimate.y()), std::abs(v.estimate.theta())});
  for (const PointVertex& v : problem.points) m = std::max(m, v.estimate.cwiseAbs().maxCoeff());
  return m;
}

// The estimates alone, to undo a rejected step.
struct Estimates {
  std::vector<SE2> poses;
  std::vector<Vector2> points;
  void Save(const Problem2D& p) {
    poses.resize(p.poses.size());
    points.resize(p.points.size());
    for (size_t k = 0; k < poses.size(); ++k) poses[k] = p.poses[k].estimate;
    for (size_t k = 0; k < points.size(); ++k) points[k] = p.points[k].estimate;
  }
  void Restore(Problem2D* p) const {
    for (size_t k = 0; k < poses.size(); ++k) p->poses[k].estimate = poses[k];
    for (size_t k = 0; k < points.size(); ++k) p->points[k].estimate = points[k];
  }
};

// One run: the normal equations at the current estimate, damped by lambda on demand.
class Solver {
 public:
  Solver(const GaussNewtonOptions& o, Problem2D* problem, GaussNewtonSummary* s)
      : o_(o),
        problem_(problem),
        s_(s),
        equations_(*problem),
        factor_(equations_.size(), equations_.col_ptr(), equations_.row_index(), o.supernodal) {
    s_->variables = equations_.size();
    s_->nonzeros = static_cast<long long>(equations_.row_index().size());
    s_->supernodal = factor_.supernodal();
  }

  void Run(Clock::time_point start);

 private:
  void Linearize() {
    Timed(&s_->assembly_seconds, [&] { equations_.Assemble(*problem_, factor_.values(), &g_); });
    diagonal_.resize(equations_.size());
    double largest = 0.0;
    for (int k = 0; k < equations_.size(); ++k) {
      diagonal_[k] = factor_.values()[equations_.diagonal()[k]];
      largest = std::max(largest, diagonal_[k]);
    }
    floor_ = 1e-12 * largest;
  }
  // H + lambda D, D = diag(H) (at least floor_).
  void Damp() {
    for (int k = 0; k < equations_.size(); ++k)
      factor_.values()[equations_.diagonal()[k]] = diagonal_[k] + lambda_ * std::max(diagonal_[k], floor_);
  }
  // More damping after a failed step; false when it is exhausted.
  bool IncreaseDamping() {
    ++s_->rejected_steps;
    lambda_ = lambda_ > 0.0 ? lambda_ * nu_ : o_.initial_lambda;
    nu_ *= 2.0;
    if (lambda_ > o_.max_lambda || lambda_ == 0.0) {
      s_->stop_reason = "damping_exhausted";
      return false;
    }
    return true;
  }
  // Predicted chi2 decrease of step dx: -g.dx + lambda dx^T D dx (chi2 is twice the usual cost).
  double PredictedDecrease() const {
    double p = 0.0;
    for (int k = 0; k < equations_.size(); ++k)
      p += -g_[k] * dx_[k] + lambda_ * std::max(diagonal_[k], floor_) * dx_[k] * dx_[k];
    return p;
  }

  const GaussNewtonOptions& o_;
  Problem2D* problem_;
  GaussNewtonSummary* s_;
  internal::NormalEquations equations_;
  internal::CholmodFactor factor_;
  std::vector<double> g_, rhs_, dx_, diagonal_;
  double floor_ = 0.0;
  double lambda_ = 0.0, nu_ = 2.0;
  Estimates saved_;
};

void Solver::Run(Clock::time_point start) {
  double chi2 = s_->initial_chi2;
  s_->trace.push_back({0, Since(start), chi2});
  s_->setup_seconds = Since(start);
  Linearize();
  s_->stop_reason = "max_iterations";
  while (s_->iterations < o_.max_iterations) {
    ++s_->iterations;
    Damp();
    if (!Timed(&s_->factor_seconds, [&] { return factor_.Factorize(); })) {
      if (!IncreaseDamping()) break;
      continue;
    }
    rhs_.resize(g_.size());
    for (size_t k = 0; k < g_.size(); ++k) rhs_[k] = -g_[k];
    Timed(&s_->solve_seconds, [&] { factor_.Solve(rhs_, &dx_); });
    if (MaxNorm(dx_) <= o_.step_tolerance * (1.0 + StateMaxNorm(*problem_))) {
      s_->converged = true;
      s_->stop_reason = "step_tolerance";
      break;
    }
    saved_.Save(*problem_);
    equations_.Apply(dx_, problem_);
    const double trial = Timed(&s_->evaluate_seconds, [&] { return Chi2(*problem_); });
    if (!(trial <= chi2)) {  // also NaN
      saved_.Restore(problem_);
      if (std::isfinite(trial) && trial - chi2 <= o_.function_tolerance * chi2) {
        s_->converged = true;  // at the optimum, to rounding: the step no longer helps
        s_->stop_reason = "function_tolerance";
        break;
      }
      if (!IncreaseDamping()) break;
      continue;
    }
    ++s_->accepted_steps;
    if (lambda_ > 0.0) {
      const double rho = (chi2 - trial) / std::max(PredictedDecrease(), 1e-300);
      lambda_ *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
      nu_ = 2.0;
    }
    const double decrease = chi2 - trial;
    chi2 = trial;
    s_->trace.push_back({s_->iterations, Since(start), chi2});
    if (o_.observer) o_.observer(s_->trace.back());
    if (decrease <= o_.function_tolerance * (chi2 + decrease)) {
      s_->converged = true;
      s_->stop_reason = "function_tolerance";
      break;
    }
    Linearize();
  }
  s_->final_lambda = lambda_;
  s_->factor_nonzeros = factor_.factor_nonzeros();
}

}  // namespace

bool GaussNewtonOptions::IsValid(std::string* error) const {
  auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (max_iterations < 0) return Invalid(error, "max_iterations must be >= 0");
  if (!non_negative(function_tolerance)) return Invalid(error, "function_tolerance must be finite and >= 0");
  if (!non_negative(step_tolerance)) return Invalid(error, "step_tolerance must be finite and >= 0");
  if (!(std::isfinite(initial_lambda) && initial_lambda > 0.0))
    return Invalid(error, "initial_lambda must be > 0");
  if (!(std::isfinite(max_lambda) && max_lambda >= initial_lambda))
    return Invalid(error, "max_lambda must be finite and >= initial_lambda");
  return true;
}

std::string GaussNewtonSummary::BriefReport() const {
  char line[256];
  std::snprintf(line, sizeof(line), "gn: chi2 %.10g -> %.10g, %d iterations (%d rejected), %.3f s, %s",
                initial_chi2, final_chi2, iterations, rejected_steps, seconds, stop_reason.c_str());
  return line;
}

// Every index a term uses names a vertex: checked before the first chi2, which would read past the ends.
static void CheckIndices(const Problem2D& problem) {
  const int np = static_cast<int>(problem.poses.size()), nl = static_cast<int>(problem.points.size());
  auto check = [&](int index, int size, const char* what) {
    if (index < 0 || index >= size) {
      throw std::invalid_argument(std::string("SolveGaussNewton: ") + what + " index out of range in " +
                                  problem.source);
    }
  };
  for (const PoseEdge& e : problem.edges) check(e.from, np, "pose"), check(e.to, np, "pose");
  for (const Observation& o : problem.observations) check(o.pose, np, "pose"), check(o.point, nl, "point");
  for (int p : problem.fixed_poses) check(p, np, "fixed pose");
  for (int l : problem.fixed_points) check(l, nl, "fixed point");
}

GaussNewtonSummary SolveGaussNewton(const GaussNewtonOptions& options, Problem2D* problem) {
  if (std::string why; !options.IsValid(&why)) throw std::invalid_argument("SolveGaussNewton: " + why);
  CheckIndices(*problem);
  const auto start = Clock::now();
  GaussNewtonSummary s;
  s.initial_chi2 = Chi2(*problem);
  if (!std::isfinite(s.initial_chi2)) {
    // Bad input, as the readers would have said: at the first record whose term is not finite.
    ValidateChi2(*problem);
    throw InputError(problem->source, 0, "gn: chi2 at the start is not finite");
  }
  const size_t fixed = problem->GaugePoses().size() + problem->fixed_points.size();
  if (fixed >= problem->poses.size() + problem->points.size()) {
    s.converged = true;
    s.stop_reason = "no_variables";
    s.trace.push_back({0, 0.0, s.initial_chi2});
  } else {
    Solver solver(options, problem, &s);
    solver.Run(start);
  }
  s.final_chi2 = Chi2(*problem);
  s.seconds = Since(start);
  return s;
}

LOOPBENCH_JSON_FIELDS(GaussNewtonOptions, max_iterations, function_tolerance, step_tolerance, initial_lambda,
                      max_lambda, supernodal)
LOOPBENCH_JSON_FIELDS(GaussNewtonSummary, iterations, accepted_steps, rejected_steps, seconds, initial_chi2,
                      final_chi2, converged, stop_reason, final_lambda, variables, nonzeros, factor_nonzeros,
                      supernodal, trace)

nlohmann::json ToJson(const GaussNewtonOptions& o) { return o; }

nlohmann::json ToJson(const GaussNewtonSummary& s) {
  nlohmann::json j = s;
  j["phase_seconds"] = {{"setup", s.setup_seconds},
                        {"assembly", s.assembly_seconds},
                        {"factorization", s.factor_seconds},
                        {"solve", s.solve_seconds},
                        {"evaluate", s.evaluate_seconds}};
  return j;
}

}  // namespace loopbench
