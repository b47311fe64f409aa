#pragma once

// Template body of RunIterations (model/iterative.h).

#include <chrono>

namespace loopbench {

template <typename Iterate, typename Chi2>
IterativeSummary RunIterations(const std::string& engine, const StoppingRule& rule, Iterate&& iterate,
                               Chi2&& chi2) {
  using Clock = std::chrono::steady_clock;
  IterativeSummary s;
  s.engine = engine;
  s.initial_chi2 = s.final_chi2 = chi2();
  s.trace.push_back({0, 0.0, s.initial_chi2});
  if (rule.observer) rule.observer(s.trace.back());
  s.stop_reason = "max_iterations";
  double previous = s.initial_chi2;
  while (s.iterations < rule.max_iterations) {
    const auto start = Clock::now();
    iterate(s.iterations + 1);
    s.seconds += std::chrono::duration<double>(Clock::now() - start).count();
    ++s.iterations;
    s.final_chi2 = chi2();
    s.trace.push_back({s.iterations, s.seconds, s.final_chi2});
    if (rule.observer) rule.observer(s.trace.back());
    // Converged: chi2 went down, by less than the stated fraction (an increase is not convergence).
    if (rule.relative_decrease > 0.0 && s.iterations >= rule.min_iterations && s.final_chi2 <= previous &&
        previous - s.final_chi2 < rule.relative_decrease * previous) {
      s.converged = true;
      s.stop_reason = "relative_decrease";
      break;
    }
    if (rule.max_seconds > 0.0 && s.seconds >= rule.max_seconds) {
      s.stop_reason = "max_seconds";
      break;
    }
    previous = s.final_chi2;
  }
  return s;
}

}  // namespace loopbench
