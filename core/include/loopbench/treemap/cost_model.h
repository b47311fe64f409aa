#pragma once

// The treemap optimiser's time model (docs/treemap.md §1.3): modelled seconds for one node QR over n stacked
// variables, c(n) = c0 + c1 n + c2 n^2 + c3 n^3, fitted to this machine's own QR timings. The optimiser
// only ever compares modelled costs, so its decisions are deterministic: the clock is read once, when the
// model is fitted, never during a run.

#include <vector>

namespace loopbench {

struct TreemapCostModel {
  // FitTreemapCostModel(MeasureQrTimes({4, 8, ..., 128}, 31)) on the development machine (AMD EPYC, 2
  // cores, g++ 12 -O3, Eigen 3.4 HouseholderQR): c(16) = 4.7 us, c(32) = 23 us, c(64) = 135 us, about 5x
  // faster than the original's fit (docs/treemap.md §1.3). experiments/treemap_building records a fresh fit.
  double c0 = 4.51e-7, c1 = 2.01e-8, c2 = 9.80e-9, c3 = 3.545e-10;
  // Modelled seconds of one node list recomputation over n stacked variables, b0 + b1 n: the optimiser's
  // budget currency (the original charged a flat 3.8 us). Our choice: b0 from a scratch SLAM-shaped run
  // here (0.74 us per recomputation with lists of about 30); b1 is an estimate, not a measurement, set so
  // that long lists (M3500's reach 200) are charged several times more.
  double bookkeeping = 0.3e-6, bookkeeping_per_variable = 0.02e-6;
  double operator()(int n) const { return c0 + n * (c1 + n * (c2 + n * c3)); }
  double Bookkeeping(int n) const { return bookkeeping + n * bookkeeping_per_variable; }
};

struct QrTiming {
  int n = 0;             // stacked variables: an (n + 1) x (n + 1) block, two children's triangles deep
  double seconds = 0.0;  // median over the repetitions
};

// Times the QR a node of n variables runs (2n x (n + 1), as when two triangles are stacked).
std::vector<QrTiming> MeasureQrTimes(const std::vector<int>& sizes, int repetitions = 21);

// Least squares on relative error (each sample weighted by 1 / seconds), so small and large nodes count
// alike. Needs at least 4 distinct sizes; throws std::invalid_argument otherwise.
TreemapCostModel FitTreemapCostModel(const std::vector<QrTiming>& samples);

}  // namespace loopbench
