#pragma once

// Heap accounting for the performance suite: every malloc-family call of the process (operator new and
// Eigen's aligned allocations included) is counted while an AllocationScope is open. The counts of a
// deterministic computation are deterministic for one binary and C library, so the suite reports them as
// gated counters. glibc only: the suite's executable interposes malloc and forwards to __libc_malloc.
//
// A scope is also the span that callgrind collects under `valgrind --collect-atstart=no` (scripts/bench.sh
// callgrind): the instructions of exactly one counted run, whatever the timed loop did.

#include <cstdint>

namespace loopbench::bench {

struct AllocationCounts {
  std::int64_t allocations = 0;
  std::int64_t bytes = 0;  // bytes requested by the allocations in the scope
  // Highest (allocated - freed) reached in the scope, from 0 at its start, in usable block sizes: may
  // differ by a little between identical runs (see alloc_counter.cc), so it has a tolerance in the gate.
  std::int64_t peak_bytes = 0;
};

// Not nestable, one thread at a time (the engines measured are single-threaded).
class AllocationScope {
 public:
  AllocationScope();
  ~AllocationScope();
  AllocationScope(const AllocationScope&) = delete;
  AllocationScope& operator=(const AllocationScope&) = delete;
  AllocationCounts counts() const;
};

}  // namespace loopbench::bench
