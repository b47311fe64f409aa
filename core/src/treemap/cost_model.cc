#include "loopbench/treemap/cost_model.h"

#include <Eigen/QR>
#include <algorithm>
#include <chrono>
#include <random>
#include <set>
#include <stdexcept>

namespace loopbench {

std::vector<QrTiming> MeasureQrTimes(const std::vector<int>& sizes, int repetitions) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> normal;
  std::vector<QrTiming> timings;
  for (int n : sizes) {
    Eigen::MatrixXd block(2 * n, n + 1);
    for (Eigen::Index i = 0; i < block.size(); ++i) block.data()[i] = normal(rng);
    std::vector<double> seconds;
    double sink = 0.0;
    for (int r = 0; r < repetitions; ++r) {
      // Enough QRs per sample to rise above the clock's resolution.
      const int inner = std::max(1, 20000 / ((n + 1) * (n + 1)));
      const auto start = std::chrono::steady_clock::now();
      for (int k = 0; k < inner; ++k) {
        const Eigen::HouseholderQR<Eigen::MatrixXd> qr(block);
        sink += qr.matrixQR()(0, 0);
      }
      seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() /
                        inner);
    }
    std::nth_element(seconds.begin(), seconds.begin() + repetitions / 2, seconds.end());
    timings.push_back({n, seconds[repetitions / 2] + 0.0 * sink});
  }
  return timings;
}

TreemapCostModel FitTreemapCostModel(const std::vector<QrTiming>& samples) {
  std::set<int> distinct;
  for (const QrTiming& s : samples) {
    if (s.n < 0 || !(s.seconds > 0.0)) throw std::invalid_argument("FitTreemapCostModel: bad sample");
    distinct.insert(s.n);
  }
  if (distinct.size() < 4) throw std::invalid_argument("FitTreemapCostModel: needs 4 distinct sizes");
  Eigen::MatrixXd a(samples.size(), 4);
  Eigen::VectorXd b(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    const double n = samples[i].n, w = 1.0 / samples[i].seconds;
    a.row(static_cast<Eigen::Index>(i)) << w, w * n, w * n * n, w * n * n * n;
    b[static_cast<Eigen::Index>(i)] = 1.0;
  }
  const Eigen::Vector4d c = a.colPivHouseholderQr().solve(b);
  TreemapCostModel model;
  model.c0 = c[0], model.c1 = c[1], model.c2 = c[2], model.c3 = c[3];
  return model;
}

}  // namespace loopbench
