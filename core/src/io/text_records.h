#pragma once

// Internal helpers shared by the text readers and writers (g2o, TORO, iSAM). Not part of the public API.
//
// A record is one non-blank, non-comment line split into whitespace tokens; tokens[0] is the tag and
// tokens[i] (i >= 1) is "value i" in error messages. A token starting with '#' ends the record (trailing
// comment). Every parse error is an InputError naming the source, the record's 1-based line and the reason.

#include <cstddef>
#include <fstream>
#include <functional>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include "loopbench/io/read_options.h"
#include "loopbench/model/problem2d.h"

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

// Counts a skipped record in `summary` (may be null), or throws with options.strict. `ignored` names what the
// tag is when the format defines it but loopbench does not read it (SkippedTag::ignored); empty: unknown.
void HandleUnknownTag(const Record& record, const ReadOptions& options, ReadSummary* summary,
                      const std::string& ignored = {});

// Opens `path` for reading; throws InputError(path, 0, "cannot open file: <strerror>").
std::ifstream OpenInputFile(const std::string& path);
// Creates `path`, runs `write` on it and checks the stream; throws InputError(path, 0, ...) on failure.
void WriteOutputFile(const std::string& path, const std::function<void(std::ostream&)>& write);

// Shortest decimal text that reads back to exactly `value` (std::to_chars round-trip form).
std::string FormatDouble(double value);

}  // namespace loopbench::internal
