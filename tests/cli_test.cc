// End-to-end checks of the loopbench command: exit codes (0 ok, 2 bad usage, 3 bad input), one-line
// "file:line: reason" errors, and the report keys.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace {

struct Result {
  int exit_code;
  std::string out, err;
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A path unique to the running test, so that ctest can run the cases in parallel.
std::string Temp(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string test = std::string(info->test_suite_name()) + "." + info->name();
  std::replace(test.begin(), test.end(), '/', '_');
  return ::testing::TempDir() + "/cli_test_" + test + "_" + name;
}

Result RunCli(const std::string& args) {
  const std::string out = Temp("stdout"), err = Temp("stderr");
  const std::string command = std::string(LOOPBENCH_CLI) + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(command.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(out), Slurp(err)};
}

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = Temp(name);
  std::ofstream(path) << text;
  return path;
}

const char* kGood =
    "VERTEX_SE2 0 0 0 0\n"
    "VERTEX_SE2 1 1 0 0\n"
    "VERTEX_SE2 2 1 1 1.5707963267948966\n"
    "EDGE_SE2 0 1 1 0 0 10 1 0 20 0 30\n"
    "EDGE_SE2 1 2 0 1 1.5707963267948966 10 0 0 10 0 10\n"
    "EDGE_SE2 2 0 -1 1 1.5707963267948966 5 0 0 5 0 5\n";

TEST(Cli, HelpExitsZeroForEverySubcommand) {
  for (const char* sub : {"", "solve", "stats", "convert", "generate", "generate small"}) {
    const Result r = RunCli(std::string(sub) + " --help");
    EXPECT_EQ(r.exit_code, 0) << sub;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << sub;
  }
}

TEST(Cli, BadUsageExitsTwo) {
  EXPECT_EQ(RunCli("").exit_code, 2);
  EXPECT_EQ(RunCli("frobnicate").exit_code, 2);
  EXPECT_EQ(RunCli("solve").exit_code, 2);  // --in is required
  EXPECT_EQ(RunCli("solve --in x.g2o --init sideways").exit_code, 2);
  EXPECT_EQ(RunCli("convert a b --to json").exit_code, 2);
  EXPECT_EQ(RunCli("generate building --laps 0 --out " + ::testing::TempDir() + "/laps0").exit_code, 2);
  // Valid options that the chosen engine would ignore, and values the engines reject.
  const std::string in = WriteFile("usage.g2o", kGood);
  EXPECT_EQ(RunCli("solve --engine ceres --trace t.json --in " + in).exit_code, 2);
  EXPECT_EQ(RunCli("solve --engine mlr --order shuffled --in " + in).exit_code, 2);
  EXPECT_EQ(RunCli("solve --engine sgd --max-iterations 5 --in " + in).exit_code, 2);
  EXPECT_EQ(RunCli("solve --engine sgd --seconds nan --in " + in).exit_code, 2);
  EXPECT_EQ(RunCli("solve --engine sgd --max-iterations 5 --polish --in " + in).exit_code, 0);
  const Result filter = RunCli("solve --engine treemap --filter-revisits --in " + in);
  EXPECT_EQ(filter.exit_code, 2);
  EXPECT_NE(filter.err.find("filter_revisits needs sparsify"), std::string::npos) << filter.err;
  EXPECT_EQ(RunCli("solve --engine treemap --sparsify --settle-steps -1 --in " + in).exit_code, 2);
}

