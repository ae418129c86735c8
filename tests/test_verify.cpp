#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "counterpoise/cli/cli.hpp"
#include "counterpoise/verify/verify.hpp"
#include "cli_run.hpp"
#include "test_support.hpp"

namespace counterpoise {
namespace {

using nlohmann::json;
using test::repoPath;

using test::CliRun;
using test::run;

TEST(Mjcf, ExportedModelLoadsInMuJoCo) {
  const Platform m = test::loadPlatform("designs/seed-6rss.json");
  PoseData d;
  ASSERT_TRUE(inverseKinematics(m, m.home, d).ok());
  const std::string xml = exportMjcf(m, m.home, d, CompensationInUse{}, MjcfOptions{});
  EXPECT_EQ(checkMjcfLoads(xml), "");
  for (const char* name : {"crank1", "rod6", "platform", "servo3", "torque4", "platform_joint2"}) EXPECT_NE(xml.find(name), std::string::npos) << name;
}

TEST(Mjcf, ABrokenExportIsReportedNotCrashedOn) {
  const Platform m = test::loadPlatform("designs/seed-6rss.json");
  PoseData d;
  ASSERT_TRUE(inverseKinematics(m, m.home, d).ok());
  std::string xml = exportMjcf(m, m.home, d, CompensationInUse{}, MjcfOptions{});
  // Remove the platform body: the rods' equality constraints now name a body that is missing.
  const auto a = xml.find("<body name=\"platform\""), b = xml.find("</body>", a);
  ASSERT_NE(a, std::string::npos);
  xml.erase(a, b + 7 - a);
  const std::string problem = checkMjcfLoads(xml);
  EXPECT_FALSE(problem.empty());
  EXPECT_NE(problem.find("platform"), std::string::npos) << problem;
  EXPECT_FALSE(checkMjcfLoads("<mujoco><worldbody><body></mujoco>").empty());
}

TEST(VerifyCli, UncompensatedSeedAgreesWithMuJoCoAtTwentyPosesAndMore) {
  const CliRun r = run({"verify", repoPath("designs/seed-6rss.json"), "--poses", "20", "--json", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const json j = json::parse(r.out);
  EXPECT_TRUE(j["pass"].get<bool>());
  EXPECT_GE(j["poses"].get<int>(), 20);
  EXPECT_LE(j["max_relative_torque_difference"].get<double>(), 1e-3);
  EXPECT_GT(j["max_relative_torque_difference"].get<double>(), 0.0);  // a real comparison, not a copy
  for (const auto& p : j["results"]) EXPECT_TRUE(p["error"].get<std::string>().empty()) << p["label"];
}

TEST(VerifyCli, OptimisedDesignsOfEveryStrategyPassToo) {
  for (const char* strategy : {"torsion", "extension", "counterweight", "central", "pulley"}) {
    const std::string out = ::testing::TempDir() + "/cp_verify_" + std::string(strategy) + ".json";
    ASSERT_EQ(run({"optimise", repoPath("designs/seed-6rss.json"), "--strategy", strategy, "--samples", "2000", "--out", out, "--quiet"}).code, 0);
    const CliRun r = run({"verify", out, "--poses", "4", "--json", "--quiet"});
    ASSERT_EQ(r.code, 0) << strategy << "\n" << r.out << r.err;
    const json j = json::parse(r.out);
    EXPECT_EQ(j["compensation"], strategy);
    EXPECT_LE(j["max_relative_torque_difference"].get<double>(), 1e-3) << strategy;
  }
}

TEST(VerifyCli, AModelWithDoubledCrankMassIsCaught) {
  const CliRun r = run({"verify", repoPath("designs/seed-6rss.json"), "--poses", "3", "--crank-mass-factor", "2", "--json", "--quiet"});
  EXPECT_EQ(r.code, 5);
  const json j = json::parse(r.out);
  EXPECT_FALSE(j["pass"].get<bool>());
  EXPECT_GT(j["max_relative_torque_difference"].get<double>(), 1e-2);
}

TEST(VerifyCli, ExportWritesALoadableFile) {
  const std::string out = ::testing::TempDir() + "/cp_export.xml";
  const CliRun r = run({"export-mjcf", repoPath("designs/seed-6rss.json"), "--pose", "5,-3,2,4,2,-6", "--out", out});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(checkMjcfLoads(readTextFile(out)), "");
  EXPECT_EQ(run({"export-mjcf", repoPath("designs/seed-6rss.json"), "--pose", "0,0,90,0,0,0", "--out", out}).code, 3);
}

}  // namespace
}  // namespace counterpoise
