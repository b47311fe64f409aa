#pragma once

// The fuzz harnesses, one function per target. Each takes one input; bad input must end in an InputError
// (the CLI's exit 3), which a harness swallows. Anything else escapes: another exception type, a broken
// invariant (a HarnessFailure), a crash or a sanitizer report. libFuzzer's entry (entry.cc) and the
// regression corpus' replay test (tests/corpus_replay_test.cc) both call them.

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace loopbench::fuzz {

// An invariant a harness checks failed (a bug, not bad input).
class HarnessFailure : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

// The readers on text: read, then write and read back (g2o, TORO: same vertices, edges and chi2).
void FuzzG2o(const std::uint8_t* data, std::size_t size);
void FuzzToro(const std::uint8_t* data, std::size_t size);
void FuzzIsam(const std::uint8_t* data, std::size_t size);
// DetectFileFormat and ReadProblemFile on a file; the first byte picks the extension it gets.
void FuzzFormat(const std::uint8_t* data, std::size_t size);
// A small g2o problem through every engine that takes it, for a few iterations each.
void FuzzEngines(const std::uint8_t* data, std::size_t size);

// "g2o" -> FuzzG2o, ...; nullptr for an unknown name. The names are the fuzz targets' (fuzz_<name>).
using Harness = void (*)(const std::uint8_t*, std::size_t);
Harness FindHarness(const std::string& name);

}  // namespace loopbench::fuzz
