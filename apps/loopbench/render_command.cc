// loopbench render: a PNG map of a graph file (and its ground truth and floor plan), drawn off-screen.
// loopbench video: a PNG frame sequence to MP4 with ffmpeg.

#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <future>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string_view>

#include "commands.h"
#include "common.h"
#include "loopbench/model/input_error.h"
#include "loopbench/plots/floor_plan.h"
#include "loopbench/plots/png.h"
#include "loopbench/plots/renderer.h"
#include "loopbench/plots/scene.h"
#include "loopbench/report/build_info.h"
#include "loopbench/report/sha256.h"

extern char** environ;

namespace loopbench::cli {
namespace {

// A run of 1..5 decimal digits, whole.
bool ParseDimension(std::string_view text, int* value) {
  if (text.empty() || text.size() > 5) return false;
  for (char c : text)
    if (c < '0' || c > '9') return false;
  return std::from_chars(text.data(), text.data() + text.size(), *value).ec == std::errc();
}

// "WxH" with both in 16..16384.
void ParseSize(const std::string& text, int* width, int* height) {
  const size_t x = text.find('x');
  if (x == std::string::npos || !ParseDimension(std::string_view(text).substr(0, x), width) ||
      !ParseDimension(std::string_view(text).substr(x + 1), height))
    throw UsageError("--size must be WxH (e.g. 1024x768), got '" + text + "'");
  if (*width < 16 || *height < 16 || *width > 16384 || *height > 16384)
    throw UsageError("--size " + text + ": width and height must be in 16..16384");
}

// The executable `name` in a PATH directory, or "" (an empty PATH entry is the current directory).
std::string FindOnPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return "";
  std::string dirs = path;
  size_t start = 0;
  while (start <= dirs.size()) {
    size_t end = dirs.find(':', start);
    if (end == std::string::npos) end = dirs.size();
    const std::string dir = end > start ? dirs.substr(start, end - start) : ".";
    const std::string candidate = dir + "/" + name;
    struct stat st;
    if (stat(candidate.c_str(), &st) == 0 && S_ISREG(st.st_mode) && access(candidate.c_str(), X_OK) == 0)
      return candidate;
    start = end + 1;
  }
  return "";
}

// RunRender's body; throws RendererUnavailable in a build that cannot draw.
int Render(const RenderCommandOptions& o) {
  int width = 0, height = 0;
  ParseSize(o.size, &width, &height);
  const std::unique_ptr<Renderer> renderer = MakeRenderer();  // before the work, in a build without one

  // Hashing the inputs and reading the truth run beside reading the input and drawing (2-core machines).
  auto hashes = std::async(std::launch::async, [&o] {
    std::map<std::string, std::string> text{{"input_sha256", Sha256OfFile(o.in)}};
    if (!o.truth.empty()) text["truth_sha256"] = Sha256OfFile(o.truth);
    if (!o.plan.empty()) text["plan_sha256"] = Sha256OfFile(o.plan);
    return text;
  });
  auto read_truth = std::async(std::launch::async, [&o] {
    return o.truth.empty() ? Problem2D{} : ReadInput(o.truth, o.format, {o.strict, o.quiet}, nullptr);
  });
  const Problem2D problem = ReadInput(o.in, o.format, {o.strict, o.quiet}, nullptr);
  const Problem2D truth = read_truth.get();
  MapScene scene = MapSceneFromProblem(problem, o.truth.empty() ? nullptr : &truth);
  if (!o.plan.empty()) {
    FloorPlan plan = ReadFloorPlan(o.plan);
    scene.walls = std::move(plan.walls);
    scene.doors = std::move(plan.doors);
  }
  if (!o.caption.empty()) scene.caption = o.caption;

  DrawMapOptions draw;
  draw.width = width;
  draw.height = height;
  MapLegend legend;
  const Image image = DrawMap(scene, *renderer, draw, &legend);

  const BuildInfo& build = GetBuildInfo();
  std::map<std::string, std::string> text = legend.TextChunks();
  text.merge(hashes.get());
  text["Software"] = "loopbench " + build.version;
  text["Renderer"] = RendererVersion();
  text["git_sha"] = build.git_sha;
  text["Caption"] = scene.caption;
  text["input"] = o.in;
  if (!o.truth.empty()) text["truth"] = o.truth;
  if (!o.plan.empty()) text["plan"] = o.plan;
  const nlohmann::json options = {{"format", o.format},   {"size", o.size},   {"strict", o.strict},
                                  {"caption", o.caption}, {"truth", o.truth}, {"plan", o.plan}};
  text["options"] = options.dump();
  if (!o.command_line.empty()) text["command_line"] = o.command_line;
  WritePng(image, o.out, text);
  Progress("loopbench render: wrote " + o.out);
  return 0;
}

}  // namespace

int RunRender(const RenderCommandOptions& o) {
  try {
    return Render(o);
  } catch (const RendererUnavailable& e) {
    std::cerr << "loopbench: error: " << e.what() << "\n";
    return kExitMissingTool;
  }
}

int RunVideo(const VideoCommandOptions& o) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(o.dir, ec)) throw InputError(o.dir, 0, "not a directory");
  // frame_NNNNN.png, what ffmpeg's frame_%05d.png pattern reads.
  auto is_frame = [](const std::string& name) {
    int number = 0;
    return name.size() == 15 && name.starts_with("frame_") && name.ends_with(".png") &&
           ParseDimension(std::string_view(name).substr(6, 5), &number);
  };
  int frames = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(o.dir, ec))
    if (is_frame(entry.path().filename().string())) ++frames;
  if (ec) throw InputError(o.dir, 0, "cannot list: " + ec.message());
  if (frames == 0) throw InputError(o.dir, 0, "no frame_NNNNN.png files");

  const std::string ffmpeg = FindOnPath("ffmpeg");
  if (ffmpeg.empty()) {
    std::cerr << "loopbench: error: ffmpeg is not on PATH; install it (Debian: apt-get install ffmpeg) to "
                 "assemble videos\n";
    return kExitMissingTool;
  }
  const std::string pattern = (fs::path(o.dir) / "frame_%05d.png").string();
  std::vector<std::string> args = {
      "ffmpeg",   "-y",      "-framerate", std::to_string(o.fps),           "-i", pattern, "-c:v", "libx264",
      "-pix_fmt", "yuv420p", "-vf",        "pad=ceil(iw/2)*2:ceil(ih/2)*2", o.out};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (const int error = posix_spawn(&pid, ffmpeg.c_str(), nullptr, nullptr, argv.data(), environ); error != 0)
    throw InputError(ffmpeg, 0, std::string("cannot run: ") + std::strerror(error));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw InputError(o.out, 0,
                     "ffmpeg failed (" +
                         (WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                            : std::string("killed by a signal")) +
                         ") on " + std::to_string(frames) + " frames in " + o.dir);
  Progress("loopbench video: wrote " + o.out + " from " + std::to_string(frames) + " frames");
  return 0;
}

}  // namespace loopbench::cli
