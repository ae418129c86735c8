#include <gtest/gtest.h>

#include <fstream>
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

// --payload holds the poses with that case: home's Counterpoise torques (at the pose MuJoCo settles
// to) are torque's at home for that payload, not the first case's, and MuJoCo agrees with them.
TEST(VerifyCli, ThePosesAreHeldWithThePayloadAskedFor) {
  const std::string design = repoPath("designs/camera-positioner.json");
  const std::string prime = "body + 35 mm prime";  // the second case; the first is the zoom lens
  const CliRun r = run({"verify", design, "--poses", "0", "--payload", prime, "--json", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["payload"], prime);
  EXPECT_LE(j["max_relative_torque_difference"].get<double>(), 1e-3);
  const json& home = j["results"][0];
  ASSERT_EQ(home["label"], "home");
  const CliRun t = run({"torque", design, "--payload", prime, "--json"});
  const CliRun first = run({"torque", design, "--json"});
  ASSERT_EQ(t.code, 0) << t.err;
  ASSERT_EQ(first.code, 0) << first.err;
  const json jt = json::parse(t.out), jf = json::parse(first.out);
  for (int i = 0; i < 6; ++i) {
    const double v = home["counterpoise_torque_Nm"][static_cast<std::size_t>(i)].get<double>();
    const double want = jt["legs"][static_cast<std::size_t>(i)]["torque_Nm"].get<double>();
    // At the settled configuration, within a fraction of a degree of home: 0.1 % apart on the
    // camera rig, while the two payload cases differ by 4 % or more at every motor.
    EXPECT_NEAR(v, want, 3e-3 * std::abs(want)) << "leg " << i + 1;
    EXPECT_GT(std::abs(v - jf["legs"][static_cast<std::size_t>(i)]["torque_Nm"].get<double>()), 0.03 * std::abs(want)) << "leg " << i + 1;
  }
  EXPECT_EQ(run({"verify", design, "--poses", "0", "--payload", "no such case", "--quiet"}).code, 2);
}

// A motion that leaves the reachable set part-way exits 3 naming time, leg and reason, and the
// figures beside it are over the steps simulated: relative, with RMS <= peak and both non-zero.
TEST(VerifyCli, AMotionThatBecomesUnreachableNamesTheLegAndKeepsItsFiguresConsistent) {
  const std::string csv = ::testing::TempDir() + "/cp_verify_up.csv";
  std::ofstream(csv) << "t_s,x,y,z,roll,pitch,yaw\n0,0,0,0,0,0,0\n0.2,0,0,20,0,0,0\n0.4,0,0,60,0,0,0\n0.6,0,0,100,0,0,0\n";
  const CliRun r = run({"verify", repoPath("designs/seed-6rss.json"), "--trajectory", csv, "--json", "--quiet"});
  EXPECT_EQ(r.code, 3) << r.err;
  const json j = json::parse(r.out);
  EXPECT_FALSE(j["pass"].get<bool>());
  const std::string e = j["error"];
  EXPECT_EQ(e.rfind("motion unreachable at t = ", 0), 0u) << e;
  EXPECT_NE(e.find(" s: leg "), std::string::npos) << e;
  // On stderr as `dynamics` words it: after the file's name, no "error:" prefix.
  EXPECT_EQ(r.err.find("error:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("seed-6rss.json: motion unreachable at t = "), std::string::npos) << r.err;
  EXPECT_GT(j["steps"].get<long>(), 100);
  const double rms = j["rms_relative_torque_difference"], peak = j["peak_relative_torque_difference"];
  EXPECT_GT(rms, 0.0);
  EXPECT_LE(rms, peak);
  EXPECT_LT(peak, 0.1);  // relative to the torque scale, as when the motion completes
  EXPECT_NE(r.err.find(e), std::string::npos) << r.err;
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
