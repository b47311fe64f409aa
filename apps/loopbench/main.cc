// loopbench: the command-line front end. All CLI11 parsing lives here; the commands are in *_command.cc.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdint>
#include <iostream>

#include "commands.h"
#include "loopbench/engine/registry.h"
#include "loopbench/model/input_error.h"
#include "loopbench/plots/renderer.h"

using loopbench::cli::ConvertCommandOptions;
using loopbench::cli::GenerateBuildingCommandOptions;
using loopbench::cli::GenerateManhattanCommandOptions;
using loopbench::cli::GenerateMillionCommandOptions;
using loopbench::cli::GenerateSmallCommandOptions;
using loopbench::cli::RenderCommandOptions;
using loopbench::cli::SolveCommandOptions;
using loopbench::cli::StatsCommandOptions;
using loopbench::cli::VideoCommandOptions;

namespace {

std::string JoinArgs(int argc, char** argv) {
  std::string line;
  for (int i = 0; i < argc; ++i) line.append(i ? " " : "").append(argv[i]);
  return line;
}

// Every engine-specific option given must be one the engine reads (engine/registry.h); Ceres' own options
// also apply to --polish. Returns 0 or the exit code of a usage error.
int CheckSolveOptions(const CLI::App& solve_cmd, const SolveCommandOptions& solve) {
  for (const char* option : {"--every", "--truth", "--plan"}) {
    if (option == std::string("--truth") && solve.quality) continue;  // --quality compares with it too
    if (solve_cmd.count(option) > 0 && solve.frames.empty()) {
      std::cerr << "loopbench: usage error: " << option << " needs --frames\n";
      return 2;
    }
  }
  const loopbench::EngineInfo& engine = *loopbench::FindEngine(solve.engine);
  for (const loopbench::EngineInfo& e : loopbench::Engines()) {
    for (const std::string& option : e.options) {
      if (solve_cmd.count(option) == 0) continue;
      const auto& own = engine.options;
      const bool polish = solve.polish && (option == "--max-iterations" || option == "--threads");
      const bool quality = solve.quality && option == "--truth";
      if (polish || quality || std::find(own.begin(), own.end(), option) != own.end()) continue;
      std::cerr << "loopbench: usage error: " << option << " does not apply to --engine " << solve.engine
                << (option == "--max-iterations" ? " without --polish" : "") << "\n";
      return 2;
    }
  }
  return 0;
}

// An option shown with its default in --help and checked by `check`.
template <typename T>
CLI::Option* Checked(CLI::App* cmd, const std::string& name, T& value, const std::string& help,
                     const CLI::Validator& check) {
  return cmd->add_option(name, value, help)->check(check)->capture_default_str();
}

// The options of every command that reads a graph file: its format (the option `format_flag`), --strict
// and --quiet.
void AddReadOptions(CLI::App* cmd, const std::string& format_flag, std::string* format, bool* strict,
                    bool* quiet) {
  Checked(cmd, format_flag, *format, "Input format (auto|g2o|toro|isam)",
          CLI::IsMember({"auto", "g2o", "toro", "isam"}));
  cmd->add_flag("--strict", *strict, "Unknown record tags are errors");
  cmd->add_flag("--quiet", *quiet, "No warning about skipped records");
}

// The iterative engines' options (SGD, Gauss-Seidel, MLR; registry.h says which engine reads which, and
// CheckSolveOptions enforces it).
void AddIterativeOptions(CLI::App* solve_cmd, SolveCommandOptions* solve) {
  Checked(solve_cmd, "--iterations", solve->iterations, "Iterative engines: passes, sweeps or cycles",
          CLI::NonNegativeNumber);
  Checked(solve_cmd, "--seconds", solve->seconds, "Iterative engines: time budget in seconds (0: none)",
          CLI::NonNegativeNumber);
  solve_cmd->add_option("--trace", solve->trace, "Iterative engines: write chi2 per iteration here (JSON)");
  Checked(solve_cmd, "--order", solve->order, "sgd: constraint order, file or shuffled (each pass)",
          CLI::IsMember({"file", "shuffled"}));
  solve_cmd->add_option("--seed", solve->seed, "sgd: seed for --order shuffled")->capture_default_str();
  Checked(solve_cmd, "--state", solve->state, "sgd: state space, incremental, global or relative",
          CLI::IsMember({"incremental", "global", "relative"}));
  Checked(solve_cmd, "--relative-decrease", solve->relative_decrease,
          "Iterative engines: stop (converged) when an iteration lowers chi2 by less than this fraction",
          CLI::Range(0.0, 1.0));
}

// The treemap engine's options.
void AddTreemapOptions(CLI::App* solve_cmd, SolveCommandOptions* solve) {
  Checked(solve_cmd, "--window", solve->window, "treemap: newest leaves relinearised every step",
          CLI::NonNegativeNumber);
  solve_cmd->add_flag("--sparsify", solve->sparsify, "treemap: sparsify old poses (>= 4 m behind)");
  solve_cmd->add_flag(
      "--filter-revisits", solve->filter_revisits,
      "treemap, with --sparsify: revisits keep the map's couplings, dropping the measurements "
      "that would join two parts of the map (docs/treemap.md §1.9)");
  Checked(solve_cmd, "--settle-steps", solve->settle_steps,
          "treemap: with --filter-revisits, steps after which a landmark counts as settled",
          CLI::NonNegativeNumber);
  Checked(solve_cmd, "--relinearize", solve->relinearize, "treemap: Gauss-Newton passes after the last step",
          CLI::NonNegativeNumber);
  Checked(solve_cmd, "--relinearize-threshold", solve->relinearize_threshold,
          "treemap: each step, relinearise leaves whose variables moved more than this (m, rad) from their "
          "linearisation point (0: off)",
          CLI::NonNegativeNumber);
  Checked(solve_cmd, "--relinearize-error", solve->relinearize_error,
          "treemap: each step, relinearise leaves whose whitened linearisation error (squared, summed over "
          "their rows) passed this (0: off); --relinearize-threshold then spaces the checks",
          CLI::NonNegativeNumber);
  Checked(solve_cmd, "--relinearize-max-drift", solve->relinearize_max_drift,
          "treemap: with --relinearize-error, relinearise a leaf anyway once a variable is more than this "
          "(m, rad) from its linearisation point (0: off)",
          CLI::NonNegativeNumber);
  Checked(solve_cmd, "--relinearize-max-leaves", solve->relinearize_max_leaves,
          "treemap: at most this many of those a step, the most drifted first (0: no cap)",
          CLI::NonNegativeNumber);
  Checked(solve_cmd, "--relinearize-rounds", solve->relinearize_rounds,
          "treemap: rounds of those a step, at most: after the step's estimate, another round, update and "
          "estimate while the last one relinearised a leaf",
          CLI::PositiveNumber);
  Checked(solve_cmd, "--rotate-joined", solve->rotate_joined,
          "treemap: each step, rotate joined leaves whose positions turned more than this (rad) since they "
          "were formed, exactly (0: off)",
          CLI::NonNegativeNumber);
  Checked(solve_cmd, "--rotate-max-leaves", solve->rotate_max_leaves,
          "treemap: at most this many of those rotations a step, the most turned first (0: no cap)",
          CLI::NonNegativeNumber);
  Checked(solve_cmd, "--rotate-checks", solve->rotate_checks,
          "treemap: fit at most this many joined leaves a step, in turn (0: every one, every step)",
          CLI::NonNegativeNumber);
  solve_cmd->add_flag("--marginalize-poses", solve->marginalize_poses,
                      "treemap, landmark files: let joins drop old poses (they keep their last estimate)");
  Checked(solve_cmd, "--storage", solve->storage,
          "treemap: precision the node factors are stored in (arithmetic stays double)",
          CLI::IsMember({"double", "float"}));
}

// The auto engine's options (SGD, then Gauss-Newton) and Gauss-Newton's tolerance.
void AddAutoOptions(CLI::App* solve_cmd, SolveCommandOptions* solve) {
  Checked(solve_cmd, "--function-tolerance", solve->function_tolerance,
          "gn, auto: converged when a step lowers chi2 by less than this fraction", CLI::Range(0.0, 1.0));
  Checked(solve_cmd, "--sgd-iterations", solve->sgd_iterations, "auto: at most this many SGD passes",
          CLI::NonNegativeNumber);
  Checked(solve_cmd, "--sgd-min-iterations", solve->sgd_min_iterations,
          "auto: at least this many SGD passes before --sgd-decrease can stop SGD", CLI::NonNegativeNumber);
  Checked(solve_cmd, "--sgd-decrease", solve->sgd_decrease,
          "auto: SGD until a pass lowers chi2 by less than this fraction, then gn", CLI::Range(0.0, 1.0));
  Checked(solve_cmd, "--fit-sigmas", solve->fit_sigmas,
          "auto: a minimum with chi2 above r + this * sqrt(2r) (r: redundancy) is retried from the chordal "
          "start and the lower kept; 0: never",
          CLI::NonNegativeNumber);
}

// What solve does around any engine: polishing, judging the result and drawing frames.
void AddPolishAndFrames(CLI::App* solve_cmd, SolveCommandOptions* solve) {
  solve_cmd->add_flag("--polish", solve->polish, "Run Ceres from the engine's result");
  solve_cmd->add_flag("--quality", solve->quality,
                      "Judge the result against the optimum of the same data (Ceres to convergence): excess "
                      "chi2 per estimated scalar and aligned RMS, for the result and the input's estimate");
  solve_cmd->add_option(
      "--frames", solve->frames,
      "Iterative engines, treemap: write map frames DIR/frame_00000.png, ... (loopbench video)");
  Checked(solve_cmd, "--every", solve->every, "With --frames: a frame every N iterations (and the last)",
          CLI::PositiveNumber);
  solve_cmd->add_option("--truth", solve->frames_truth,
                        "Ground truth (same ids): drawn under treemap's --frames; --quality's RMS to it");
  solve_cmd->add_option("--plan", solve->frames_plan,
                        "treemap, with --frames: floor-plan JSON drawn underneath");
}

CLI::App* AddSolve(CLI::App* app, SolveCommandOptions* solve) {
  CLI::App* solve_cmd = app->add_subcommand("solve", "Optimise a 2-D pose graph or landmark problem");
  std::vector<std::string> engine_names;
  std::string engine_help = "Optimiser:";
  for (const loopbench::EngineInfo& e : loopbench::Engines()) {
    engine_names.push_back(e.name);
    engine_help += "\n  " + e.name + ": " + e.description;
  }
  Checked(solve_cmd, "--engine", solve->engine, engine_help, CLI::IsMember(engine_names));
  Checked(solve_cmd, "--init", solve->init,
          "Initial estimate: file, odometry, tree, chordal, incremental (poses in id order, growing prefixes "
          "solved by gn), or best (all, keep lowest chi2; ceres only)",
          CLI::IsMember({"file", "odometry", "tree", "chordal", "incremental", "best"}));
  solve_cmd->add_option("--in", solve->in, "Input graph file")->required();
  AddReadOptions(solve_cmd, "--format", &solve->format, &solve->strict, &solve->quiet);
  solve_cmd->add_option("--out", solve->out, "Write the optimised graph here (g2o)");
  solve_cmd->add_option("--report", solve->report, "Write the report JSON here (default: stdout)");
  solve_cmd
      ->add_option("--max-iterations", solve->max_iterations,
                   "ceres: iterations per start (default 200); gn, auto: steps (default 2000)")
      ->check(CLI::PositiveNumber);
  Checked(solve_cmd, "--threads", solve->threads, "Solver threads", CLI::PositiveNumber);
  AddIterativeOptions(solve_cmd, solve);
  AddTreemapOptions(solve_cmd, solve);
  AddAutoOptions(solve_cmd, solve);
  AddPolishAndFrames(solve_cmd, solve);
  return solve_cmd;
}

CLI::App* AddStats(CLI::App* app, StatsCommandOptions* stats) {
  CLI::App* stats_cmd =
      app->add_subcommand("stats", "Counts, chi2 of the file's estimate, connectivity, odometry/loop split");
  stats_cmd->add_option("file", stats->in, "Input graph file")->required();
  AddReadOptions(stats_cmd, "--format", &stats->format, &stats->strict, &stats->quiet);
  stats_cmd->add_flag("--json", stats->json, "Print JSON instead of text");
  return stats_cmd;
}

CLI::App* AddConvert(CLI::App* app, ConvertCommandOptions* convert) {
  CLI::App* convert_cmd = app->add_subcommand("convert", "Convert between g2o, TORO and iSAM text formats");
  convert_cmd->add_option("in", convert->in, "Input graph file")->required();
  convert_cmd->add_option("out", convert->out, "Output graph file")->required();
  AddReadOptions(convert_cmd, "--from", &convert->from, &convert->strict, &convert->quiet);
  convert_cmd->add_option("--to", convert->to, "Output format")
      ->check(CLI::IsMember({"g2o", "toro", "isam"}))
      ->required();
  return convert_cmd;
}

// A `generate` subcommand with the options every world has: its seed and the output directory.
CLI::App* AddWorldCommand(CLI::App* generate_cmd, const std::string& name, const std::string& help,
                          std::uint64_t* seed, std::string* out) {
  CLI::App* cmd = generate_cmd->add_subcommand(name, help);
  cmd->add_option("--seed", *seed, "Random seed")->capture_default_str();
  cmd->add_option("--out", *out, "Output directory")->required();
  return cmd;
}

CLI::App* AddGenerateSmall(CLI::App* generate_cmd, GenerateSmallCommandOptions* small) {
  CLI::App* small_cmd =
      AddWorldCommand(generate_cmd, "small", "A small grid world with loop closures (and landmarks)",
                      &small->world.seed, &small->out);
  Checked(small_cmd, "--poses", small->world.poses, "Number of poses", CLI::Range(2, 10000000));
  Checked(small_cmd, "--landmarks", small->world.landmarks, "Number of point landmarks",
          CLI::NonNegativeNumber);
  return small_cmd;
}

CLI::App* AddGenerateManhattan(CLI::App* generate_cmd, GenerateManhattanCommandOptions* manhattan) {
  CLI::App* manhattan_cmd = AddWorldCommand(
      generate_cmd, "manhattan", "Olson's Manhattan world (M3500-like): world.g2o, truth.g2o, world.json",
      &manhattan->world.seed, &manhattan->out);
  Checked(manhattan_cmd, "--poses", manhattan->world.poses, "Number of poses", CLI::Range(2, 100000000));
  Checked(manhattan_cmd, "--extra-rotation-sigma", manhattan->world.extra_rotation_sigma,
          "Extra noise (rad) on every relative rotation (M3500a/b/c: 0.1/0.2/0.3)", CLI::NonNegativeNumber);
  manhattan_cmd->add_flag("--newer-first", manhattan->world.newer_first,
                          "Store closures newer -> older (M3500's files: older -> newer)");
  return manhattan_cmd;
}

CLI::App* AddGenerateBuilding(CLI::App* generate_cmd, GenerateBuildingCommandOptions* building) {
  CLI::App* building_cmd = AddWorldCommand(
      generate_cmd, "building", "A DLR-like office building: world.g2o, truth.g2o, plan.json, world.json",
      &building->world.seed, &building->out);
  building_cmd->add_option("--laps", building->world.laps, "Times the tour is driven (1 to 20)")
      ->capture_default_str();
  return building_cmd;
}

CLI::App* AddGenerateMillion(CLI::App* generate_cmd, GenerateMillionCommandOptions* million) {
  CLI::App* million_cmd =
      AddWorldCommand(generate_cmd, "million",
                      "The million-landmark towers, streamed: world.g2o, truth.g2o, plan.json, world.json",
                      &million->world.seed, &million->out);
  million_cmd->add_option("--towers", million->world.towers, "Towers side by side")->capture_default_str();
  million_cmd->add_option("--stories", million->world.stories, "Stories per tower")->capture_default_str();
  return million_cmd;
}

CLI::App* AddRender(CLI::App* app, RenderCommandOptions* render) {
  CLI::App* render_cmd = app->add_subcommand(
      "render", "Draw a graph file's map (trajectory, edges, landmarks, truth, walls) into a PNG");
  render_cmd->add_option("--in", render->in, "Input graph file")->required();
  render_cmd->add_option("--truth", render->truth, "Ground truth graph file with the same ids");
  render_cmd->add_option("--plan", render->plan, "Floor-plan JSON {\"walls\": [[x1,y1,x2,y2], ...]}");
  render_cmd->add_option("--out", render->out, "Output PNG")->required();
  render_cmd->add_option("--size", render->size, "Image size WxH")->capture_default_str();
  render_cmd->add_option("--caption", render->caption, "Caption (stored in the PNG's Caption text chunk)");
  AddReadOptions(render_cmd, "--format", &render->format, &render->strict, &render->quiet);
  return render_cmd;
}

CLI::App* AddVideo(CLI::App* app, VideoCommandOptions* video) {
  CLI::App* video_cmd = app->add_subcommand(
      "video", "Assemble DIR/frame_%05d.png into an MP4 with ffmpeg (exit 4 when ffmpeg is not on PATH)");
  video_cmd->add_option("dir", video->dir, "Directory of frame_00000.png, frame_00001.png, ...")->required();
  video_cmd->add_option("out", video->out, "Output MP4")->required();
  Checked(video_cmd, "--fps", video->fps, "Frames per second", CLI::Range(1, 1000));
  return video_cmd;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace loopbench::cli;
  CLI::App app{
      "loopbench: reproduce and measure 2-D SLAM back-ends (treemap, Olson's SGD) against Ceres.\n"
      "Exit status: 0 ok, 2 bad usage, 3 bad input, 4 missing external tool (video: ffmpeg; render and\n"
      "--frames: the renderer)."};
  app.require_subcommand(1);
  const std::string command_line = JoinArgs(argc, argv);

  SolveCommandOptions solve;
  StatsCommandOptions stats;
  ConvertCommandOptions convert;
  GenerateSmallCommandOptions small;
  GenerateManhattanCommandOptions manhattan;
  GenerateBuildingCommandOptions building;
  GenerateMillionCommandOptions million;
  RenderCommandOptions render;
  VideoCommandOptions video;
  solve.command_line = small.command_line = manhattan.command_line = building.command_line =
      million.command_line = render.command_line = command_line;
  CLI::App* solve_cmd = AddSolve(&app, &solve);
  CLI::App* stats_cmd = AddStats(&app, &stats);
  CLI::App* convert_cmd = AddConvert(&app, &convert);

  CLI::App* generate_cmd = app.add_subcommand("generate", "Generate a synthetic world");
  generate_cmd->require_subcommand(1);
  CLI::App* small_cmd = AddGenerateSmall(generate_cmd, &small);
  CLI::App* manhattan_cmd = AddGenerateManhattan(generate_cmd, &manhattan);
  CLI::App* building_cmd = AddGenerateBuilding(generate_cmd, &building);
  CLI::App* million_cmd = AddGenerateMillion(generate_cmd, &million);
  CLI::App* render_cmd = AddRender(&app, &render);
  CLI::App* video_cmd = AddVideo(&app, &video);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  // Options that the chosen engine would silently ignore are usage errors (the registry declares them).
  if (solve_cmd->parsed()) {
    if (const int code = CheckSolveOptions(*solve_cmd, solve); code != 0) return code;
  }

  try {
    if (solve_cmd->parsed()) return RunSolve(solve);
    if (stats_cmd->parsed()) return RunStats(stats);
    if (convert_cmd->parsed()) return RunConvert(convert);
    if (small_cmd->parsed()) return RunGenerateSmall(small);
    if (manhattan_cmd->parsed()) return RunGenerateManhattan(manhattan);
    if (building_cmd->parsed()) return RunGenerateBuilding(building);
    if (million_cmd->parsed()) return RunGenerateMillion(million);
    if (render_cmd->parsed()) return RunRender(render);
    if (video_cmd->parsed()) return RunVideo(video);
  } catch (const loopbench::InputError& e) {
    std::cerr << "loopbench: error: " << e.what() << "\n";
    return 3;
  } catch (const UsageError& e) {
    std::cerr << "loopbench: usage error: " << e.what() << "\n";
    return 2;
  } catch (const loopbench::RendererUnavailable& e) {  // solve --frames in a build that cannot draw
    std::cerr << "loopbench: error: " << e.what() << "\n";
    return kExitMissingTool;
  } catch (const std::exception& e) {
    std::cerr << "loopbench: internal error: " << e.what() << "\n";
    return 1;
  }
  return 2;
}
