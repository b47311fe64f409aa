#pragma once

// Video frames of an optimisation: the map of the engine's current estimate at iteration 0, every, 2 every,
// ... and at the last iteration, written as DIR/frame_00000.png, frame_00001.png, ... (the names `loopbench
// video` reads). Every frame of a run has the same size and the same world bounds, fixed before the first
// frame, so the video does not jump; what leaves the bounds is clipped. Frames are drawn as they come (one
// image in memory at a time), so a long run needs a larger `every`, not more memory.
//
// Hooked into an engine through StoppingRule::observer (model/iterative.h): it is called outside the
// engine's timed part, so frames cost wall time but not the engine's reported seconds (drawing between
// iterations does cool the caches a little: time with frames off).

#include <map>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "loopbench/model/iterative.h"
#include "loopbench/model/problem2d.h"
#include "loopbench/plots/renderer.h"
#include "loopbench/plots/scene.h"

namespace loopbench {

struct FrameOptions {
  std::string dir;  // created when missing
  int every = 1;    // a frame at every multiple of this iteration count, and at the last iteration
  int width = 1280;
  int height = 720;  // both even: ffmpeg's yuv420p needs it
  // Text chunks of every frame (provenance); each frame adds "frame", "iteration", "seconds", "chi2",
  // "Caption" and the map legend's chunks.
  std::map<std::string, std::string> text;

  bool IsValid(std::string* error) const;
};

// Bounds that hold the problem's estimate and, when given, the truth's poses and points, widened by `pad`
// times their larger side on every side (room for the estimate to move).
Bounds FrameBounds(const Problem2D& problem, const Problem2D* truth = nullptr, double pad = 0.1);

// Text chunks from a provenance object (report/provenance.h): one per key, strings as they are, other values
// as JSON, nulls left out; plus "Software" ("loopbench <version>").
std::map<std::string, std::string> ProvenanceText(const nlohmann::json& provenance);

class FrameWriter {
 public:
  // Removes frame_00000.png, frame_00001.png, ... left in the directory by an earlier run (up to the first
  // gap; other files are kept). Throws std::invalid_argument for invalid options and InputError when the
  // directory cannot be made, RendererUnavailable when the build cannot draw.
  // With `truth` (same pose ids), its trajectory is drawn under every frame; it must outlive the writer.
  FrameWriter(FrameOptions options, const Bounds& world, const Problem2D* truth = nullptr);

  // A StoppingRule::observer body: writes a frame of `problem` when point.iteration is a multiple of
  // `every`. Throws InputError when a frame cannot be written or there would be more than 100000.
  void Observe(const Problem2D& problem, const TracePoint& point);
  // After the engine returns: the frame of the last iteration, unless Observe already wrote it.
  void Finish(const Problem2D& problem, const TracePoint& last);

  int frames() const { return frames_; }
  // DIR/frame_NNNNN.png
  static std::string FrameName(int frame);

 private:
  void Write(const Problem2D& problem, const TracePoint& point);

  FrameOptions options_;
  Bounds world_;
  const Problem2D* truth_;
  std::unique_ptr<Renderer> renderer_;
  int frames_ = 0;
  int last_iteration_ = -1;
};

}  // namespace loopbench
