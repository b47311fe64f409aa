// The regression corpus (tests/corpus/TARGET/): inputs on which a fuzz harness (fuzz/harness.h) once
// crashed, hung or broke an invariant. Every input goes through every harness (the readers, format
// detection, the engines): each must end in a result or an InputError. Under LOOPBENCH_SANITIZE, ASan and
// UBSan watch the replay as they watched the fuzzer.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <typeinfo>
#include <vector>

#include "harness.h"
#include "loopbench/engine/registry.h"
#include "loopbench/io/g2o.h"
#include "loopbench/model/input_error.h"

namespace loopbench::fuzz {
namespace {

namespace fs = std::filesystem;

const char* const kHarnesses[] = {"g2o", "toro", "isam", "format", "engines"};

std::vector<fs::path> CorpusFiles() {
  std::vector<fs::path> files;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(LOOPBENCH_CORPUS_DIR))
    if (e.is_regular_file() && e.path().filename() != "README.md") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

std::string Contents(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST(CorpusReplay, EveryTargetDirectoryNamesAHarness) {
  for (const fs::directory_entry& e : fs::directory_iterator(LOOPBENCH_CORPUS_DIR)) {
    if (e.is_directory()) {
      EXPECT_NE(FindHarness(e.path().filename().string()), nullptr) << e.path();
    }
  }
}

TEST(CorpusReplay, EveryInputEndsInAResultOrAnInputError) {
  const std::vector<fs::path> files = CorpusFiles();
  ASSERT_FALSE(files.empty()) << "no inputs under " << LOOPBENCH_CORPUS_DIR;
  for (const fs::path& file : files) {
    const std::string data = Contents(file);
    for (const char* name : kHarnesses) {
      SCOPED_TRACE(file.string() + " through " + name);
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(data.data());
      try {
        FindHarness(name)(bytes, data.size());
      } catch (const std::exception& e) {
        ADD_FAILURE() << typeid(e).name() << ": " << e.what();
      }
    }
  }
}

// Observation information 1e200 on one axis beside 1 on the other, seen twice: treemap's absolute rows carry
// rounding of 1e84 into the weak axis, which its rank test catches; an InputError at the strongest record
// (line 2), not an internal error, nor a result.
TEST(CorpusReplay, TreemapRejectsOneAxisInformationBeyondDoublePrecisionAtItsRecord) {
  const fs::path file = fs::path(LOOPBENCH_CORPUS_DIR) / "engines/ekf_innovation_not_positive_definite";
  std::istringstream in(Contents(file));
  Problem2D problem = ReadG2o(in, file.string());
  const EngineOptions options;
  try {
    RunEngine("treemap", options, &problem);
    ADD_FAILURE() << "treemap returned a report";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file.string());
    EXPECT_EQ(e.line(), 2);
    EXPECT_NE(e.reason().find("double precision"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace loopbench::fuzz
