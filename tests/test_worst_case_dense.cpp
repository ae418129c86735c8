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

#include <algorithm>
#include <array>
#include <cstdio>
#include <deque>
#include <fstream>
#include <map>
#include <set>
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

// A bought part's force law scaled by f in a written design's installed compensation (crank
// elements are written as one object per parameter set; a gas spring's preload and rate alike).
void scaleInstalledPart(json& ins, const std::string& element, double f) {
  if (element == "torsion_spring")
    for (json& set : ins["torsion_spring"]) set["stiffness_Nm_per_rad"] = set["stiffness_Nm_per_rad"].get<double>() * f;
  if (element == "extension_spring")
    for (json& set : ins["extension_spring"]) set["stiffness_N_per_m"] = set["stiffness_N_per_m"].get<double>() * f;
  if (element == "central_spring")
    for (const char* key : {"preload_N", "stiffness_N_per_m"}) ins["central_spring"][key] = ins["central_spring"][key].get<double>() * f;
}

// compare's duty-cycle sizing of one strategy against `dynamics` on its written design, run at the
// nominal figures and with each corner of the parts' stated tolerances written into the file, for
// every payload case: the cycle's peak at the crank and the most loaded motor's RMS must be the
// highest of those runs (no rotor inertia to add: the hobby servos publish none).
void expectDutyCycleOverTheCorners(const json& s, const std::string& written_file, const Platform& platform, const MotorsSpec& ms) {
  const json& dc = s["sizing"]["duty_cycle"];
  if (!dc["evaluated"].get<bool>() || dc["tolerance_corners_traced"].get<int>() == 0) return;
  ASSERT_EQ(dc["reflected_rotor_inertia_kgm2"].get<double>(), 0.0) << s["strategy"] << ": a rotor's J alpha is not in `dynamics`";
  EXPECT_FALSE(dc["rotor_inertia_published"].get<bool>()) << s["strategy"];
  std::vector<std::pair<std::string, double>> axes;  // element, tolerance (percent)
  for (const json& part : s["buildable"]["parts"])
    if (part["rate_tolerance_percent"].is_number() && part["rate_tolerance_percent"].get<double>() > 0)
      axes.push_back({part["element"].get<std::string>(), part["rate_tolerance_percent"].get<double>()});
  ASSERT_EQ(dc["tolerance_corners_traced"].get<int>(), 1 << axes.size()) << s["strategy"];
  const json base = json::parse(readTextFile(written_file));
  double peak = 0, rms = 0, nominal_rms = 0;
  for (int m = -1; m < (1 << axes.size()); ++m) {  // -1: the nominal figures
    json e = base;
    for (std::size_t q = 0; q < axes.size() && m >= 0; ++q)
      scaleInstalledPart(e["compensation"]["installed"], axes[q].first, 1 + ((m >> q) & 1 ? 1.0 : -1.0) * axes[q].second / 100);
    const std::string file = written_file + ".cycle" + std::to_string(m + 1) + ".json";
    std::ofstream(file) << e.dump(2);
    for (const LoadCase& load : platform.loads) {
      const test::CliRun d = run({"dynamics", file, "--payload", load.name, "--json", "--quiet"});
      ASSERT_EQ(d.code, 0) << d.err;
      const json out = json::parse(d.out);
      for (const json& motor : out["motors"]) {
        peak = std::max(peak, motor["peak_torque_Nm"].get<double>());
        rms = std::max(rms, motor["rms_torque_Nm"].get<double>());
        if (m < 0) nominal_rms = std::max(nominal_rms, motor["rms_torque_Nm"].get<double>());
      }
    }
  }
  const double scale = ms.safety_factor / (ms.gear_ratio * ms.gear_efficiency);
  EXPECT_NEAR(dc["cycle_peak_torque_Nm"].get<double>(), peak, 1e-9 * peak) << s["strategy"];
  EXPECT_NEAR(dc["required_motor_rms_Nm"].get<double>(), scale * rms, 1e-9 * scale * rms) << s["strategy"];
  EXPECT_GT(rms, nominal_rms * (1 + 1e-6)) << s["strategy"] << ": the corners do not move the RMS, so this checks nothing";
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
    if (s["buildable"].is_object() && s["buildable"]["evaluated"].get<bool>()) {
      compared_buildable[s["strategy"].get<std::string>()] = s["buildable"]["peak_torque_Nm"]["worst_case"].get<double>();
      // Along the duty cycle the bought parts are traced at every corner of their stated rate
      // (gas spring: force) tolerances, 2^n for n such parts (a friction band needs none there).
      if (s.contains("sizing") && s["sizing"]["duty_cycle"]["evaluated"].get<bool>()) {
        int stated = 0;
        for (const json& p : s["buildable"]["parts"]) stated += p["rate_tolerance_percent"].is_number() && p["rate_tolerance_percent"].get<double>() > 0;
        EXPECT_EQ(s["sizing"]["duty_cycle"]["tolerance_corners_traced"].get<int>(), stated ? 1 << stated : 0) << s["strategy"];
      }
    }
  }

  struct Run {
    Strategy strategy;
    std::string file;
    double worst_case_Nm = 0;
    double dense_reference_Nm = 0;  // what the emitted design's own worst case is reported as
    std::string pose_file;          // the design the reported worst pose is checked on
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
    r.dense_reference_Nm = r.worst_case_Nm;
    r.pose_file = r.file;
    if (buildable && written["tolerance_optimised"].get<bool>()) {
      // Optimised over its parts' tolerance corners: the reported worst case is at the corner the
      // worst pose names, and the emitted design has the nominal figures, whose own worst case is
      // nominal_worst_case_Nm. The worst pose is checked on the emitted design with the corner's
      // figures written into it.
      r.dense_reference_Nm = written["nominal_worst_case_Nm"].get<double>();
      // A null corner: the worst case is at the nominal figures (a friction band's extending end).
      const json& at = r.worst_pose["tolerance_corner"];
      const std::string label = at.is_null() ? std::string() : at.get<std::string>();
      const json* corner = nullptr;
      for (const json& k : written["tolerance_corners"])
        if (k["label"] == label) corner = &k;
      EXPECT_TRUE(corner || at.is_null()) << s.name() << ": no corner " << label;
      if (corner) {
        json e = json::parse(readTextFile(r.file));
        json& ins = e["compensation"]["installed"];
        std::size_t q = 0;
        for (const json& part : written["parts"]) {
          if (part["rate_tolerance_percent"].is_null()) continue;
          scaleInstalledPart(ins, part["element"].get<std::string>(), (*corner)["factors"][q++].get<double>());
        }
        if ((*corner)["friction_N"].get<double>() > 0)
          ins["central_spring"]["preload_N"] = ins["central_spring"]["preload_N"].get<double>() + (*corner)["friction_N"].get<double>();
        r.pose_file = ::testing::TempDir() + "/dense_" + GetParam() + "_" + s.name() + "_corner.json";
        std::ofstream(r.pose_file) << e.dump(2);
      }
    }
    if (buildable && spec.motors)
      for (const json& cs : cmp_json["strategies"])
        if (cs["strategy"] == s.name()) expectDutyCycleOverTheCorners(cs, r.file, platform, *spec.motors);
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
  o.starts_per_target = 8;
  test::DenseSearchStats stats;
  const std::vector<test::DenseWorstCase> dense = denseWorstCases(platform, *spec.workspace, targets, o, &stats);
  std::printf("%s: %ld draws, %ld reachable, %ld local evaluations\n", GetParam(), stats.draws, stats.reachable, stats.local_evaluations);
  std::printf("  %-24s %14s %14s %14s %8s\n", "strategy", "reported [N m]", "dense [N m]", "draws [N m]", "ratio");
  ASSERT_GT(stats.reachable, 100000);
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const Run& r = runs[k];
    const test::DenseWorstCase& d = dense[k];
    const double ratio = r.dense_reference_Nm / d.peak_Nm;
    std::printf("  %-24s %14.9g %14.9g %14.9g %8.5f\n", r.strategy.name().c_str(), r.dense_reference_Nm, d.peak_Nm, d.sampled_Nm, ratio);
    if (ratio < 1)
      std::printf("    the dense search's maximum: leg %d, payload \"%s\", --pose %s\n", d.leg + 1,
                  platform.loads[static_cast<std::size_t>(d.load)].name.c_str(), poseOffsetString(platform, d.pose).c_str());
    EXPECT_GE(d.peak_Nm, d.sampled_Nm);
    // With 8 local starts per motor and sign the dense search meets the same maxima: the reported
    // worst case is never below it (the two local methods agree to about 2e-9 where they meet).
    EXPECT_GE(ratio, 1 - 1e-6) << r.strategy.name() << " reads low: the dense search found " << d.peak_Nm;
    // The dense maximum, through `torque` on the emitted design.
    const std::string load = platform.loads[static_cast<std::size_t>(d.load)].name;
    EXPECT_NEAR(torqueCliAt(r.file, poseOffsetString(platform, d.pose), load, d.leg), d.motor_torque_Nm, 1e-9 * d.peak_Nm) << r.strategy.name();
    // The reported worst case is attained: `torque` at the reported pose gives it.
    EXPECT_NEAR(std::abs(torqueCliAt(r.pose_file, r.worst_pose["pose"].get<std::string>(), r.worst_pose["payload"].get<std::string>(),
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

// The seed with a one-part test catalogue of gas springs (`part`, the entry as JSON) and its
// central strategy optimised on 2000 samples, written to TempDir/cp_<tag>_out.json: the design as
// edited (the catalogue attached), the written file and the `optimise --json` run.
struct GasPartRun {
  json design;
  std::string design_file, out;
  test::CliRun run;
};
GasPartRun optimiseCentralWithGasPart(const std::string& tag, const std::string& part) {
  const std::string dir = ::testing::TempDir();
  const std::string parts = dir + "/cp_" + tag + "_gas.json";
  std::ofstream(parts) << R"({"format": "counterpoise-parts/1", "kind": "gas_spring", "parts": [)" << part << "]}";
  GasPartRun g;
  g.design = json::parse(readTextFile(repoPath("designs/seed-6rss.json")));
  g.design["compensation"]["catalogue"] = {{"gas_spring", parts}};
  g.design_file = dir + "/cp_" + tag + "_design.json";
  g.out = dir + "/cp_" + tag + "_out.json";
  std::ofstream(g.design_file) << g.design.dump(2);
  g.run = run({"optimise", g.design_file, "--strategy", "central", "--samples", "2000", "--out", g.out, "--json", "--quiet"});
  return g;
}

// A gas spring's friction band (docs/report.md section 4.4, step 5): compressed, it pushes harder
// by F_R at every length. The compressing corner's worst case must be that of the written design
// with its push raised by F_R, as an independent dense search finds it.
TEST(FrictionBand, TheCompressingCornerIsTheDesignWithItsPushRaisedByTheFriction) {
  const double f_r = 0.4;  // N, 20 % of the part's F1: enough to move the worst case
  const std::string dir = ::testing::TempDir();
  const GasPartRun g = optimiseCentralWithGasPart("friction", R"({"id": "test-gas-2N", "manufacturer": "test", "part_number": "T-2N",
    "extended_length_mm": 240, "stroke_mm": 90, "force_F1_N": 2.0, "progression": 1.1, "friction_force_N": 0.4, "source": "test fixture"})");
  ASSERT_EQ(g.run.code, 0) << g.run.err;
  json d = g.design;
  const std::string& design = g.design_file;
  const std::string& out = g.out;
  const json b = json::parse(g.run.out)["buildable"];
  ASSERT_TRUE(b["evaluated"].get<bool>()) << b["note"];
  ASSERT_EQ(b["parts"].size(), 1u);
  EXPECT_EQ(b["parts"][0]["friction_force_N"], f_r);
  EXPECT_EQ(b["parts"][0]["friction_source"], "catalogue");
  ASSERT_EQ(b["tolerance_corners"].size(), 1u);  // no force tolerance: the compressing end alone
  const json& corner = b["tolerance_corners"][0];
  EXPECT_EQ(corner["friction_N"], f_r);
  EXPECT_TRUE(corner["factors"].empty());
  EXPECT_TRUE(corner["usable"].get<bool>()) << corner["status"];
  EXPECT_NE(corner["label"].get<std::string>().find("compressing"), std::string::npos) << corner["label"];
  // The buildable worst case (over both ends of the band when the mounting was optimised over
  // them), and the same design's at the nominal push, extending.
  const double buildable = b["peak_torque_Nm"]["worst_case"], compressing = corner["worst_case_Nm"];
  const double nominal = b["nominal_worst_case_Nm"];
  // The worst pose names a listed corner, or none when the worst case is at the extending end.
  const json& at = b["worst_pose"]["tolerance_corner"];
  EXPECT_TRUE(at.is_null() || at == corner["label"]) << at;
  EXPECT_EQ(b["tolerance_worst_case_Nm"].get<double>(), std::max({buildable, compressing, nominal}));

  // The written design with its push raised by F_R at every length: its preload (given at home) + F_R.
  json w = json::parse(readTextFile(out));
  w["compensation"]["installed"]["central_spring"]["preload_N"] = w["compensation"]["installed"]["central_spring"]["preload_N"].get<double>() + f_r;
  const std::string raised = dir + "/cp_friction_raised.json";
  std::ofstream(raised) << w.dump(2);
  const DesignSpec spec = loadDesignFile(raised), spec0 = loadDesignFile(out);
  const Platform platform = buildPlatform(spec);
  InstalledCompensation ins, ins0;
  ASSERT_TRUE(installedCompensation(platform, spec, ins));
  ASSERT_TRUE(installedCompensation(platform, spec0, ins0));
  const CompensationModel model(platform, spec, ins.strategy), model0(platform, spec0, ins0.strategy);
  test::DenseSearchOptions o;
  o.draws = 300000;
  o.seed = 20261221;
  o.starts_per_target = 8;
  const std::vector<test::DenseWorstCase> dense =
      denseWorstCases(platform, *spec.workspace, {test::DenseTarget{&model, &ins.params}, test::DenseTarget{&model0, &ins0.params}}, o);
  std::printf("friction band: nominal %.9g (dense %.9g), compressing %.9g (dense %.9g)\n", nominal, dense[1].peak_Nm, compressing, dense[0].peak_Nm);
  // The friction moves the worst case (else this test checks nothing), and each figure is at
  // least what the dense search finds, and no more than it by the search's own resolution.
  EXPECT_GT(std::abs(dense[0].peak_Nm - dense[1].peak_Nm), 0.01 * dense[1].peak_Nm);
  EXPECT_GE(compressing, (1 - 1e-6) * dense[0].peak_Nm);  // never below
  EXPECT_LE(compressing, 1.005 * dense[0].peak_Nm);
  EXPECT_GE(nominal, (1 - 1e-6) * dense[1].peak_Nm);
  // The dense maximum, through `torque` on the raised design.
  EXPECT_NEAR(torqueCliAt(raised, poseOffsetString(platform, dense[0].pose), platform.loads[static_cast<std::size_t>(dense[0].load)].name, dense[0].leg),
              dense[0].motor_torque_Nm, 1e-9 * dense[0].peak_Nm);

  // The bill of materials: the push in use reaches F + F_R (compressing) at the top. The mounting
  // is optimised over the band (docs/optimise.md section 5.9), so the design differs from the one
  // with the design's friction set to 0; both push within about 0.1 N over the workspace, so the
  // band with friction spans F_R plus that, and the one without spans less than F_R.
  auto centralBomRange = [&](const json& design_json, const std::string& tag) -> std::array<double, 2> {
    const std::string file = dir + "/cp_friction_" + tag + ".json", rep = dir + "/cp_friction_report_" + tag;
    std::ofstream(file) << design_json.dump(2);
    const test::CliRun rr = run({"report", file, "--samples", "500", "--search", "none", "--out", rep, "--quiet"});
    EXPECT_EQ(rr.code, 0) << rr.err;
    std::ifstream bom(rep + "/bom.csv");
    std::string line;
    while (std::getline(bom, line)) {
      if (line.rfind("central_spring,test-gas-2N,", 0) != 0) continue;
      EXPECT_EQ(line.find("friction") != std::string::npos, tag == "catalogue") << line;
      const std::vector<std::string> f = test::csvFields(line);  // quoted fields may hold commas
      EXPECT_EQ(f.size(), 11u) << line;
      return {std::stod(f.at(5)), std::stod(f.at(6))};  // range_min, range_max
    }
    ADD_FAILURE() << tag << ": the recommendation has no central gas spring from the test catalogue";
    return {0, 0};
  };
  json d1 = d;  // the central spring alone, so that both reports recommend it
  for (const char* k : {"torsion_spring", "extension_spring", "counterweight", "pulley"}) d1["compensation"].erase(k);
  const std::array<double, 2> with_friction = centralBomRange(d1, "catalogue");
  json d0 = d1;
  d0["compensation"]["tolerances"] = {{"central_spring_friction_N", 0.0}};
  const std::array<double, 2> without = centralBomRange(d0, "none");
  const double own = without[1] - without[0];  // the push's own variation, no friction
  EXPECT_LT(own, 0.5 * f_r);
  EXPECT_GE(with_friction[1] - with_friction[0], f_r);
  EXPECT_LT(with_friction[1] - with_friction[0] - f_r, 0.5 * f_r);

  // The design's own friction takes the place of the catalogue's; a negative one exits 2.
  d["compensation"]["tolerances"] = {{"central_spring_friction_N", 0.3}};
  std::ofstream(design) << d.dump(2);
  const test::CliRun r2 = run({"optimise", design, "--strategy", "central", "--samples", "500", "--search", "none", "--json", "--quiet"});
  ASSERT_EQ(r2.code, 0) << r2.err;
  const json b2 = json::parse(r2.out)["buildable"];
  ASSERT_TRUE(b2["evaluated"].get<bool>()) << b2["note"];
  EXPECT_EQ(b2["parts"][0]["friction_force_N"], 0.3);
  EXPECT_EQ(b2["parts"][0]["friction_source"], "design");
  ASSERT_EQ(b2["tolerance_corners"].size(), 1u);
  EXPECT_EQ(b2["tolerance_corners"][0]["friction_N"], 0.3);
  // With a force tolerance too, both axes: the force law scaled first, then + F_R; four corners.
  d["compensation"]["tolerances"] = {{"central_spring_friction_N", 0.3}, {"central_spring_force_percent", 5}};
  std::ofstream(design) << d.dump(2);
  const test::CliRun r4 = run({"optimise", design, "--strategy", "central", "--samples", "500", "--search", "none", "--json", "--quiet"});
  ASSERT_EQ(r4.code, 0) << r4.err;
  const json b4 = json::parse(r4.out)["buildable"];
  ASSERT_EQ(b4["tolerance_corners"].size(), 4u);
  const double factor[4] = {0.95, 1.05, 0.95, 1.05}, friction[4] = {0, 0, 0.3, 0.3};
  double highest = b4["peak_torque_Nm"]["worst_case"];
  for (std::size_t k = 0; k < 4; ++k) {
    const json& c = b4["tolerance_corners"][k];
    ASSERT_EQ(c["factors"].size(), 1u);
    EXPECT_NEAR(c["factors"][0].get<double>(), factor[k], 1e-15);
    EXPECT_EQ(c["friction_N"].get<double>(), friction[k]);
    EXPECT_NE(c["label"].get<std::string>().find(friction[k] > 0 ? "compressing" : "extending"), std::string::npos) << c["label"];
    highest = std::max(highest, c["worst_case_Nm"].get<double>());
  }
  EXPECT_EQ(b4["tolerance_worst_case_Nm"].get<double>(), highest);
  d["compensation"]["tolerances"] = {{"central_spring_friction_N", -1}};
  std::ofstream(design) << d.dump(2);
  const test::CliRun r3 = run({"optimise", design, "--strategy", "central", "--quiet"});
  EXPECT_EQ(r3.code, 2);
  EXPECT_NE(r3.err.find("/compensation/tolerances/central_spring_friction_N"), std::string::npos) << r3.err;
}

// Two tolerance axes at once (docs/optimise.md section 5.9): a gas spring with a force tolerance
// and a friction band has four corners, the force law at 1 -/+ t, extending or compressing. Each
// corner's worst case must be that of the written design with its force law scaled (preload and
// rate, both given at home) and, compressing, raised by F_R, as an independent dense search of
// that design finds it (8 local starts per motor and sign: with 2 it reads up to 0.7 % low on the
// +10 % extending corner); the buildable worst case is the highest of them.
TEST(FrictionBand, AForceToleranceAndAFrictionBandGiveFourCornersEachItsOwnDesign) {
  const double f_r = 0.3, tol = 10;  // N, percent
  const std::string dir = ::testing::TempDir();
  const GasPartRun g = optimiseCentralWithGasPart("two_axes", R"({"id": "test-gas-2N-tol", "manufacturer": "test", "part_number": "T-2N-10",
    "extended_length_mm": 240, "stroke_mm": 90, "force_F1_N": 2.0, "progression": 1.1, "friction_force_N": 0.3,
    "force_tolerance_percent": 10, "source": "test fixture"})");
  ASSERT_EQ(g.run.code, 0) << g.run.err;
  const std::string& out = g.out;
  const json b = json::parse(g.run.out)["buildable"];
  ASSERT_TRUE(b["evaluated"].get<bool>()) << b["note"];
  ASSERT_EQ(b["parts"].size(), 1u);
  EXPECT_EQ(b["parts"][0]["rate_tolerance_percent"], tol);  // a gas spring's force tolerance
  ASSERT_EQ(b["tolerance_corners"].size(), 4u);
  const json w0 = json::parse(readTextFile(out));
  const json& ins = w0["compensation"]["installed"]["central_spring"];
  std::vector<test::DenseTarget> targets;
  std::deque<DesignSpec> specs;
  std::deque<Platform> platforms;
  std::deque<InstalledCompensation> installed;
  std::deque<CompensationModel> models;
  std::vector<double> reported;
  std::set<std::pair<double, double>> seen;
  for (const json& k : b["tolerance_corners"]) {
    ASSERT_TRUE(k["usable"].get<bool>()) << k["label"] << ": " << k["status"];
    ASSERT_EQ(k["factors"].size(), 1u);
    const double f = k["factors"][0], fr = k["friction_N"];
    EXPECT_NEAR(std::abs(f - 1), tol / 100, 1e-15) << k["label"];
    EXPECT_TRUE(fr == 0.0 || fr == f_r) << k["label"];
    seen.insert({f, fr});
    json w = w0;
    json& c = w["compensation"]["installed"]["central_spring"];
    c["preload_N"] = ins["preload_N"].get<double>() * f + fr;
    c["stiffness_N_per_m"] = ins["stiffness_N_per_m"].get<double>() * f;
    const std::string file = dir + "/cp_two_axes_corner" + std::to_string(seen.size()) + ".json";
    std::ofstream(file) << w.dump(2);
    specs.push_back(loadDesignFile(file));
    platforms.push_back(buildPlatform(specs.back()));
    installed.emplace_back();
    ASSERT_TRUE(installedCompensation(platforms.back(), specs.back(), installed.back()));
    models.emplace_back(platforms.back(), specs.back(), installed.back().strategy);
    targets.push_back(test::DenseTarget{&models.back(), &installed.back().params});
    reported.push_back(k["worst_case_Nm"].get<double>());
  }
  EXPECT_EQ(seen.size(), 4u);  // every combination of the two axes, once
  test::DenseSearchOptions o;
  o.draws = 300000;
  o.seed = 20261222;
  o.starts_per_target = 8;
  const std::vector<test::DenseWorstCase> dense = denseWorstCases(platforms.front(), *specs.front().workspace, targets, o);
  double top = 0, lo = 1e300, hi = 0;
  for (std::size_t k = 0; k < dense.size(); ++k) {
    std::printf("corner %s: %.9g (dense %.9g)\n", b["tolerance_corners"][k]["label"].get<std::string>().c_str(), reported[k], dense[k].peak_Nm);
    EXPECT_GE(reported[k], (1 - 1e-6) * dense[k].peak_Nm) << b["tolerance_corners"][k]["label"];  // never below
    EXPECT_LE(reported[k], 1.005 * dense[k].peak_Nm) << b["tolerance_corners"][k]["label"];
    top = std::max(top, reported[k]);
    lo = std::min(lo, dense[k].peak_Nm);
    hi = std::max(hi, dense[k].peak_Nm);
  }
  EXPECT_GT(hi - lo, 0.01 * hi);  // the corners differ: the test sees both axes
  EXPECT_GE(b["tolerance_worst_case_Nm"].get<double>(), top);
  EXPECT_EQ(b["tolerance_worst_case_Nm"].get<double>(),
            std::max({top, b["peak_torque_Nm"]["worst_case"].get<double>(), b["nominal_worst_case_Nm"].get<double>()}));
}

}  // namespace
}  // namespace counterpoise
