#pragma once

// The loopbench subcommands as plain functions over Options structs. main.cc is the only translation unit
// that sees CLI11; it parses argv into these structs and maps exceptions to exit codes:
//   0 ok, 2 bad usage (UsageError or a CLI11 parse error), 3 bad input (InputError).

#include <cstdint>
#include <stdexcept>
#include <string>

#include "loopbench/sim/building.h"
#include "loopbench/sim/manhattan.h"
#include "loopbench/sim/million.h"
#include "loopbench/sim/small_world.h"

namespace loopbench::cli {

// A valid command line that asks for something impossible (exit 2).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SolveCommandOptions {
  std::string engine = "ceres";  // ceres | sgd | gauss-seidel | mlr | treemap
  std::string init = "file";     // file | odometry | tree | chordal | best (best: ceres only)
  std::string in;
  std::string format = "auto";  // auto | g2o | toro | isam
  std::string out;              // optimised graph (g2o), optional
  std::string report;           // report JSON path; stdout when empty
  std::string trace;            // per-iteration trace JSON path (iterative engines), optional
  bool strict = false;
  bool quiet = false;              // no warning about skipped records
  int max_iterations = 0;          // ceres: LM iterations per start; gn, auto: steps (0: 200; gn, auto 2000)
  int iterations = 100;            // iterative engines: passes / sweeps / cycles
  double seconds = 0.0;            // iterative engines: time budget (0: none)
  double relative_decrease = 0.0;  // iterative engines: stop when chi2 falls by less than this fraction
  std::string order = "file";      // sgd: file | shuffled
  std::string state = "incremental";  // sgd: incremental | global | relative
  std::uint64_t seed = 1;             // sgd: shuffle seed
  int window = 3;                     // treemap: leaves kept relinearisable
  bool sparsify = false;              // treemap: pose sparsification
  bool filter_revisits = false;       // treemap: the revisit filter (needs sparsify)
  int settle_steps = 1000;            // treemap: steps before a landmark is settled
  int relinearize = 0;                // treemap: Gauss-Newton passes after the last step
  // treemap: relinearise leaves that drifted past this each step (0 off)
  double relinearize_threshold = 0;
  double relinearize_error = 0;      // treemap: ... or whose linearisation error passed this (0 off)
  double relinearize_max_drift = 0;  // treemap: with the error, relinearise anyway past this (0 off)
  double rotate_joined = 0;          // treemap: rotate joined leaves turned more than this (rad; 0 off)
  int rotate_max_leaves = 0;         // treemap: at most this many rotations a step (0: no cap)
  int rotate_checks = 0;             // treemap: at most this many joined leaves fitted a step (0: all)
  int relinearize_max_leaves = 0;    // treemap: at most this many of those a step (0: no cap)
  int relinearize_rounds = 1;        // treemap: rounds of those a step, at most
  bool marginalize_poses = false;    // treemap: let joins drop old poses (the original's memory behaviour)
  std::string storage = "double";    // treemap: factor storage, double | float (TreemapOptions::Storage)
  bool polish = false;               // run ceres from the engine's result
  bool quality = false;              // judge the map against the optimum of the same data (report "quality")
  std::string frames;                // iterative engines: write map frames (PNG) into this directory
  int every = 1;                     // a frame every this many iterations (and the last)
  std::string frames_truth;          // treemap frames: ground truth drawn underneath (same ids), optional
  std::string frames_plan;           // treemap frames: floor-plan JSON drawn underneath, optional
  int threads = 1;
  double function_tolerance = 1e-12;  // gn, auto: stop when a step lowers chi2 by less than this fraction
  int sgd_iterations = 300;           // auto: at most this many SGD passes before gn
  int sgd_min_iterations = 20;        // auto: at least this many
  double sgd_decrease = 0.05;         // auto: SGD until a pass lowers chi2 by less than this fraction
  double fit_sigmas = 3.0;            // auto: retry from the chordal start above r + this * sqrt(2r)
  std::string command_line;
};
int RunSolve(const SolveCommandOptions& options);

struct StatsCommandOptions {
  std::string in;
  std::string format = "auto";
  bool strict = false;
  bool quiet = false;  // no warning about skipped records
  bool json = false;
};
int RunStats(const StatsCommandOptions& options);

struct ConvertCommandOptions {
  std::string in, out;
  std::string from = "auto";
  std::string to = "g2o";
  bool strict = false;
  bool quiet = false;  // no warning about skipped records
};
int RunConvert(const ConvertCommandOptions& options);

// loopbench generate WORLD: a world's options (its flags), the output directory, and the command line
// recorded in world.json's provenance.
template <typename World>
struct GenerateCommandOptions {
  World world;
  std::string out;  // directory
  std::string command_line;
};

// generate small: a grid world with loop closures (sim/small_world.h) -> DIR/world.g2o, DIR/truth.g2o,
// DIR/world.json.
using GenerateSmallCommandOptions = GenerateCommandOptions<SmallWorldOptions>;
int RunGenerateSmall(const GenerateSmallCommandOptions& options);

// generate manhattan: Olson's Manhattan world (sim/manhattan.h) -> DIR/world.g2o (dead reckoning),
// DIR/truth.g2o (ground truth, same edges), DIR/world.json (options, stats, M3500 reference).
using GenerateManhattanCommandOptions = GenerateCommandOptions<ManhattanOptions>;
int RunGenerateManhattan(const GenerateManhattanCommandOptions& options);

// generate building: the synthetic DLR-like office building (sim/building.h) -> DIR/world.g2o (dead
// reckoning), DIR/truth.g2o (ground truth, same edges), DIR/plan.json (floor plan for render --plan),
// DIR/world.json (options, stats, the DLR reference numbers, provenance).
using GenerateBuildingCommandOptions = GenerateCommandOptions<BuildingOptions>;
int RunGenerateBuilding(const GenerateBuildingCommandOptions& options);

// generate million: the million-landmark towers (sim/million.h), streamed -> DIR/world.g2o (dead
// reckoning; landmarks from their first observation), DIR/truth.g2o (ground truth, same edges),
// DIR/plan.json (the ground floors; each tower's ground and upper story under "stories"), DIR/world.json
// (options, stats, the original run's numbers, provenance).
using GenerateMillionCommandOptions = GenerateCommandOptions<MillionOptions>;
int RunGenerateMillion(const GenerateMillionCommandOptions& options);

// loopbench render: a PNG map (render_command.cc). Provenance goes into the PNG's text chunks.
struct RenderCommandOptions {
  std::string in;
  std::string truth;               // ground truth with the same ids, optional
  std::string plan;                // floor-plan JSON, optional
  std::string out;                 // PNG
  std::string format = "auto";     // of --in and --truth
  std::string size = "1024x1024";  // WxH, each 16..16384; malformed is bad usage (exit 2)
  std::string caption;             // default: what was drawn
  bool strict = false;
  bool quiet = false;  // no warning about skipped records
  std::string command_line;
};
int RunRender(const RenderCommandOptions& options);

// loopbench video: DIR/frame_%05d.png -> MP4 with ffmpeg (render_command.cc). Returns kExitMissingTool
// (exit 4) when ffmpeg is not on PATH; a missing or empty DIR, or ffmpeg failing, is bad input (exit 3).
inline constexpr int kExitMissingTool = 4;
struct VideoCommandOptions {
  std::string dir;
  std::string out;
  int fps = 30;
};
int RunVideo(const VideoCommandOptions& options);

// Progress line on stderr, only when stderr is a terminal and CI is not set.
void Progress(const std::string& message);

}  // namespace loopbench::cli
