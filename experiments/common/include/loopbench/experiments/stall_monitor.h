#pragma once

// Telling a slow step from a slow machine. A step's thread CPU time also counts the time its virtual CPU
// was held by the host (this VM reports no steal time), so an outlier alone does not say the step did more
// work. StallMonitor runs a thread that sleeps `period` at a time and records every wake-up later than
// `threshold`: while it was late, nothing of this process ran on time. ThreadUsage splits a step's time
// into user and kernel time and counts its page faults and context switches.

#include <mutex>
#include <thread>
#include <vector>

namespace loopbench::experiments {

// getrusage(RUSAGE_THREAD) of the calling thread; differences of two readings describe what happened
// between them.
struct ThreadUsage {
  double user_seconds = 0, system_seconds = 0;
  long minor_faults = 0, major_faults = 0, voluntary_switches = 0, involuntary_switches = 0;

  static ThreadUsage Now();
  ThreadUsage operator-(const ThreadUsage& earlier) const;
};

class StallMonitor {
 public:
  struct Stall {
    double start = 0, seconds = 0;  // steady clock (WallSeconds) when the wake-up was due, its lateness
  };

  explicit StallMonitor(double period = 1e-3, double threshold = 2e-3);
  ~StallMonitor();
  StallMonitor(const StallMonitor&) = delete;
  StallMonitor& operator=(const StallMonitor&) = delete;

  // Seconds of recorded stalls inside [from, to] (steady clock). Call after the interval has passed by
  // more than the threshold, since a stall is recorded when the monitor wakes up.
  double Overlap(double from, double to) const;
  std::vector<Stall> stalls() const;

 private:
  void Loop();

  const double period_, threshold_;
  mutable std::mutex mutex_;
  std::vector<Stall> stalls_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace loopbench::experiments
