#include "common.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <utility>
#include <vector>

#include "commands.h"
#include "loopbench/model/input_error.h"

namespace loopbench::cli {

Problem2D ReadInput(const std::string& path, const std::string& format, const InputFlags& flags,
                    ReadSummary* summary, FileFormat* detected) {
  FileFormat f;
  if (format == "auto") {
    f = DetectFileFormat(path);
  } else if (!ParseFileFormat(format, &f)) {
    throw UsageError("unknown format '" + format + "'");
  }
  if (detected) *detected = f;
  ReadOptions options;
  options.strict = flags.strict;
  ReadSummary local;
  ReadSummary& read = summary != nullptr ? *summary : local;
  Problem2D problem = ReadProblemFile(path, f, options, &read);
  if (!flags.quiet) std::cerr << SkippedRecordWarnings(path, read);
  return problem;
}

std::string SkippedRecordWarnings(const std::string& path, const ReadSummary& summary) {
  std::vector<std::pair<std::string, SkippedTag>> tags(summary.skipped.begin(), summary.skipped.end());
  std::stable_sort(tags.begin(), tags.end(),
                   [](const auto& a, const auto& b) { return a.second.first_line < b.second.first_line; });
  std::string text;
  for (const auto& [tag, skipped] : tags) {
    const std::string records = std::to_string(skipped.count) + (skipped.count == 1 ? " record" : " records");
    const std::string first = "first at line " + std::to_string(skipped.first_line);
    text += "loopbench: warning: " + path + ": ";
    if (skipped.ignored.empty()) {
      text += "skipped " + records + " with unknown tag '" + tag + "' (" + first + ")";
    } else {
      text += "ignored " + records + " with tag '" + tag + "' (" + skipped.ignored +
              ", not read by loopbench; " + first + ")";
    }
    text += "; --strict makes this an error\n";
  }
  return text;
}

void MakeOutputDirectory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir, 0, "cannot create output directory: " + ec.message());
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
