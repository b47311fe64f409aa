#include "alloc_counter.h"

#include <malloc.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <stdexcept>

// Callgrind's client requests cost a few instructions when not under valgrind; without the header (no
// valgrind package) they are not compiled in and `scripts/bench.sh callgrind` has nothing to count.
#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define LOOPBENCH_TOGGLE_COLLECT() CALLGRIND_TOGGLE_COLLECT
#else
#define LOOPBENCH_TOGGLE_COLLECT() \
  do {                             \
  } while (0)
#endif

namespace {

// Atomics because libraries may allocate on their own threads; relaxed because only totals matter.
std::atomic<bool> g_counting{false};
std::atomic<std::int64_t> g_allocations{0}, g_bytes{0}, g_live{0}, g_peak{0};

// `requested` is what the caller asked for: deterministic. The live total needs the size again at free,
// where only malloc_usable_size is known, so it uses that on both sides; a block's usable size depends on
// the allocator's state (glibc moves its mmap threshold as large blocks are freed), so the peak may vary by
// a little between identical runs.
[[maybe_unused]] void Allocated(void* ptr, std::size_t requested) {
  if (ptr == nullptr || !g_counting.load(std::memory_order_relaxed)) return;
  const auto size = static_cast<std::int64_t>(malloc_usable_size(ptr));
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  g_bytes.fetch_add(static_cast<std::int64_t>(requested), std::memory_order_relaxed);
  const std::int64_t live = g_live.fetch_add(size, std::memory_order_relaxed) + size;
  std::int64_t peak = g_peak.load(std::memory_order_relaxed);
  while (live > peak && !g_peak.compare_exchange_weak(peak, live, std::memory_order_relaxed)) {
  }
}

[[maybe_unused]] void Freeing(void* ptr) {
  if (ptr == nullptr || !g_counting.load(std::memory_order_relaxed)) return;
  g_live.fetch_sub(static_cast<std::int64_t>(malloc_usable_size(ptr)), std::memory_order_relaxed);
}

}  // namespace

// AddressSanitizer interposes malloc itself: under it nothing is counted (every count stays 0).
#ifndef __SANITIZE_ADDRESS__

// glibc's own entry points: the definitions below take precedence over libc's malloc for the whole
// process (the executable is searched first), and forward to these.
extern "C" {
void* __libc_malloc(std::size_t size);
void __libc_free(void* ptr);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void* __libc_valloc(std::size_t size);
void* __libc_pvalloc(std::size_t size);
}

extern "C" {

void* malloc(std::size_t size) {
  void* p = __libc_malloc(size);
  Allocated(p, size);
  return p;
}

void free(void* ptr) {
  Freeing(ptr);
  __libc_free(ptr);
}

void* calloc(std::size_t count, std::size_t size) {
  void* p = __libc_calloc(count, size);
  Allocated(p, count * size);
  return p;
}

void* realloc(void* ptr, std::size_t size) {
  Freeing(ptr);
  void* p = __libc_realloc(ptr, size);
  // On failure the old block is still allocated: count it back (as a new allocation of size 0).
  if (p != nullptr) {
    Allocated(p, size);
  } else if (size != 0) {
    Allocated(ptr, 0);
  }
  return p;
}

void* memalign(std::size_t alignment, std::size_t size) {
  void* p = __libc_memalign(alignment, size);
  Allocated(p, size);
  return p;
}

void* aligned_alloc(std::size_t alignment, std::size_t size) { return memalign(alignment, size); }

int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}

void* valloc(std::size_t size) {
  void* p = __libc_valloc(size);
  Allocated(p, size);
  return p;
}

void* pvalloc(std::size_t size) {
  void* p = __libc_pvalloc(size);
  Allocated(p, size);
  return p;
}

}  // extern "C"

#endif  // __SANITIZE_ADDRESS__

namespace loopbench::bench {

AllocationScope::AllocationScope() {
  if (g_counting.load()) throw std::logic_error("AllocationScope: scopes do not nest");
  g_allocations = 0;
  g_bytes = 0;
  g_live = 0;
  g_peak = 0;
  g_counting = true;
  LOOPBENCH_TOGGLE_COLLECT();
}

AllocationScope::~AllocationScope() {
  LOOPBENCH_TOGGLE_COLLECT();
  g_counting = false;
}

AllocationCounts AllocationScope::counts() const {
  return {g_allocations.load(), g_bytes.load(), g_peak.load()};
}

}  // namespace loopbench::bench
