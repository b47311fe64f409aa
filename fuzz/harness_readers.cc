// The reader harnesses: g2o, TORO and iSAM on text, format detection on a file.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "harness.h"
#include "loopbench/io/format.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/input_error.h"

namespace loopbench::fuzz {
namespace {


std::string Text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

void Expect(bool ok, const std::string& what) {
  if (!ok) throw HarnessFailure(what);
}

// Reads `text` in `format`; when it reads, writes it in the same format and, with `reread`, reads that back: the same
// vertices, edges and chi2. Writers may refuse a problem their format cannot hold (InputError).
void ReadWriteRead(FileFormat format, bool reread, const std::string& name, const std::string& text) {
  Problem2D problem;
  try {
    std::istringstream in(text);
    ReadSummary summary;
    problem = ReadProblem(in, name, format, ReadOptions{}, &summary);
  } catch (const InputError&) {
    return;
  }
  const double chi2 = Chi2(problem);
  Expect(std::isfinite(chi2), "a problem read with a non-finite chi2");
  std::ostringstream out;
  try {
    WriteProblem(problem, out, format);
  } catch (const InputError&) {
    return;
  }
  if (!reread) return;
  std::istringstream again(out.str());
  const Problem2D back = ReadProblem(again, name + " (written back)", format);
  Expect(back.poses.size() == problem.poses.size() && back.points.size() == problem.points.size(),
         "written back with other vertices");
  Expect(back.edges.size() == problem.edges.size() && back.observations.size() == problem.observations.size(),
         "written back with other edges");
  Expect(Chi2(back) == chi2, "written back with another chi2");
}

}  // namespace

void FuzzG2o(const std::uint8_t* data, std::size_t size) {
  ReadWriteRead(FileFormat::kG2o, true, "fuzz.g2o", Text(data, size));
}

void FuzzToro(const std::uint8_t* data, std::size_t size) {
  ReadWriteRead(FileFormat::kToro, true, "fuzz.graph", Text(data, size));
}

// iSAM keeps no vertex estimates, so what is written back starts elsewhere: written, not reread.
void FuzzIsam(const std::uint8_t* data, std::size_t size) {
  ReadWriteRead(FileFormat::kIsam, false, "fuzz.isam", Text(data, size));
}

void FuzzFormat(const std::uint8_t* data, std::size_t size) {
  static const char* kExtensions[] = {".g2o", ".graph", ".toro", ".isam", ".txt", ""};
  const char* ext = size == 0 ? "" : kExtensions[data[0] % 6];
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("loopbench_fuzz_" + std::to_string(getpid()) + ext);
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (size > 1) out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
    Expect(static_cast<bool>(out.flush()), "cannot write " + path.string());
  }
  try {
    const FileFormat format = DetectFileFormat(path.string());
    const Problem2D problem = ReadProblemFile(path.string(), format);
    Expect(std::isfinite(Chi2(problem)), "a problem read with a non-finite chi2");
  } catch (const InputError&) {
  }
  std::filesystem::remove(path);
}

Harness FindHarness(const std::string& name) {
  if (name == "g2o") return FuzzG2o;
  if (name == "toro") return FuzzToro;
  if (name == "isam") return FuzzIsam;
  if (name == "format") return FuzzFormat;
  if (name == "engines") return FuzzEngines;
  return nullptr;
}

}  // namespace loopbench::fuzz
