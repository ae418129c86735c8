// The reported worst case against an independent dense search, for every strategy `compare`
// runs on each shipped design, at default settings. For each strategy, `optimise --out` writes a
// design: the buildable one, with catalogue springs, when there is one (its worst case is then
// the one checked). A million uniform draws in the workspace box, plus a derivative-free local maximisation
// from the best of them, then search that design (tests/support/dense_search.hpp: its own RNG
// and its own maximiser, nothing of the optimiser's). The reported `worst_case` must be at least
// 99.5 % of what that search finds. The maxima are confirmed through `counterpoise torque` on the
// emitted design. Also: compare reports what optimise reports, and no strategy is worse than
// any of its subsets.
#include <gtest/gtest.h>

#include <cstdio>
#include <deque>
#include <map>
#include <nlohmann/json.hpp>

#include "cli_run.hpp"
#include "counterpoise/design/parse.hpp"
#include "counterpoise/report/compare.hpp"
#include "counterpoise/report/report.hpp"
#include "dense_search.hpp"
#include "test_support.hpp"

namespace counterpoise {
namespace {

using nlohmann::json;
using test::repoPath;
using test::run;

// The motor torque `torque --json` reports for one leg at a pose of a design.
double torqueCliAt(const std::string& design, const std::string& pose, const std::string& payload, int leg) {
  const test::CliRun r = run({"torque", design, "--pose", pose, "--payload", payload, "--json"});
  EXPECT_EQ(r.code, 0) << r.err;
  if (r.code != 0) return 0;
  return json::parse(r.out)["legs"][static_cast<std::size_t>(leg)]["torque_Nm"].get<double>();
}

// Whether strategy a's elements are a proper subset of b's.
bool properSubset(const Strategy& a, const Strategy& b) {
  for (int k = 0; k < kElementKinds; ++k)
    if (a.has(static_cast<ElementKind>(k)) && !b.has(static_cast<ElementKind>(k))) return false;
  return a.count() < b.count();
}

class WorstCaseAgainstDenseSearch : public ::testing::TestWithParam<const char*> {};

TEST_P(WorstCaseAgainstDenseSearch, EveryStrategyReportsAtLeastWhatTheDenseSearchFinds) {
  const std::string path = repoPath(std::string("designs/") + GetParam() + ".json");
  const DesignSpec spec = loadDesignFile(path);
  const Platform platform = buildPlatform(spec);
  const std::vector<Strategy> strategies = strategiesAllowed(spec);

  const test::CliRun cmp = run({"compare", path, "--json", "--quiet"});
  ASSERT_EQ(cmp.code, 0) << cmp.err;
  std::map<std::string, double> compared;
  const json cmp_json = json::parse(cmp.out);
  std::map<std::string, double> compared_buildable;
  for (const json& s : cmp_json["strategies"]) {
    compared[s["strategy"].get<std::string>()] = s["peak_torque_Nm"]["worst_case"].get<double>();
    if (s["buildable"].is_object() && s["buildable"]["evaluated"].get<bool>())
      compared_buildable[s["strategy"].get<std::string>()] = s["buildable"]["peak_torque_Nm"]["worst_case"].get<double>();
  }

  struct Run {
    Strategy strategy;
    std::string file;
    double worst_case_Nm = 0;
    json worst_pose;
    DesignSpec emitted;
    InstalledCompensation installed;
    bool compensated = false;
  };
  std::deque<Run> runs;
  std::deque<CompensationModel> models;
  std::vector<test::DenseTarget> targets;
  for (const Strategy& s : strategies) {
    Run r;
    r.strategy = s;
    r.file = ::testing::TempDir() + "/dense_" + GetParam() + "_" + s.name() + ".json";
    const test::CliRun o = run({"optimise", path, "--strategy", s.name(), "--out", r.file, "--json", "--quiet"});
    ASSERT_EQ(o.code, 0) << s.name() << ": " << o.err;
    const json j = json::parse(o.out);
    ASSERT_TRUE(j["usable"].get<bool>()) << s.name();
    // The written design is the buildable one when there is one (catalogue springs): its own worst
    // case is checked, so the buildable figure faces the dense search too.
    const bool buildable = j.contains("design_written") && j["design_written"] == "buildable";
    const json& written = buildable ? j["buildable"] : j;
    r.worst_case_Nm = written["peak_torque_Nm"]["worst_case"].get<double>();
    r.worst_pose = written["worst_pose"];
    ASSERT_TRUE(compared.count(s.name())) << s.name();
    const double ideal = j["peak_torque_Nm"]["worst_case"].get<double>();
    EXPECT_NEAR(compared[s.name()], ideal, 1e-9 * ideal) << s.name() << ": compare and optimise disagree";
    if (buildable) {
      ASSERT_TRUE(compared_buildable.count(s.name())) << s.name();
      EXPECT_NEAR(compared_buildable[s.name()], r.worst_case_Nm, 1e-9 * r.worst_case_Nm) << s.name() << ": compare and optimise disagree (buildable)";
    }
    r.emitted = loadDesignFile(r.file);
    r.compensated = installedCompensation(platform, r.emitted, r.installed);
    runs.push_back(std::move(r));
  }
  for (Run& r : runs) {
    test::DenseTarget t;
    if (r.compensated) {
      models.emplace_back(platform, r.emitted, r.installed.strategy);
      t.model = &models.back();
      t.params = &r.installed.params;
    }
    targets.push_back(t);
  }

  test::DenseSearchOptions o;
  o.draws = 1000000;
  o.seed = 20261216;
  test::DenseSearchStats stats;
  const std::vector<test::DenseWorstCase> dense = denseWorstCases(platform, *spec.workspace, targets, o, &stats);
  std::printf("%s: %ld draws, %ld reachable, %ld local evaluations\n", GetParam(), stats.draws, stats.reachable, stats.local_evaluations);
  std::printf("  %-24s %14s %14s %14s %8s\n", "strategy", "reported [N m]", "dense [N m]", "draws [N m]", "ratio");
  ASSERT_GT(stats.reachable, 100000);
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const Run& r = runs[k];
    const test::DenseWorstCase& d = dense[k];
    const double ratio = r.worst_case_Nm / d.peak_Nm;
    std::printf("  %-24s %14.9g %14.9g %14.9g %8.5f\n", r.strategy.name().c_str(), r.worst_case_Nm, d.peak_Nm, d.sampled_Nm, ratio);
    if (ratio < 1)
      std::printf("    the dense search's maximum: leg %d, payload \"%s\", --pose %s\n", d.leg + 1,
                  platform.loads[static_cast<std::size_t>(d.load)].name.c_str(), poseOffsetString(platform, d.pose).c_str());
    EXPECT_GE(d.peak_Nm, d.sampled_Nm);
    EXPECT_GE(ratio, 0.995) << r.strategy.name() << " reads low: the dense search found " << d.peak_Nm;
    // The dense maximum, through `torque` on the emitted design.
    const std::string load = platform.loads[static_cast<std::size_t>(d.load)].name;
    EXPECT_NEAR(torqueCliAt(r.file, poseOffsetString(platform, d.pose), load, d.leg), d.motor_torque_Nm, 1e-9 * d.peak_Nm) << r.strategy.name();
    // The reported worst case is attained: `torque` at the reported pose gives it.
    EXPECT_NEAR(std::abs(torqueCliAt(r.file, r.worst_pose["pose"].get<std::string>(), r.worst_pose["payload"].get<std::string>(),
                                     r.worst_pose["leg"].get<int>() - 1)),
                r.worst_case_Nm, 1e-9 * r.worst_case_Nm)
        << r.strategy.name();
  }
  // No strategy is worse than any of its subsets (ties within 1e-6).
  for (const Run& a : runs)
    for (const Run& b : runs)
      if (properSubset(a.strategy, b.strategy)) {
        EXPECT_LE(b.worst_case_Nm, a.worst_case_Nm * (1 + 1e-6)) << b.strategy.name() << " is worse than its subset " << a.strategy.name();
      }
}

INSTANTIATE_TEST_SUITE_P(ShippedDesigns, WorstCaseAgainstDenseSearch, ::testing::Values("seed-6rss", "motion-sim-rotary", "camera-positioner"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

}  // namespace
}  // namespace counterpoise
