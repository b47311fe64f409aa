#include "io/text_records.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <istream>
#include <ostream>
#include <system_error>
#include <utility>

#include "loopbench/model/input_error.h"

namespace loopbench::internal {
namespace {

std::string ValueLabel(const Record& record, std::size_t i, const char* what) {
  std::string label = record.tag() + ": value " + std::to_string(i);
  if (what != nullptr) label += std::string(" (") + what + ")";
  return label;
}

// The token for value i, or a "truncated" error naming how many values there are.
std::string_view Token(const Record& record, std::size_t i) {
  if (i >= record.tokens.size()) {
    record.Fail("truncated " + record.tag() + " record: expected at least " + std::to_string(i) +
                " values after the tag, found " + std::to_string(record.num_values()));
  }
  return record.tokens[i];
}

// from_chars does not take a leading '+'; accept one (but not "+-1" or "++1").
std::string_view StripPlus(std::string_view text) {
  if (text.size() > 1 && text[0] == '+' && text[1] != '+' && text[1] != '-') text.remove_prefix(1);
  return text;
}

// "<what>: <strerror(errno)>" for a failed file operation.
std::string SystemError(const char* what, int error) {
  return std::string(what) + ": " + (error != 0 ? std::strerror(error) : "unknown error");
}

}  // namespace

void Record::Fail(const std::string& reason) const { throw InputError(*source, line, reason); }

RecordReader::RecordReader(std::istream& in, std::string source, std::string_view strip)
    : in_(in), source_(std::move(source)), strip_(strip) {}

bool RecordReader::Next(Record* record) {
  record->source = &source_;
  while (std::getline(in_, buffer_)) {
    ++line_;
    // A UTF-8 byte-order mark is not part of the first tag.
    if (line_ == 1 && buffer_.rfind("\xEF\xBB\xBF", 0) == 0) buffer_.erase(0, 3);
    if (!strip_.empty()) {
      for (char& c : buffer_) {
        if (strip_.find(c) != std::string::npos) c = ' ';
      }
    }
    record->line = line_;
    record->tokens.clear();
    // One pass over the line; whitespace is ' ' and '\t' .. '\r' (\t \n \v \f \r).
    const auto space = [](char c) { return c == ' ' || (c >= '\t' && c <= '\r'); };
    const char* p = buffer_.data();
    const char* const end = p + buffer_.size();
    while (true) {
      while (p != end && space(*p)) ++p;
      if (p == end || *p == '#') break;  // end of line or comment
      const char* const begin = p;
      while (p != end && !space(*p)) ++p;
      record->tokens.emplace_back(begin, static_cast<std::size_t>(p - begin));
    }
    if (!record->tokens.empty()) {
      record->tag_text.assign(record->tokens[0]);
      return true;
    }
  }
  if (in_.bad()) throw InputError(source_, line_, "read error after this line");
  return false;
}

void ExpectValues(const Record& record, std::size_t n) {
  const std::size_t found = record.num_values();
  if (found < n) {
    record.Fail("truncated " + record.tag() + " record: expected " + std::to_string(n) +
                " values after the tag, found " + std::to_string(found));
  }
  if (found > n) {
    record.Fail("extra values in " + record.tag() + " record: expected " + std::to_string(n) +
                " values after the tag, found " + std::to_string(found) + " (first extra: '" +
                std::string(record.tokens[n + 1]) + "')");
  }
}

void ExpectAtLeastValues(const Record& record, std::size_t n) {
  const std::size_t found = record.num_values();
  if (found < n) {
    record.Fail("truncated " + record.tag() + " record: expected at least " + std::to_string(n) +
                " values after the tag, found " + std::to_string(found));
  }
}

namespace {

// Value i as a T by std::from_chars, the whole token (a leading '+' allowed); the errors say the value is
// out of `range` or is not `kind`.
template <typename T>
T ParseNumber(const Record& record, std::size_t i, const char* what, const char* range, const char* kind) {
  const std::string_view token = Token(record, i);
  const std::string_view text = StripPlus(token);
  T value{};
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec == std::errc() && ptr == text.data() + text.size()) return value;
  const std::string quoted = ValueLabel(record, i, what) + " '" + std::string(token) + "' is ";
  if (ec == std::errc::result_out_of_range) record.Fail(quoted + "out of " + range);
  record.Fail(quoted + "not " + kind);
}

}  // namespace

