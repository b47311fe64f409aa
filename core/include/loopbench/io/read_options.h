#pragma once

#include <map>
#include <string>

namespace loopbench {

struct ReadOptions {
  // Unknown tags are skipped and counted by default; with strict, the first one is an error.
  bool strict = false;
};

// A tag whose records were skipped: how many, where the first was, and, when the format defines the tag
// but loopbench does not read it (TORO's EQUIV, g2o's PARAMS_*), what it is.
struct SkippedTag {
  int count = 0;
  int first_line = 0;
  std::string ignored;  // e.g. "TORO vertex merging"; empty for a tag no format loopbench reads defines
};

// What a reader saw besides the problem itself.
struct ReadSummary {
  int lines = 0;
  int unknown_records = 0;                    // records skipped, known-but-ignored tags included
  std::map<std::string, int> unknown_tags;    // tag -> count
  std::map<std::string, SkippedTag> skipped;  // tag -> count, first line, what it is
  // The file had edges but no vertex records (g2o as SE-Sync publishes it): the vertices were created from
  // the edges' ids and initialised from the pose-edge spanning tree.
  bool vertices_from_edges = false;
};

}  // namespace loopbench
