#pragma once

#include <string>

#include "loopbench/io/format.h"

namespace loopbench::cli {

// How the commands read their input files (--strict, --quiet).
struct InputFlags {
  bool strict = false;  // a skipped record is an error (exit 3)
  bool quiet = false;   // no warning on stderr about skipped records
};

// Reads `path` in `format` ("auto" detects it from the first record). Unless flags.quiet, warns on stderr
// once per file about the records it skipped (SkippedRecordWarnings).
Problem2D ReadInput(const std::string& path, const std::string& format, const InputFlags& flags,
                    ReadSummary* summary, FileFormat* detected = nullptr);

// One line per skipped tag, in the order of their first records:
//   loopbench: warning: FILE: skipped 2 records with unknown tag 'FOO' (first at line 3); --strict makes
//   this an error
// and, for a tag the format defines but loopbench does not read,
//   loopbench: warning: FILE: ignored 1 record with tag 'EQUIV' (TORO vertex merging, not read by
//   loopbench; first at line 4); --strict makes this an error
std::string SkippedRecordWarnings(const std::string& path, const ReadSummary& summary);

// Creates the output directory (and its parents) when missing; throws InputError naming it when it cannot.
void MakeOutputDirectory(const std::string& dir);

// Writes `text` to `path`, or to stdout when path is empty; throws InputError when it cannot.
void WriteText(const std::string& path, const std::string& text);

}  // namespace loopbench::cli
