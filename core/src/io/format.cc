#include "loopbench/io/format.h"

#include <filesystem>
#include <fstream>
#include <ostream>
#include <stdexcept>
#include <string>

#include "io/text_records.h"
#include "io/toro_isam.h"
#include "loopbench/io/g2o.h"
#include "loopbench/model/input_error.h"
#include "report/enum_names.h"

namespace loopbench {
namespace {

enum class TagKind { kG2o, kToro, kIsam, kToroOrIsam, kUnknown };

TagKind ClassifyTag(const std::string& tag) {
  if (tag == "VERTEX2" || tag == "VERTEX" || tag == "EDGE" || tag == "EQUIV") return TagKind::kToro;
  if (tag == "ODOMETRY" || tag == "LANDMARK") return TagKind::kIsam;
  if (tag == "EDGE2") return TagKind::kToroOrIsam;  // TORO and iSAM both use it
  // g2o: FIX, VERTEX_SE2, VERTEX_XY, EDGE_SE2, EDGE_SE2_XY and the other g2o types (EDGE_PRIOR_SE2,
  // PARAMS_SE2OFFSET, VERTEX_SE3:QUAT, ...).
  if (tag == "FIX" || tag.rfind("VERTEX_", 0) == 0 || tag.rfind("EDGE_", 0) == 0 ||
      tag.rfind("PARAMS_", 0) == 0) {
    return TagKind::kG2o;
  }
  return TagKind::kUnknown;
}

bool FormatFromExtension(const std::string& path, FileFormat* format) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".g2o") {
    *format = FileFormat::kG2o;
  } else if (ext == ".graph" || ext == ".toro") {
    *format = FileFormat::kToro;
  } else if (ext == ".isam") {
    *format = FileFormat::kIsam;
  } else {
    return false;
  }
  return true;
}

}  // namespace

constexpr internal::EnumNames<FileFormat, 3> kFormatNames{
    {{FileFormat::kG2o, "g2o"}, {FileFormat::kToro, "toro"}, {FileFormat::kIsam, "isam"}}};

std::string_view ToString(FileFormat format) { return internal::NameOf(kFormatNames, format, "unknown"); }

bool ParseFileFormat(std::string_view text, FileFormat* format) {
  return internal::ValueNamed(kFormatNames, text, format);
}

// The first decisive tag wins. EDGE2 alone is ambiguous (TORO and iSAM): keep looking for a VERTEX2 or
// ODOMETRY/LANDMARK record, then ask the extension; a file of EDGE2 records only and no vertices can only be
// read as iSAM (TORO needs vertex records).
FileFormat DetectFileFormat(const std::string& path) {
  std::ifstream in = internal::OpenInputFile(path);
  internal::RecordReader reader(in, path);
  internal::Record record;
  bool saw_edge2 = false;
  std::string first_unknown;
  int first_unknown_line = 0;
  while (reader.Next(&record)) {
    switch (ClassifyTag(record.tag())) {
      case TagKind::kG2o:
        return FileFormat::kG2o;
      case TagKind::kToro:
        return FileFormat::kToro;
      case TagKind::kIsam:
        return FileFormat::kIsam;
      case TagKind::kToroOrIsam:
        saw_edge2 = true;
        break;
      case TagKind::kUnknown:
        if (first_unknown.empty()) {
          first_unknown = record.tag();
          first_unknown_line = record.line;
        }
        break;
    }
  }
  if (saw_edge2) {
    FileFormat format;
    if (FormatFromExtension(path, &format) && format != FileFormat::kG2o) return format;
    return FileFormat::kIsam;
  }
  if (!first_unknown.empty()) {
    throw InputError(path, first_unknown_line,
                     "cannot detect the file format: unknown tag '" + first_unknown +
                         "' (expected g2o, TORO or iSAM records)");
  }
  throw InputError(path, 0, "cannot detect the file format: the file has no records");
}

Problem2D ReadProblem(std::istream& in, const std::string& name, FileFormat format, const ReadOptions& options,
                      ReadSummary* summary) {
  switch (format) {
    case FileFormat::kG2o:
      return ReadG2o(in, name, options, summary);
    case FileFormat::kToro:
      return internal::ReadToro(in, name, options, summary);
    case FileFormat::kIsam:
      return internal::ReadIsam(in, name, options, summary);
  }
  throw InputError(name, 0, "unknown file format");
}

void WriteProblem(const Problem2D& problem, std::ostream& out, FileFormat format) {
  switch (format) {
    case FileFormat::kG2o:
      return WriteG2o(problem, out);
    case FileFormat::kToro:
      return internal::WriteToro(problem, out);
    case FileFormat::kIsam:
      return internal::WriteIsam(problem, out);
  }
  throw std::invalid_argument("WriteProblem: unknown file format");
}

Problem2D ReadProblemFile(const std::string& path, FileFormat format, const ReadOptions& options,
                          ReadSummary* summary) {
  std::ifstream in = internal::OpenInputFile(path);
  return ReadProblem(in, path, format, options, summary);
}

void WriteProblemFile(const Problem2D& problem, const std::string& path, FileFormat format) {
  internal::WriteOutputFile(path, [&](std::ostream& out) { WriteProblem(problem, out, format); });
}

}  // namespace loopbench
