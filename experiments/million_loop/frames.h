#pragma once

// Video frames of the million-landmark run (issue 6: "bending the map" around the final loop closure):
// every `every` steps within [from, to], the current story's landmark estimates beside their truth over its
// floor plan, the robot's estimated pose marked, in a fixed window (the story's plan plus a margin).
// Frames are drawn after the step, outside its timing, from the estimates the step itself computed (the
// per-story estimate), so they change nothing. frame_00000.png, frame_00001.png, ... under dir.

#include <map>
#include <string>
#include <vector>

#include "loopbench/plots/osmesa_renderer.h"
#include "loopbench/sim/million.h"

namespace loopbench {
class Slam2DDriver;
}

namespace loopbench::million_loop {

struct FrameOptions {
  std::string dir;  // empty: no frames
  int every = 50;
  int from = 0;  // first step drawn (inclusive)
  int to = -1;   // last step drawn (inclusive); -1: the end
  int width = 1024, height = 1024;
};

class LevelFrames {
 public:
  // `text`: PNG text chunks added to every frame (the run's provenance, plots/frames.h ProvenanceText).
  LevelFrames(const FrameOptions& options, const MillionWorld& world,
              std::map<std::string, std::string> text);

  // Every step, after the driver took it.
  void Observe(const MillionStep& step, const Slam2DDriver& driver);
  int written() const { return written_; }

 private:
  FrameOptions options_;
  const MillionWorld& world_;
  std::map<std::string, std::string> text_;
  std::vector<std::vector<int>> level_landmarks_;  // level -> landmark ids seen, in order of first sighting
  std::vector<char> seen_;
  OsmesaRenderer renderer_;
  int written_ = 0;
};

}  // namespace loopbench::million_loop
