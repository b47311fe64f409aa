#include "slow_steps.h"

#include <algorithm>
#include <nlohmann/json.hpp>

namespace loopbench::million_loop {

void SlowSteps::Add(int step, double wall_start, double wall, double cpu,
                    const experiments::ThreadUsage& usage, const Slam2DStepRecord& record) {
  if (cpu > threshold_) steps_.push_back({step, wall_start, wall, cpu, usage, record});
}

nlohmann::json SlowSteps::ToJson(const experiments::StallMonitor& monitor) const {
  nlohmann::json steps = nlohmann::json::array();
  int over = 0, over_without_stall = 0;
  constexpr double kOriginalSlowest = 21e-3;  // the original's slowest step, seconds
  for (const Step& s : steps_) {
    const double stall = monitor.Overlap(s.wall_start, s.wall_start + s.wall);
    if (s.cpu > kOriginalSlowest) ++over;
    if (s.cpu - stall > kOriginalSlowest) ++over_without_stall;
    const Slam2DStepRecord& r = s.record;
    steps.push_back({{"step", s.step},
                     {"cpu_ms", 1e3 * s.cpu},
                     {"wall_ms", 1e3 * s.wall},
                     {"stall_ms", 1e3 * stall},
                     {"user_ms", 1e3 * s.usage.user_seconds},
                     {"system_ms", 1e3 * s.usage.system_seconds},
                     {"minor_faults", s.usage.minor_faults},
                     {"major_faults", s.usage.major_faults},
                     {"involuntary_switches", s.usage.involuntary_switches},
                     {"bookkeeping_ms", 1e3 * (r.bookkeeping_seconds + r.relinearize_seconds)},
                     {"update_ms", 1e3 * r.update_seconds},
                     {"estimate_ms", 1e3 * r.estimate_seconds},
                     {"modelled_ms", 1e3 * r.work.modelled_seconds}});
  }
  const std::vector<experiments::StallMonitor::Stall> stalls = monitor.stalls();
  double total = 0, longest = 0;
  for (const auto& s : stalls) total += s.seconds, longest = std::max(longest, s.seconds);
  return {{"threshold_ms", 1e3 * threshold_},
          {"steps", steps},
          {"over_21_ms", over},
          {"over_21_ms_without_stall", over_without_stall},
          {"stalls", {{"count", stalls.size()}, {"total_ms", 1e3 * total}, {"longest_ms", 1e3 * longest}}}};
}

}  // namespace loopbench::million_loop
