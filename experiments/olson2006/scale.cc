// Part (3) of the olson2006 experiment: SGD on a million-pose world streamed into its store. See scale.h.

#include "scale.h"

#if defined(__GLIBC__)
#include <malloc.h>  // malloc_trim
#endif

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>

#include "loopbench/experiments/run_support.h"
#include "loopbench/report/provenance.h"
#include "loopbench/sgd/constraint_store.h"
#include "loopbench/sgd/olson.h"
#include "loopbench/sim/manhattan.h"

namespace loopbench::olson2006 {
namespace {

using nlohmann::json;

// Part (3): the seed's scale claim (1 M poses, 2 M constraints, 176 MB): the world streamed straight into
// SGD's store (no Problem2D), then SGD passes timed. Memory both ways: the SGD state from its sizes, and the
// whole process's peak RSS (which includes the program's own baseline and the generator's transient).
json Scale(const Options& o) {
  const double rss_before = experiments::PeakRssMegabytes();
  ManhattanOptions m;
  m.poses = o.scale_poses;
  m.seed = o.seed;
  const auto start = std::chrono::steady_clock::now();
  SgdConstraintStore store = GenerateManhattanSgdStore(m);
  const double generate_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double rss_world = experiments::PeakRssMegabytes();
  // The generator's freed heap (mostly its spatial hash's small nodes, which glibc keeps resident) goes back
  // to the system before SGD allocates, so that the peak below is the store's and SGD's.
  const double rss_generated = experiments::CurrentRssMegabytes();
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
  const double rss_trimmed = experiments::CurrentRssMegabytes();
  const std::size_t store_bytes = store.Bytes();
  SgdOptions sgd;
  sgd.stopping.max_iterations = o.scale_iterations;
  std::size_t state_bytes = 0;
  const IterativeSummary s = SolveSgd(sgd, &store, &state_bytes);
  const double mb = 1024.0 * 1024.0;
  const auto store_b = static_cast<double>(store_bytes), state_b = static_cast<double>(state_bytes);
  const double poses = store.num_poses(), constraints = static_cast<double>(store.num_constraints());
  const double per_constraint = sizeof(SgdConstraint);
  return {{"poses", store.num_poses()},
          {"constraints", store.num_constraints()},
          {"information_matrices", store.num_information_matrices()},
          {"generate_seconds", generate_seconds},
          {"sgd_iterations", s.iterations},
          {"sgd_seconds_per_iteration", s.seconds / std::max(1, s.iterations)},
          {"sgd_trace", ToJson(s)["trace"]},
          {"store_mb", store_b / mb},
          {"sgd_working_state_mb", state_b / mb},
          {"sgd_state_mb", (store_b + state_b) / mb},
          {"bytes_per_pose", (store_b + state_b - constraints * per_constraint) / poses},
          {"bytes_per_constraint", per_constraint},
          {"peak_rss_mb_before", rss_before},
          {"peak_rss_mb_after_generation", rss_world},
          {"rss_mb_after_generation", rss_generated},
          {"rss_mb_after_heap_trim", rss_trimmed},
          {"peak_rss_mb_after_sgd", experiments::PeakRssMegabytes()},
          {"note",
           "the world is streamed from the generator into SGD's constraint store (docs/sgd.md §1.13), never "
           "held as a Problem2D. sgd_state_mb: the store (poses, constraints, the one information matrix) "
           "and the incremental state's weights and tree, from their sizes; bytes_per_pose counts all but "
           "the constraints. peak_rss_mb_*: getrusage's peak for the whole process, its baseline (program "
           "and libraries, peak_rss_mb_before) included; the generator's freed heap is handed back "
           "(malloc_trim) before SGD starts (rss_mb_after_generation, rss_mb_after_heap_trim). MB here "
           "are MiB (2^20 bytes)"}};
}

}  // namespace

void ScalePart(const Options& o, const std::filesystem::path& dir, std::ostringstream& md) {
  json scale = Scale(o);
  md << "\nScale: " << scale["poses"].get<int>() << " poses, " << scale["constraints"].get<int>()
     << " constraints: SGD " << scale["sgd_seconds_per_iteration"].get<double>()
     << " s per iteration, peak RSS " << scale["peak_rss_mb_after_sgd"].get<double>() << " MB (SGD state "
     << scale["sgd_state_mb"].get<double>() << " MB)\n";
  scale["options"] = ToJson(o);
  scale["provenance"] = CollectProvenance({"", o.seed, o.command_line});
  experiments::WriteJson(dir / "scale.json", scale);
}

}  // namespace loopbench::olson2006
