#include "loopbench/plots/frames.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <system_error>

#include "loopbench/model/input_error.h"
#include "loopbench/model/invalid.h"
#include "loopbench/plots/png.h"

namespace loopbench {
namespace {

constexpr int kMaxFrames = 100000;  // frame_%05d.png

std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.10g", value);
  return text;
}

}  // namespace

bool FrameOptions::IsValid(std::string* error) const {
  if (dir.empty()) return Invalid(error, "the frames directory must be given");
  if (every < 1) return Invalid(error, "every must be at least 1");
  if (width < 16 || height < 16 || width > 16384 || height > 16384)
    return Invalid(error, "frame width and height must be in 16..16384");
  if (width % 2 != 0 || height % 2 != 0)
    return Invalid(error, "frame width and height must be even (yuv420p)");
  return true;
}

Bounds FrameBounds(const Problem2D& problem, const Problem2D* truth, double pad) {
  Bounds b{0, 0, -1, -1};  // empty
  for (const Problem2D* p : {&problem, truth}) {
    if (p == nullptr) continue;
    for (const PoseVertex& v : p->poses) b.Extend(v.estimate.translation());
    for (const PointVertex& v : p->points) b.Extend(v.estimate);
  }
  if (b.empty()) return b;
  const double d = pad * std::max(b.width(), b.height());
  return {b.min_x - d, b.min_y - d, b.max_x + d, b.max_y + d};
}

std::map<std::string, std::string> ProvenanceText(const nlohmann::json& provenance) {
  std::map<std::string, std::string> text;
  for (const auto& [key, value] : provenance.items()) {
    if (value.is_null()) continue;
    text[key] = value.is_string() ? value.get<std::string>() : value.dump();
  }
  if (const auto v = text.find("loopbench_version"); v != text.end())
    text["Software"] = "loopbench " + v->second;
  return text;
}

FrameWriter::FrameWriter(FrameOptions options, const Bounds& world, const Problem2D* truth)
    : options_(std::move(options)), world_(world), truth_(truth) {
  if (std::string why; !options_.IsValid(&why)) throw std::invalid_argument("FrameOptions: " + why);
  renderer_ = MakeRenderer();  // a build without one fails here, before the engine runs
  std::error_code ec;
  std::filesystem::create_directories(options_.dir, ec);
  if (ec || !std::filesystem::is_directory(options_.dir))
    throw InputError(options_.dir, 0, "cannot create the frames directory" + (ec ? ": " + ec.message() : ""));
  // Frames of an earlier, longer run would otherwise trail this run's in the video.
  for (int i = 0; i < kMaxFrames; ++i) {
    if (!std::filesystem::remove(std::filesystem::path(options_.dir) / FrameName(i), ec)) break;
  }
}

std::string FrameWriter::FrameName(int frame) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%05d.png", frame);
  return name;
}

void FrameWriter::Observe(const Problem2D& problem, const TracePoint& point) {
  if (point.iteration % options_.every == 0) Write(problem, point);
}

void FrameWriter::Finish(const Problem2D& problem, const TracePoint& last) {
  if (last.iteration != last_iteration_) Write(problem, last);
}

void FrameWriter::Write(const Problem2D& problem, const TracePoint& point) {
  const std::string path = (std::filesystem::path(options_.dir) / FrameName(frames_)).string();
  if (frames_ >= kMaxFrames)
    throw InputError(path, 0, "more than 100000 frames: choose a larger every (--every)");
  MapScene scene = MapSceneFromProblem(problem, truth_);
  const auto caption = options_.text.find("Caption");
  scene.caption = (caption == options_.text.end() ? scene.caption : caption->second) + "; iteration " +
                  std::to_string(point.iteration) + ", " + Number(point.seconds) + " s, chi2 " +
                  Number(point.chi2);
  DrawMapOptions draw;
  draw.width = options_.width;
  draw.height = options_.height;
  draw.content = world_;
  MapLegend legend;
  const Image image = DrawMap(scene, *renderer_, draw, &legend);

  std::map<std::string, std::string> text = options_.text;
  text.merge(legend.TextChunks());
  text["Renderer"] = RendererVersion();
  text["frame"] = std::to_string(frames_);
  text["iteration"] = std::to_string(point.iteration);
  text["seconds"] = Number(point.seconds);
  text["chi2"] = Number(point.chi2);
  text["Caption"] = scene.caption;
  WritePng(image, path, text);
  ++frames_;
  last_iteration_ = point.iteration;
}

}  // namespace loopbench
