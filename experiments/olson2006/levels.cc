#include "levels.h"

#include <sstream>

namespace loopbench::olson2006 {
namespace {

using nlohmann::json;
constexpr double kLevels[] = {10.0, 2.0, 1.1};  // multiples of chi2*

std::string Key(double level) {
  std::ostringstream key;
  key << level << "x";
  return key.str();
}

std::string Cell(const json& j) {
  if (j.is_null()) return "—";
  std::ostringstream s;
  s.precision(3);
  s << j["seconds"].get<double>() << " s (" << j["iteration"].get<int>() << ")";
  return s.str();
}

}  // namespace

json TimesToLevels(const std::vector<TracePoint>& trace, double chi2_star) {
  json levels = json::object();
  for (double level : kLevels) {
    json hit = nullptr;
    for (const TracePoint& t : trace) {
      if (t.chi2 <= level * chi2_star) {
        hit = {{"seconds", t.seconds}, {"iteration", t.iteration}};
        break;
      }
    }
    levels[Key(level)] = hit;
  }
  return levels;
}

std::string LevelCells(const json& time_to_level) {
  std::string cells;
  for (double level : kLevels) cells += (cells.empty() ? "" : " | ") + Cell(time_to_level[Key(level)]);
  return cells;
}

}  // namespace loopbench::olson2006