double ParseDouble(const Record& record, std::size_t i, const char* what) {
  const double value = ParseNumber<double>(record, i, what, "the range of a double", "a number");
  if (std::isnan(value)) record.Fail(ValueLabel(record, i, what) + " is nan");
  if (std::isinf(value)) record.Fail(ValueLabel(record, i, what) + " is " + (value > 0 ? "inf" : "-inf"));
  return value;
}

VertexId ParseId(const Record& record, std::size_t i, const char* what) {
  return ParseNumber<VertexId>(record, i, what, "range for a 64-bit id", "an integer id");
}

void AddPoseVertex(const Record& record, Problem2DBuilder* builder) {
  ExpectValues(record, 4);
  const VertexId id = ParseId(record, 1, "id");
  const auto [x, y, theta] = ParseDoubles(record, 2, {"x", "y", "theta"});
  builder->AddPose(id, SE2(x, y, theta), record.line);
}

void AddPoseEdge(const Record& record, Matrix3 (*information)(const Record&, std::size_t),
                 Problem2DBuilder* builder) {
  ExpectValues(record, 11);
  const VertexId from = ParseId(record, 1, "from id"), to = ParseId(record, 2, "to id");
  const auto [dx, dy, dtheta] = ParseDoubles(record, 3, {"dx", "dy", "dtheta"});
  builder->AddEdge(from, to, SE2(dx, dy, dtheta), information(record, 6), record.line);
}

void AddObservation(const Record& record, const char* point,
                    Matrix2 (*information)(const Record&, std::size_t), Problem2DBuilder* builder) {
  ExpectValues(record, 7);
  const VertexId pose = ParseId(record, 1, "pose id"), point_id = ParseId(record, 2, point);
  const auto [dx, dy] = ParseDoubles(record, 3, {"dx", "dy"});
  builder->AddObservation(pose, point_id, Vector2(dx, dy), information(record, 5), record.line);
}

void HandleUnknownTag(const Record& record, const ReadOptions& options, ReadSummary* summary,
                      const std::string& ignored) {
  if (options.strict) record.Fail("unknown tag '" + record.tag() + "' (strict mode)");
  if (summary == nullptr) return;
  ++summary->unknown_records;
  ++summary->unknown_tags[record.tag()];
  SkippedTag& skipped = summary->skipped[record.tag()];
  if (skipped.count++ == 0) {
    skipped.first_line = record.line;
    skipped.ignored = ignored;
  }
}

std::ifstream OpenInputFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw InputError(path, 0, SystemError("cannot open file", EISDIR));
  }
  errno = 0;
  std::ifstream in(path);
  if (!in) {
    const int error = errno;
    throw InputError(path, 0, SystemError("cannot open file", error));
  }
  return in;
}

void WriteOutputFile(const std::string& path, const std::function<void(std::ostream&)>& write) {
  errno = 0;
  std::ofstream out(path, std::ios::out | std::ios::trunc);
  if (!out) {
    const int error = errno;
    throw InputError(path, 0, SystemError("cannot open file", error));
  }
  write(out);
  out.close();
  if (!out) {
    const int error = errno;
    throw InputError(path, 0, SystemError("cannot write file", error));
  }
}

void WritePoseVertex(std::ostream& out, const char* tag, const PoseVertex& pose) {
  out << tag << ' ' << pose.id << ' ' << FormatDouble(pose.estimate.x()) << ' '
      << FormatDouble(pose.estimate.y()) << ' ' << FormatDouble(pose.estimate.theta()) << '\n';
}

void WritePoseEdgeHead(std::ostream& out, const char* tag, const Problem2D& problem, const PoseEdge& edge) {
  out << tag << ' ' << problem.poses[edge.from].id << ' ' << problem.poses[edge.to].id << ' '
      << FormatDouble(edge.measurement.x()) << ' ' << FormatDouble(edge.measurement.y()) << ' '
      << FormatDouble(edge.measurement.theta());
}

void WriteUpperTriangle(std::ostream& out, const Matrix3& m) {
  for (int row = 0; row < 3; ++row) {
    for (int col = row; col < 3; ++col) out << ' ' << FormatDouble(m(row, col));
  }
}

void WriteObservation(std::ostream& out, const char* tag, const Problem2D& problem, const Observation& obs,
                      const Matrix2& m) {
  out << tag << ' ' << problem.poses[obs.pose].id << ' ' << problem.points[obs.point].id << ' '
      << FormatDouble(obs.measurement.x()) << ' ' << FormatDouble(obs.measurement.y()) << ' '
      << FormatDouble(m(0, 0)) << ' ' << FormatDouble(m(0, 1)) << ' ' << FormatDouble(m(1, 1)) << '\n';
}

std::string FormatDouble(double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

}  // namespace loopbench::internal
