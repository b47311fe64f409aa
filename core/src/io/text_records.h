#pragma once

// Internal helpers shared by the text readers and writers (g2o, TORO, iSAM). Not part of the public API.
//
// A record is one non-blank, non-comment line split into whitespace tokens; tokens[0] is the tag and
// tokens[i] (i >= 1) is "value i" in error messages. A token starting with '#' ends the record (trailing
// comment). Every parse error is an InputError naming the source, the record's 1-based line and the reason.

#include <array>
#include <cstddef>
#include <fstream>
#include <functional>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include "loopbench/io/read_options.h"
#include "loopbench/model/problem2d.h"
#include "loopbench/model/problem2d_builder.h"

namespace loopbench::internal {

struct Record {
  const std::string* source = nullptr;  // owned by the RecordReader
  int line = 0;
  // Views into the RecordReader's line: valid until its next Next(). tokens[0] is the tag.
  std::vector<std::string_view> tokens;
  std::string tag_text;  // a copy of tokens[0], so that tag() is a string

  const std::string& tag() const { return tag_text; }
  std::size_t num_values() const { return tokens.size() - 1; }

  // Throws InputError(source, line, reason).
  [[noreturn]] void Fail(const std::string& reason) const;
};

class RecordReader {
 public:
  // `strip` lists characters treated as whitespace in addition to the usual ones (iSAM's "(,){}").
  RecordReader(std::istream& in, std::string source, std::string_view strip = {});

  // Reads the next record; false at the end of the stream. Throws InputError on a stream read error.
  bool Next(Record* record);

  const std::string& source() const { return source_; }
  int lines() const { return line_; }  // lines consumed so far

 private:
  std::istream& in_;
  std::string source_;
  std::string strip_;
  std::string buffer_;
  int line_ = 0;
};

// Exactly `n` values after the tag: fewer is "truncated ...", more is "extra values ...".
void ExpectValues(const Record& record, std::size_t n);
// At least `n` values after the tag (variable-length records such as FIX).
void ExpectAtLeastValues(const Record& record, std::size_t n);

// Value i (1-based, after the tag) as a finite double. `what` (optional) names the field in messages.
double ParseDouble(const Record& record, std::size_t i, const char* what = nullptr);
// Value i as a 64-bit integer id (rejects "1.5", "1e3" and overflow).
VertexId ParseId(const Record& record, std::size_t i, const char* what = nullptr);

// Values first .. first + N - 1 as finite doubles, in order; names[i] names value first + i in messages.
template <std::size_t N>
std::array<double, N> ParseDoubles(const Record& record, std::size_t first, const char* const (&names)[N]) {
  std::array<double, N> values;
  for (std::size_t i = 0; i < N; ++i) values[i] = ParseDouble(record, first + i, names[i]);
  return values;
}

// An entry of a symmetric matrix as a file lists it: its name in messages, its row and column.
struct SymmetricEntry {
  const char* name;
  int row;
  int col;
};

// Values first .. first + D (D + 1) / 2 - 1 as the entries `order` of a symmetric D x D matrix, each also
// set at its mirror (g2o and TORO list the upper triangle of the information, each in its own order).
template <int D>
Eigen::Matrix<double, D, D> ParseSymmetric(const Record& record, std::size_t first,
                                           const SymmetricEntry (&order)[D * (D + 1) / 2]) {
  Eigen::Matrix<double, D, D> m;
  for (std::size_t i = 0; i < std::size(order); ++i) {
    m(order[i].row, order[i].col) = m(order[i].col, order[i].row) =
        ParseDouble(record, first + i, order[i].name);
  }
  return m;
}

// The records the formats share. A pose vertex: id x y theta (g2o VERTEX_SE2, TORO VERTEX2).
void AddPoseVertex(const Record& record, Problem2DBuilder* builder);
// A pose edge: from id, to id, dx, dy, dtheta, then six values that `information` turns into the
// information matrix in the format's own order (g2o EDGE_SE2, TORO EDGE2, iSAM ODOMETRY and EDGE2).
void AddPoseEdge(const Record& record, Matrix3 (*information)(const Record&, std::size_t first),
                 Problem2DBuilder* builder);
// An observation: pose id, point id (`point` names it in messages), dx, dy, then three values for
// `information` (g2o EDGE_SE2_XY, iSAM LANDMARK).
void AddObservation(const Record& record, const char* point,
                    Matrix2 (*information)(const Record&, std::size_t first), Problem2DBuilder* builder);

// Resets *summary (may be null), runs read(record, builder, summary) on every record of `in` (split with
// `strip`, see RecordReader) and counts the lines into the summary. Returns the builder for the format's
// Build.
template <class Read>
Problem2DBuilder ReadRecords(std::istream& in, const std::string& name, std::string_view strip,
                             ReadSummary* summary, Read read) {
  ReadSummary local;
  ReadSummary& seen = summary != nullptr ? *summary : local;
  seen = ReadSummary{};
  RecordReader reader(in, name, strip);
  Problem2DBuilder builder(name);
  Record record;
  while (reader.Next(&record)) read(record, builder, seen);
  seen.lines = reader.lines();
  return builder;
}

// Counts a skipped record in `summary` (may be null), or throws with options.strict. `ignored` names what the
// tag is when the format defines it but loopbench does not read it (SkippedTag::ignored); empty: unknown.
void HandleUnknownTag(const Record& record, const ReadOptions& options, ReadSummary* summary,
                      const std::string& ignored = {});

// Opens `path` for reading; throws InputError(path, 0, "cannot open file: <strerror>").
std::ifstream OpenInputFile(const std::string& path);
// Creates `path`, runs `write` on it and checks the stream; throws InputError(path, 0, ...) on failure.
void WriteOutputFile(const std::string& path, const std::function<void(std::ostream&)>& write);

// The lines the formats share, numbers in FormatDouble's form. "<tag> <id> <x> <y> <theta>\n".
void WritePoseVertex(std::ostream& out, const char* tag, const PoseVertex& pose);
// "<tag> <from id> <to id> <dx> <dy> <dtheta>", the information and the newline left to the format.
void WritePoseEdgeHead(std::ostream& out, const char* tag, const Problem2D& problem, const PoseEdge& edge);
// " m(r, c)" for every c >= r, row by row (g2o's information, iSAM's square root).
void WriteUpperTriangle(std::ostream& out, const Matrix3& m);
// "<tag> <pose id> <point id> <dx> <dy> <m00> <m01> <m11>\n" (m: g2o's information, iSAM's square root).
void WriteObservation(std::ostream& out, const char* tag, const Problem2D& problem, const Observation& obs,
                      const Matrix2& m);

// Shortest decimal text that reads back to exactly `value` (std::to_chars round-trip form).
std::string FormatDouble(double value);

}  // namespace loopbench::internal
