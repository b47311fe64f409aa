// olson2006: the reproduction of Olson, Leonard & Teller (ICRA 2006). See olson2006.h.

#include <CLI/CLI.hpp>
#include <iostream>

#include "loopbench/model/input_error.h"
#include "olson2006.h"

int main(int argc, char** argv) {
  namespace ex = loopbench::olson2006;
  ex::Options o;
  for (int i = 0; i < argc; ++i) o.command_line.append(i ? " " : "").append(argv[i]);
  CLI::App app{
      "Olson 2006 reproduction: Gauss-Seidel, MLR and SGD from dead reckoning; poor initial estimates.\n"
      "Writes JSON and summary.md under --out; prints the summary tables on stdout."};
  app.add_option("--poses", o.poses, "Poses of the generated Manhattan world")->capture_default_str();
  app.add_option("--seed", o.seed, "Seed of the generated world")->capture_default_str();
  app.add_option("--file", o.files, "Also compare on this pose graph (repeatable)");
  app.add_option("--seconds", o.seconds_per_engine, "Time budget per engine (s)")->capture_default_str();
  app.add_option("--rotation-noise", o.rotation_noise,
                 "Extra rotation sigmas for the poor-initial-estimate runs")
      ->capture_default_str();
  app.add_option("--poor-file", o.poor_files, "Also run the poor-initial-estimate comparison on this file");
  app.add_option("--poor-sgd-iterations", o.poor_sgd_iterations, "SGD passes before the Ceres polish")
      ->capture_default_str();
  app.add_option("--scale-poses", o.scale_poses, "Also time SGD on a Manhattan world this large (0: skip)")
      ->capture_default_str();
  app.add_option("--scale-iterations", o.scale_iterations, "SGD passes for the scale run")
      ->capture_default_str();
  app.add_option("--parts", o.parts,
                 "Parts to run, comma-separated: compare (1), poor (2), scale (3, needs --scale-poses); "
                 "summary.md is written only with compare and poor")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--out", o.out_dir, "Output directory")->capture_default_str();
  app.add_flag("!--no-generated", o.generated, "Files only: no generated world (needs --tag)");
  app.add_option("--tag", o.tag, "Names summary_<tag>.md and poor_initial_<tag>.json");
  app.add_flag("--state-space", o.state_space,
               "Run the state-space study (incremental, global, relative SGD) instead");
  app.add_option("--state-space-seconds", o.state_space_seconds, "State-space study: budget per state (s)")
      ->capture_default_str();
  app.add_option("--state-space-sizes", o.state_space_sizes,
                 "State-space study: Manhattan sizes for the per-constraint cost (0 to skip)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--frames", o.frames_dir,
                 "Write SGD's map frames on the generated world into this directory");
  app.add_option("--every", o.frames_every, "With --frames: a frame every N SGD iterations (and the last)")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (o.state_space_sizes == std::vector<int>{0}) o.state_space_sizes.clear();
  if (std::string why; !o.IsValid(&why)) {
    std::cerr << "olson2006: " << why << "\n";
    return 2;
  }
  try {
    std::cout << (o.state_space ? ex::RunStateSpace(o) : ex::Run(o));
  } catch (const loopbench::InputError& e) {
    std::cerr << "olson2006: error: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {  // e.g. an engine rejecting a landmark --file
    std::cerr << "olson2006: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
