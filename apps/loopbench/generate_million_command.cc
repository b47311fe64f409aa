// loopbench generate million: the streamed million-landmark world (sim/million.h) written as it is
// produced, so memory stays O(landmarks) however many steps the tour has.

#include <charconv>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>

#include "generate_common.h"
#include "loopbench/geometry/angles.h"
#include "loopbench/model/input_error.h"
#include "loopbench/model/residuals.h"

namespace loopbench::cli {
namespace {

// A g2o writer that appends records to a buffer and flushes it in large blocks; numbers in their
// shortest round-trip form, as io/g2o.h writes them.
class G2oStream {
 public:
  explicit G2oStream(const std::string& path) : path_(path), out_(path, std::ios::binary) {
    if (!out_) throw InputError(path, 0, "cannot open for writing");
    buffer_.reserve(kFlush + 4096);
  }
  ~G2oStream() { Flush(); }

  void Pose(std::int64_t id, const SE2& x) {
    Head("VERTEX_SE2", {id});
    Num(x.x()), Num(x.y()), Num(NormalizeAngle(x.theta()));
    End();
  }
  void Point(std::int64_t id, const Vector2& p) {
    Head("VERTEX_XY", {id});
    Num(p.x()), Num(p.y());
    End();
  }
  void Edge(std::int64_t from, std::int64_t to, const SE2& z, const Matrix3& info) {
    Head("EDGE_SE2", {from, to});
    Num(z.x()), Num(z.y()), Num(z.theta());
    for (int r = 0; r < 3; ++r) {
      for (int c = r; c < 3; ++c) Num(info(r, c));
    }
    End();
  }
  void Observation(std::int64_t pose, std::int64_t point, const Vector2& z, const Matrix2& info) {
    Head("EDGE_SE2_XY", {pose, point});
    Num(z.x()), Num(z.y()), Num(info(0, 0)), Num(info(0, 1)), Num(info(1, 1));
    End();
  }
  void Flush() {
    out_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
    buffer_.clear();
    if (!out_) throw InputError(path_, 0, "write failed");
  }

 private:
  static constexpr size_t kFlush = 1 << 20;
  // The tag and the record's ids, each after a space.
  void Head(const char* tag, std::initializer_list<std::int64_t> ids) {
    buffer_ += tag;
    for (std::int64_t id : ids) {
      buffer_ += ' ';
      buffer_ += std::to_string(id);
    }
  }
  void Num(double v) {
    char b[32];
    const auto r = std::to_chars(b, b + sizeof(b), v);
    buffer_ += ' ';
    buffer_.append(b, r.ptr);
  }
  void End() {
    buffer_ += '\n';
    if (buffer_.size() >= kFlush) Flush();
  }

  std::string path_;
  std::ofstream out_;
  std::string buffer_;
};

}  // namespace

int RunGenerateMillion(const GenerateMillionCommandOptions& o) {
  const MillionOptions& options = o.world;
  StartWorld(options, o.out);
  const std::filesystem::path dir(o.out);
  const auto started = std::chrono::steady_clock::now();

  MillionWorld world(options);
  const std::int64_t first_point = world.total_poses();  // points after every pose, as the building
  double chi2_truth = 0, chi2_dead_reckoning = 0;
  {
    G2oStream out((dir / "world.g2o").string()), truth((dir / "truth.g2o").string());
    MillionStep step;
    SE2 dead_reckoning, previous_truth;
    std::vector<Vector2> first_estimate;  // dead-reckoned landmark positions, by id
    while (world.Next(&step)) {
      if (step.pose == 0) {
        dead_reckoning = step.true_pose;
      } else {
        dead_reckoning = dead_reckoning * step.odometry();
        const Vector3 e = PoseEdgeError(previous_truth, step.true_pose, step.odometry());
        chi2_truth += e.dot(step.odometry_information() * e);
      }
      out.Pose(step.pose, dead_reckoning);
      truth.Pose(step.pose, step.true_pose);
      if (step.pose > 0) {
        out.Edge(step.pose - 1, step.pose, step.odometry(), step.odometry_information());
        truth.Edge(step.pose - 1, step.pose, step.odometry(), step.odometry_information());
      }
      for (const Observation& obs : step.observations) {
        const std::int64_t id = first_point + obs.point;
        if (obs.point == static_cast<int>(first_estimate.size())) {
          first_estimate.push_back(TransformPoint(dead_reckoning, obs.measurement));
          out.Point(id, first_estimate.back());
          truth.Point(id, world.TrueLandmark(obs.point));
        }
        out.Observation(step.pose, id, obs.measurement, obs.information);
        truth.Observation(step.pose, id, obs.measurement, obs.information);
        const Vector2 et = ObservationError(step.true_pose, world.TrueLandmark(obs.point), obs.measurement);
        chi2_truth += et.dot(obs.information * et);
        const Vector2 ed = ObservationError(dead_reckoning, first_estimate[obs.point], obs.measurement);
        chi2_dead_reckoning += ed.dot(obs.information * ed);
      }
      previous_truth = step.true_pose;
      if (step.pose % 200000 == 0) {
        Progress("loopbench generate million: step " + std::to_string(step.pose) + " of " +
                 std::to_string(world.total_poses()) + ", " + std::to_string(world.stats().landmarks) +
                 " landmarks");
      }
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

  nlohmann::json plan = world.FloorPlanJson(0, 0);  // drawable: the ground floor of every tower
  for (int t = 1; t < options.towers; ++t) {
    const nlohmann::json more = world.FloorPlanJson(t, 0);
    for (const auto& key : {"walls", "doors"}) {
      for (const auto& s : more[key]) plan[key].push_back(s);
    }
  }
  nlohmann::json stories = nlohmann::json::array();
  for (int t = 0; t < options.towers; ++t) {
    stories.push_back({{"tower", t},
                       {"ground", world.FloorPlanJson(t, 0)},
                       {"upper", options.stories > 1 ? world.FloorPlanJson(t, 1) : nlohmann::json()}});
  }
  plan["stories"] = stories;
  WriteText((dir / "plan.json").string(), plan.dump() + "\n");

  const MillionStats& stats = world.stats();
  nlohmann::json info = WorldInfo("million", options, stats, FreseMillionReferenceStats());
  info["landmarks_per_story"] = world.landmarks_per_story();
  info["chi2_dead_reckoning"] = chi2_dead_reckoning;
  info["chi2_ground_truth"] = chi2_truth;
  info["residuals"] = 3 * (static_cast<std::int64_t>(stats.poses) - 1) + 2 * stats.observations;
  info["generation_seconds"] = seconds;
  info["steps_per_second"] = stats.poses / seconds;
  info["files"] = {{"world", "world.g2o"}, {"truth", "truth.g2o"}, {"plan", "plan.json"}};
  FinishWorld(info, o.out, options.seed, o.command_line);
  return 0;
}

}  // namespace loopbench::cli
