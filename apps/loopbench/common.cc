#include "common.h"

#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>

#include "commands.h"
#include "loopbench/model/input_error.h"

namespace loopbench::cli {

Problem2D ReadInput(const std::string& path, const std::string& format, bool strict, ReadSummary* summary,
                    FileFormat* detected) {
  FileFormat f;
  if (format == "auto") {
    f = DetectFileFormat(path);
  } else if (!ParseFileFormat(format, &f)) {
    throw UsageError("unknown format '" + format + "'");
  }
  if (detected) *detected = f;
  ReadOptions options;
  options.strict = strict;
  return ReadProblemFile(path, f, options, summary);
}

void WriteText(const std::string& path, const std::string& text) {
  if (path.empty()) {
    std::cout << text;
    return;
  }
  std::ofstream out(path);
  if (!out) throw InputError(path, 0, std::string("cannot open for writing: ") + std::strerror(errno));
  out << text;
  if (!out.flush()) throw InputError(path, 0, "write failed");
}

void Progress(const std::string& message) {
  static const bool enabled = isatty(STDERR_FILENO) && std::getenv("CI") == nullptr;
  if (enabled) std::cerr << message << "\n";
}

}  // namespace loopbench::cli
