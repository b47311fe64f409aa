// A map render through the OSMesa back-end: the Manhattan world's scene (trajectory, odometry and
// loop-closure edges) drawn at 512 x 512 and read back. The first image (context creation, llvmpipe's
// shader compiles) is made before timing. Counters: segments and points drawn (exact), and the pixels
// that are not background; llvmpipe's rasterisation may differ slightly between CPUs, so that counter
// has a tolerance in scripts/bench_compare.py.

#include <benchmark/benchmark.h>

#include <memory>

#include "loopbench/plots/renderer.h"
#include "loopbench/plots/scene.h"
#include "perf_support.h"

namespace loopbench::bench {
namespace {

void BM_RenderMap(benchmark::State& state) {
  const MapScene scene = MapSceneFromProblem(Manhattan1000());
  DrawMapOptions options;
  options.width = options.height = static_cast<int>(state.range(0));
  options.text = false;  // the back-end's work only; the counters stay comparable with earlier records
  if (!HaveRenderer()) {
    state.SkipWithError("built without OSMesa (-DLOOPBENCH_WITH_OSMESA=OFF)");
    return;
  }
  const std::unique_ptr<Renderer> renderer = MakeRenderer();
  Image image = DrawMap(scene, *renderer, options);
  for (auto _ : state) {
    image = DrawMap(scene, *renderer, options);
    benchmark::DoNotOptimize(image.rgba.data());
  }
  std::int64_t ink = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) ink += image.at(x, y) == palette::kBackground ? 0 : 1;
  }
  state.counters["ink_pixels"] = static_cast<double>(ink);
  state.counters["segments"] = static_cast<double>(scene.odometry_edges.size() + scene.loop_closures.size());
  state.counters["points"] = static_cast<double>(scene.trajectory.size());
}
BENCHMARK(BM_RenderMap)->ArgName("size")->Arg(512)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace loopbench::bench
