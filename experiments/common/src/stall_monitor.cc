#include "loopbench/experiments/stall_monitor.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>

#include "loopbench/experiments/run_support.h"

namespace loopbench::experiments {
namespace {

double Seconds(const timeval& t) {
  return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
}

}  // namespace

ThreadUsage ThreadUsage::Now() {
  rusage r{};
  getrusage(RUSAGE_THREAD, &r);
  return {Seconds(r.ru_utime), Seconds(r.ru_stime), r.ru_minflt, r.ru_majflt, r.ru_nvcsw, r.ru_nivcsw};
}

ThreadUsage ThreadUsage::operator-(const ThreadUsage& e) const {
  return {user_seconds - e.user_seconds,
          system_seconds - e.system_seconds,
          minor_faults - e.minor_faults,
          major_faults - e.major_faults,
          voluntary_switches - e.voluntary_switches,
          involuntary_switches - e.involuntary_switches};
}

StallMonitor::StallMonitor(double period, double threshold)
    : period_(period), threshold_(threshold), thread_([this] { Loop(); }) {}

StallMonitor::~StallMonitor() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  thread_.join();
}

void StallMonitor::Loop() {
  const auto period = std::chrono::duration<double>(period_);
  for (;;) {
    const double due = WallSeconds() + period_;
    std::this_thread::sleep_for(period);
    const double late = WallSeconds() - due;
    std::lock_guard<std::mutex> lock(mutex_);
    if (stop_) return;
    if (late > threshold_) stalls_.push_back({due, late});
  }
}

double StallMonitor::Overlap(double from, double to) const {
  std::lock_guard<std::mutex> lock(mutex_);
  double sum = 0;
  for (const Stall& s : stalls_)
    sum += std::max(0.0, std::min(to, s.start + s.seconds) - std::max(from, s.start));
  return sum;
}

std::vector<StallMonitor::Stall> StallMonitor::stalls() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stalls_;
}

}  // namespace loopbench::experiments
