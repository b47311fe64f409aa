// libFuzzer's entry point for one harness, named at compile time (LOOPBENCH_FUZZ_TARGET, see CMakeLists).

#include <cstdlib>

#include "harness.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const loopbench::fuzz::Harness harness = loopbench::fuzz::FindHarness(LOOPBENCH_FUZZ_TARGET);
  if (harness == nullptr) std::abort();
  harness(data, size);
  return 0;
}
