#pragma once

#include <map>
#include <string>

namespace loopbench {

struct ReadOptions {
  // Unknown tags are skipped and counted by default; with strict, the first one is an error.
  bool strict = false;
};

// What a reader saw besides the problem itself.
struct ReadSummary {
  int lines = 0;
  int unknown_records = 0;
  std::map<std::string, int> unknown_tags;  // tag -> count
  // The file had edges but no vertex records (g2o as SE-Sync publishes it): the vertices were created from
  // the edges' ids and initialised from the pose-edge spanning tree.
  bool vertices_from_edges = false;
};

}  // namespace loopbench