TEST(Cli, SolveWritesAReportWithTheAgreedKeys) {
  const std::string in = WriteFile("good.g2o", kGood);
  const std::string report = Temp("report.json"), out = Temp("solution.g2o");
  const Result r =
      RunCli("solve --engine ceres --init best --in " + in + " --out " + out + " --report " + report);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "");  // the report went to its file; stdout stays for data
  const nlohmann::json j = nlohmann::json::parse(Slurp(report));
  for (const char* key : {"engine", "init", "initial_chi2", "final_chi2", "iterations", "seconds", "vertices",
                          "edges", "converged", "provenance"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  for (const char* key :
       {"loopbench_version", "git_sha", "build_type", "compiler", "cpu_model", "date_utc", "input_sha256"}) {
    EXPECT_TRUE(j["provenance"].contains(key)) << key;
  }
  EXPECT_EQ(j["vertices"], 3);
  EXPECT_EQ(j["edges"], 3);
  EXPECT_LE(j["final_chi2"].get<double>(), j["initial_chi2"].get<double>());
  // The solution reads back, and its chi2 is the report's.
  const Result stats = RunCli("stats --json " + out);
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  EXPECT_NEAR(nlohmann::json::parse(stats.out)["chi2"].get<double>(), j["final_chi2"].get<double>(), 1e-9);
}

TEST(Cli, StatsReportsCountsAndTheOdometryLoopSplit) {
  const Result r = RunCli("stats --json " + WriteFile("stats.g2o", kGood));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["poses"], 3);
  EXPECT_EQ(j["odometry_edges"], 2);
  EXPECT_EQ(j["loop_closures"], 1);
  EXPECT_EQ(j["connected"], true);
}

// Start-up: stats loads neither the Ceres module (with glog) nor libcrypto; solve, which runs Ceres and
// writes the input's SHA-256, loads all three (so the first checks can see them).
TEST(Cli, OnlyCommandsThatNeedThemLoadCeresAndLibcrypto) {
  const std::string in = WriteFile("g.g2o", kGood);
  setenv("LD_DEBUG", "libs", 1);
  const Result stats = RunCli("stats " + in);
  const Result solve = RunCli("solve --in " + in + " --report " + Temp("report.json"));
  unsetenv("LD_DEBUG");
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  ASSERT_EQ(solve.exit_code, 0) << solve.err;
  for (const char* library : {"libloopbench_ceres.so", "libglog", "libcrypto"}) {
    EXPECT_EQ(stats.err.find(library), std::string::npos) << library;
    EXPECT_NE(solve.err.find(library), std::string::npos) << library;
  }
}

TEST(Cli, ConvertRoundTripsThroughToro) {
  const std::string in = WriteFile("conv.g2o", kGood), a = Temp("a.g2o"), toro = Temp("conv.graph"),
                    b = Temp("b.g2o");
  ASSERT_EQ(RunCli("convert " + in + " " + a + " --to g2o").exit_code, 0);
  ASSERT_EQ(RunCli("convert " + a + " " + toro + " --to toro").exit_code, 0);
  ASSERT_EQ(RunCli("convert " + toro + " " + b + " --to g2o").exit_code, 0);
  EXPECT_EQ(Slurp(a), Slurp(b));
  EXPECT_NE(Slurp(toro).find("EDGE2 0 1 1 0 0 10 1 20 30 0 0"), std::string::npos) << Slurp(toro);
}

struct BadInput {
  const char* name;
  const char* text;
  int line;
  const char* keyword;
};

void PrintTo(const BadInput& bad, std::ostream* os) { *os << bad.name; }

class CliBadInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(CliBadInput, IsAOneLineErrorWithFileAndLineAndExitThree) {
  const BadInput& bad = GetParam();
  const std::string path = WriteFile(std::string(bad.name) + ".g2o", bad.text);
  for (const std::string sub : {"stats ", "solve --in "}) {
    const Result r = RunCli(sub + path);
    EXPECT_EQ(r.exit_code, 3) << sub << bad.name;
    const std::string where = path + ":" + std::to_string(bad.line) + ": ";
    EXPECT_NE(r.err.find(where), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(bad.keyword), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

INSTANTIATE_TEST_SUITE_P(
    EveryErrorPath, CliBadInput,
    ::testing::Values(
        BadInput{"truncated", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 10 0 0 10\n", 3,
                 "EDGE_SE2"},
        BadInput{"nan", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 nan 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n", 2,
                 "nan"},
        BadInput{"not_pd", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 1 2 0 1 0 1\n", 3,
                 "positive definite"},
        BadInput{"missing", "VERTEX_SE2 0 0 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n", 2, "does not exist"},
        BadInput{"duplicate", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 0 1 0 0\n", 2, "duplicate"},
        BadInput{
            "disconnected",
            "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nVERTEX_SE2 2 2 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n", 3,
            "not connected"}),
    [](const ::testing::TestParamInfo<BadInput>& param_info) { return std::string(param_info.param.name); });

TEST(Cli, MissingFileIsBadInput) {
  const Result r = RunCli("stats /nonexistent/graph.g2o");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("/nonexistent/graph.g2o"), std::string::npos);
}

TEST(Cli, GenerateSmallWritesAWorldThatSolves) {
  const std::string dir = Temp("world");
  ASSERT_EQ(RunCli("generate small --poses 60 --landmarks 10 --seed 3 --out " + dir).exit_code, 0);
  const Result r = RunCli("solve --init odometry --in " + dir + "/world.g2o");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);  // no --report: the report goes to stdout
  EXPECT_TRUE(j["converged"].get<bool>());
  EXPECT_LT(j["final_chi2"].get<double>(), j["initial_chi2"].get<double>());
}

TEST(Cli, TreemapSolveWritesTheReportKeysAndAPerStepTrace) {
  const std::string dir = Temp("world"), trace = Temp("trace.json"), report = Temp("report.json");
  ASSERT_EQ(RunCli("generate small --poses 40 --landmarks 8 --seed 2 --out " + dir).exit_code, 0);
  const std::string world = dir + "/world.g2o";
  const Result r = RunCli("solve --engine treemap --relinearize 2 --in " + world + " --trace " + trace +
                          " --report " + report);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(Slurp(report));
  for (const char* key : {"engine", "init", "initial_chi2", "final_chi2", "iterations", "seconds", "vertices",
                          "edges", "converged", "summary", "options", "provenance"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["engine"], "treemap");
  EXPECT_EQ(j["iterations"], 40);  // one step per pose
  EXPECT_LT(j["final_chi2"].get<double>(), j["initial_chi2"].get<double>());
  EXPECT_EQ(j["summary"]["relinearization_chi2"].size(), 2u);
  EXPECT_FALSE(j["summary"].contains("trace"));  // it went to --trace
  const nlohmann::json t = nlohmann::json::parse(Slurp(trace));
  ASSERT_EQ(t.size(), 40u);
  EXPECT_EQ(t[39]["step"], 39);
  for (const char* key : {"seconds", "bookkeeping_seconds", "update_seconds", "estimate_seconds", "height",
                          "largest_node", "memory_bytes", "worst_case_cost"}) {
    EXPECT_TRUE(t[39].contains(key)) << key;
  }
  // Options that do not apply are usage errors, both ways round.
  EXPECT_EQ(RunCli("solve --engine treemap --iterations 3 --in " + world).exit_code, 2);
  EXPECT_EQ(RunCli("solve --engine treemap --init odometry --in " + world).exit_code, 2);
  EXPECT_EQ(RunCli("solve --engine sgd --window 2 --in " + world).exit_code, 2);
  EXPECT_EQ(RunCli("solve --engine sgd --rotate-checks 5 --in " + world).exit_code, 2);
  EXPECT_EQ(RunCli("solve --engine sgd --relinearize-max-drift 1 --in " + world).exit_code, 2);
  EXPECT_EQ(RunCli("solve --engine treemap --relinearize-max-drift -1 --in " + world).exit_code, 2);
  EXPECT_EQ(RunCli("solve --engine treemap --relinearize-max-drift 1 --in " + world).exit_code, 2);
  EXPECT_EQ(RunCli("solve --engine sgd --relinearize-rounds 2 --in " + world).exit_code, 2);
  EXPECT_EQ(RunCli("solve --engine treemap --relinearize-rounds 0 --in " + world).exit_code, 2);
  // A negative linearisation-error bound is a usage error that says which option.
  const Result negative = RunCli("solve --engine treemap --relinearize-error -1 --in " + world);
  EXPECT_EQ(negative.exit_code, 2);
  EXPECT_NE(negative.err.find("relinearize-error"), std::string::npos) << negative.err;
  // --storage float reaches the backend: the report echoes it and counts the factors in float.
  const std::string float_report = Temp("float_report.json");
  ASSERT_EQ(RunCli("solve --engine treemap --relinearize 2 --storage float --in " + world + " --report " +
                   float_report)
                .exit_code,
            0);
  const nlohmann::json f = nlohmann::json::parse(Slurp(float_report));
  EXPECT_EQ(f["options"]["storage"], "float");
  EXPECT_EQ(j["options"]["storage"], "double");
  const nlohmann::json& fb = f["summary"]["backend"];
  const nlohmann::json& db = j["summary"]["backend"];
  EXPECT_LT(fb["conditional_bytes"].get<double>(), 0.6 * db["conditional_bytes"].get<double>());
  EXPECT_EQ(fb["memory_bytes"],
            fb["leaf_bytes"].get<std::size_t>() + fb["conditional_bytes"].get<std::size_t>() +
                fb["marginal_bytes"].get<std::size_t>() + fb["bookkeeping_bytes"].get<std::size_t>());
  EXPECT_EQ(RunCli("solve --engine sgd --storage float --in " + world).exit_code, 2);
}

// --quality: the result and the input's estimate judged against the optimum of the same data. Treemap
// with relinearisation passes ends at that optimum (its excess chi2 is ~0), dead reckoning far above it.
TEST(Cli, QualityJudgesTheResultAndTheInputAgainstTheOptimum) {
  const std::string dir = Temp("quality_world"), report = Temp("quality_report.json");
  ASSERT_EQ(RunCli("generate small --poses 40 --landmarks 8 --seed 2 --out " + dir).exit_code, 0);
  const Result r = RunCli("solve --engine treemap --relinearize 5 --quality --in " + dir +
                          "/world.g2o --truth " + dir + "/truth.g2o --report " + report);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(Slurp(report)), &q = j["quality"];
  EXPECT_EQ(q["engine"]["dof"], 3 * (j["poses"].get<int>() - 1) + 2 * j["points"].get<int>());
  EXPECT_NEAR(q["engine"]["delta_chi2"].get<double>(), 0.0, 1e-6 * q["optimum"]["chi2_star"].get<double>());
  EXPECT_GT(q["input_estimate"]["delta_chi2"].get<double>(), 1.0);
  EXPECT_GT(q["input_estimate"]["rms_to_optimum_m"].get<double>(),
            q["engine"]["rms_to_optimum_m"].get<double>());
  EXPECT_TRUE(q["engine"]["rms_to_truth_m"].is_number());
  EXPECT_EQ(RunCli("solve --engine sgd --truth " + dir + "/truth.g2o --in " + dir + "/world.g2o").exit_code,
            2);
}

// The EKF through the command: a landmark world driven once (no loop closures) solves; a pose graph with
// loop closures, or an option it does not read, is a usage error.
TEST(Cli, EkfSolvesAnOdometryLandmarkWorldAndRejectsLoops) {
  const std::string dir = Temp("ekf_world"), report = Temp("ekf_report.json");
  ASSERT_EQ(RunCli("generate small --poses 60 --landmarks 0 --seed 4 --out " + dir).exit_code, 0);
  const std::string loops = dir + "/world.g2o";
  EXPECT_EQ(RunCli("solve --engine ekf --in " + loops).exit_code, 2);
  const std::string line = Temp("ekf_line.g2o");
  std::ofstream(line)
      << "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1.1 0 0\nVERTEX_SE2 2 2.05 0.1 0\nVERTEX_XY 3 1.5 1.2\n"
         "EDGE_SE2 0 1 1 0 0 100 0 0 100 0 100\nEDGE_SE2 1 2 1 0 0 100 0 0 100 0 100\n"
         "EDGE_SE2_XY 0 3 1.5 1 10 0 10\nEDGE_SE2_XY 1 3 0.5 1 10 0 10\n"
         "EDGE_SE2_XY 2 3 -0.5 1 10 0 10\n";
  const Result r = RunCli("solve --engine ekf --in " + line + " --report " + report);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(Slurp(report));
  EXPECT_EQ(j["engine"], "ekf");
  EXPECT_EQ(j["iterations"], 3);
  EXPECT_LT(j["final_chi2"].get<double>(), j["initial_chi2"].get<double>());
  EXPECT_EQ(RunCli("solve --engine ekf --window 2 --in " + line).exit_code, 2);
}

// Extreme magnitudes: chi2 not finite at the file's estimate is bad input at its record (exit 3); huge
// information on a satisfied edge solves.
TEST(Cli, ValuesWhoseChi2OverflowsAreBadInputAtTheirRecord) {
  const std::string measurement =
      WriteFile("m.g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1e300 0 0 1 0 0 1 0 1\n");
  const std::string coordinates =
      WriteFile("c.g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1e155 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n");
  for (const std::string& path : {measurement, coordinates}) {
    for (const char* engine : {"ceres", "sgd", "treemap"}) {
      const Result r = RunCli(std::string("solve --engine ") + engine + " --in " + path);
      EXPECT_EQ(r.exit_code, 3) << engine << " " << path;
      EXPECT_EQ(r.err.rfind("loopbench: error: " + path + ":3: chi2 at the file's estimate is not finite", 0),
                0u)
          << r.err;
    }
    EXPECT_EQ(RunCli("stats " + path).exit_code, 3);
  }
  const std::string information = WriteFile("i.g2o",
                                            "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nVERTEX_SE2 2 2 0 0\n"
                                            "EDGE_SE2 0 1 1 0 0 1e200 0 0 1e200 0 1e200\n"
                                            "EDGE_SE2 1 2 1 0 0 1 0 0 1 0 1\n");
  const std::string report = Temp("i_report.json");
  const Result r = RunCli("solve --engine ceres --in " + information + " --report " + report);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(Slurp(report))["final_chi2"].is_number());
}

// Skipped records: one warning line per tag with its count and first line; --quiet silences it, --strict
// makes it an error.
TEST(Cli, WarnsOnceAboutSkippedRecords) {
  const std::string path =
      WriteFile("unknown.g2o", std::string(kGood) + "FOO 1 2 3\nFOO 4\nPARAMS_SE2OFFSET 0 0 0 0\n");
  const std::string foo =
      "loopbench: warning: " + path +
      ": skipped 2 records with unknown tag 'FOO' (first at line 7); --strict makes this an "
      "error\n";
  const std::string params =
      "loopbench: warning: " + path +
      ": ignored 1 record with tag 'PARAMS_SE2OFFSET' (a g2o parameter block, not read by "
      "loopbench; first at line 9); --strict makes this an error\n";
  const Result stats = RunCli("stats " + path);
  EXPECT_EQ(stats.exit_code, 0);
  EXPECT_EQ(stats.err, foo + params);
  const Result one = RunCli("stats " + WriteFile("one.g2o", std::string(kGood) + "BAR 1\n"));
  EXPECT_NE(one.err.find(": skipped 1 record with unknown tag 'BAR' (first at line 7)"), std::string::npos)
      << one.err;
  for (const std::string& command : {"stats " + path, "solve --in " + path + " --report " + Temp("r.json"),
                                     "convert " + path + " " + Temp("out.graph") + " --to toro"}) {
    EXPECT_EQ(RunCli(command).err, foo + params) << command;
    const Result quiet = RunCli(command + " --quiet");
    EXPECT_EQ(quiet.exit_code, 0) << command;
    EXPECT_EQ(quiet.err, "") << command;
    const Result strict = RunCli(command + " --strict");
    EXPECT_EQ(strict.exit_code, 3) << command;
    EXPECT_EQ(strict.err, "loopbench: error: " + path + ":7: unknown tag 'FOO' (strict mode)\n") << command;
  }
  const std::string toro = WriteFile("equiv.graph",
                                     "VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEQUIV 0 1\n"
                                     "EDGE2 0 1 1 0 0 1 0 1 1 0 0\n");
  EXPECT_EQ(
      RunCli("stats " + toro).err,
      "loopbench: warning: " + toro +
          ": ignored 1 record with tag 'EQUIV' (TORO vertex merging, not read by loopbench; first at line "
          "3); --strict makes this an error\n");
}

}  // namespace
