#include "loopbench/experiments/map_quality.h"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "loopbench/experiments/run_support.h"
#include "loopbench/model/chi2.h"

namespace loopbench::experiments {
namespace {

using nlohmann::json;

std::vector<Vector2> Landmarks(const Problem2D& p) {
  std::vector<Vector2> out;
  out.reserve(p.points.size());
  for (const PointVertex& v : p.points) out.push_back(v.estimate);
  return out;
}

bool AllFinite(const std::vector<Vector2>& landmarks) {
  for (const Vector2& l : landmarks)
    if (!l.allFinite()) return false;
  return true;
}

json RunJson(const GroundTruthRun& run) {
  return {{"iterations", run.iterations},
          {"converged", run.converged},
          {"initial_chi2", run.initial_chi2},
          {"final_chi2", run.final_chi2},
          {"seconds", run.seconds}};
}

// A start for the poses given the landmarks: a pose that sees two or more of them at the rigid motion that
// fits its measurements onto them, any other by its odometry from the previous pose (dead reckoning would
// start the solve kilometres away on the large worlds).
void PosesFromLandmarks(const std::vector<Vector2>& landmarks, Problem2D* p) {
  const size_t poses = p->poses.size();
  std::vector<std::vector<Vector2>> seen(poses), at(poses);
  for (const Observation& o : p->observations) {
    seen[static_cast<size_t>(o.pose)].push_back(o.measurement);
    at[static_cast<size_t>(o.pose)].push_back(landmarks[static_cast<size_t>(o.point)]);
  }
  SE2 previous_dr = p->poses.empty() ? SE2() : p->poses[0].estimate;
  for (size_t k = 0; k < poses; ++k) {
    const SE2 dr = p->poses[k].estimate;
    if (seen[k].size() >= 2)
      p->poses[k].estimate = RigidAlignment(seen[k], at[k]);
    else if (k > 0)
      p->poses[k].estimate = p->poses[k - 1].estimate * Between(previous_dr, dr);
    previous_dr = dr;
  }
}

}  // namespace

Problem2D ProfilePoses(const Problem2D& problem, const std::vector<Vector2>& landmarks, int max_iterations,
                       GroundTruthRun* run, const std::vector<int>* held) {
  if (landmarks.size() != problem.points.size())
    throw std::invalid_argument(problem.source + ": " + std::to_string(landmarks.size()) +
                                " landmark estimates for " + std::to_string(problem.points.size()) +
                                " landmarks");
  Problem2D p = problem;
  p.fixed_poses.clear();
  p.fixed_points.clear();
  for (size_t j = 0; j < landmarks.size(); ++j) {
    p.points[j].estimate = landmarks[j];
    if (!held) p.fixed_points.push_back(static_cast<int>(j));  // with points fixed, no pose is (GaugePoses)
  }
  for (int j : held ? *held : std::vector<int>{}) {
    if (j < 0 || j >= static_cast<int>(landmarks.size()))
      throw std::invalid_argument(problem.source + ": held landmark " + std::to_string(j) + " of " +
                                  std::to_string(landmarks.size()));
    p.fixed_points.push_back(j);
  }
  PosesFromLandmarks(landmarks, &p);
  GroundTruthOptions g;
  g.max_iterations = max_iterations;
  const GroundTruthSummary s = SolveGroundTruth(g, &p);
  if (run) *run = s.best();
  p.fixed_points.clear();
  p.fixed_poses = problem.fixed_poses;
  return p;
}

MapQuality LandmarkQuality(const Problem2D& profiled, const Problem2D& optimum, const Problem2D* truth) {
  MapQuality q;
  q.chi2 = Chi2(profiled);
  q.chi2_star = Chi2(optimum);
  q.delta_chi2 = q.chi2 - q.chi2_star;
  q.dof = 2 * static_cast<int>(profiled.points.size()) - 3;
  q.delta_chi2_per_dof = q.dof > 0 ? q.delta_chi2 / q.dof : 0.0;
  const std::vector<Vector2> here = Landmarks(profiled);
  q.rms_to_optimum_m = AlignedRms(here, Landmarks(optimum));
  if (truth) q.rms_to_truth_m = AlignedRms(here, Landmarks(*truth));
  return q;
}

json QualityTable(const Problem2D& problem, const Problem2D* truth,
                  const std::vector<QualityCandidate>& candidates, const QualityOptions& o,
                  Problem2D* optimum_out) {
  // Each candidate's landmarks with the poses that fit them best; the lowest estimate is the start.
  struct Row {
    const QualityCandidate* c;
    Problem2D profiled;
    GroundTruthRun run;
  };
  std::vector<Row> rows;
  json skipped = json::array();
  const Problem2D* start = nullptr;
  std::string start_name;
  double start_chi2 = std::numeric_limits<double>::infinity();
  auto consider = [&](const Problem2D* p, const std::string& name) {
    const double chi2 = Chi2(*p);
    if (chi2 < start_chi2) start = p, start_chi2 = chi2, start_name = name;
  };
  rows.reserve(candidates.size());
  for (const QualityCandidate& c : candidates) {
    if (c.landmarks.size() != problem.points.size() || !AllFinite(c.landmarks)) {
      skipped.push_back({{"engine", c.engine}, {"skipped", "incomplete map"}});
      continue;
    }
    Progress(o.progress, problem.source + " quality: " + c.engine + "'s poses given its map");
    rows.push_back({&c, {}, {}});
    rows.back().profiled = ProfilePoses(problem, c.landmarks, o.profile_iterations, &rows.back().run);
  }
  for (const Row& r : rows) {
    consider(&r.profiled, r.c->engine + ", poses refitted to its map");
    if (r.c->full) consider(r.c->full, r.c->engine);
  }
  if (!start) return {{"skipped", "no complete map to start the optimum from"}, {"rows", skipped}};

  Progress(o.progress, problem.source + " quality: the optimum from " + start_name);
  Problem2D optimum = *start;
  GroundTruthOptions g;
  g.max_iterations = o.max_iterations;
  const GroundTruthSummary s = SolveGroundTruth(g, &optimum);
  GroundTruthRun check;
  const Problem2D own = ProfilePoses(problem, Landmarks(optimum), o.profile_iterations, &check);
  json out = {
      {"optimum",
       {{"chi2_star", Chi2(optimum)},
        {"start", start_name},
        {"start_chi2", start_chi2},
        {"max_iterations", o.max_iterations},
        {"solve", RunJson(s.best())},
        {"converged", s.best().converged},
        {"own_landmarks_delta_chi2", Chi2(own) - Chi2(optimum)},
        {"rms_to_truth_m", truth ? json(AlignedRms(Positions(optimum), Positions(*truth))) : json(nullptr)},
        {"landmark_rms_to_truth_m",
         truth ? json(AlignedRms(Landmarks(optimum), Landmarks(*truth))) : json(nullptr)}}}};
  json table = json::array();
  for (const Row& r : rows) {
    json row = {{"engine", r.c->engine},
                {"landmarks_only", ToJson(LandmarkQuality(r.profiled, optimum, truth))},
                {"poses_given_landmarks", RunJson(r.run)}};
    row["full"] = r.c->full ? ToJson(CompareToOptimum(*r.c->full, optimum, truth)) : json(nullptr);
    table.push_back(row);
  }
  for (const json& s2 : skipped) table.push_back(s2);
  out["rows"] = table;
  if (optimum_out) *optimum_out = std::move(optimum);
  return out;
}

}  // namespace loopbench::experiments
