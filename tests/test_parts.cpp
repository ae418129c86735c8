// Choosing a real torsion spring (issue 12): the built-in parts list reads, and the re-optimised
// neutral angle against a brute-force scan that recomputes every torque through the compensation
// model (no affine shortcut); the deflection limit and the ideal's own rate as checks.
#include <gtest/gtest.h>

#include <cmath>

#include "counterpoise/report/parts.hpp"
#include "test_support.hpp"

namespace counterpoise {
namespace {

struct Fixture {
  DesignSpec spec = loadDesignFile(test::repoPath("designs/seed-6rss.json"));
  Platform platform = buildPlatform(spec);
  WorkspaceSamples samples;
  Strategy strategy;
  Fixture() {
    SampleOptions o;
    o.samples = 1500;
    o.seed = 3;
    samples = sampleWorkspace(platform, *spec.workspace, o);
    std::string err;
    EXPECT_TRUE(parseStrategy("torsion", strategy, err)) << err;
  }
  // An "ideal" torsion spring: 0.008 N m/rad at 120 deg.
  CompensationParams ideal(const CompensationModel& model) const {
    CompensationParams p = model.neutral();
    p.torsion[0].stiffness_Nm_per_rad = 0.008;
    p.torsion[0].neutral_angle_rad = 120 * M_PI / 180;
    return p;
  }
  // The largest motor torque with the spring (k, theta0), recomputed from scratch.
  double worst(const CompensationModel& model, CompensationParams p, double k, double t0) const {
    p.torsion[0].stiffness_Nm_per_rad = k;
    p.torsion[0].neutral_angle_rad = t0;
    double w = 0;
    PoseData d;
    for (std::size_t j = 0; j < samples.size(); ++j) {
      inverseKinematicsUnchecked(platform, samples.samples[j].pose, d);
      const Vec6 c = model.torques(d, samples.samples[j].pose, p);
      for (int l = 0; l < samples.loads; ++l) w = std::max(w, (samples.torque(j, l) + c).cwiseAbs().maxCoeff());
    }
    return w;
  }
};

TorsionPart part(const std::string& id, double k, double max_def_deg, double max_torque = 1e9) {
  TorsionPart p;
  p.id = id;
  p.manufacturer = "test";
  p.part_number = id;
  p.rate_Nm_per_rad = k;
  p.max_deflection_rad = max_def_deg * M_PI / 180;
  p.max_torque_Nm = max_torque;
  p.source = "test";
  return p;
}

TEST(Parts, TheBuiltInTorsionListReadsWithSourcesAndUnits) {
  const std::vector<TorsionPart> parts = builtinTorsionParts();
  ASSERT_GE(parts.size(), 25u);
  for (const TorsionPart& p : parts) {
    EXPECT_FALSE(p.source.empty()) << p.id;
    EXPECT_GT(p.rate_Nm_per_rad, 0) << p.id;
    EXPECT_EQ(p.made_to_order, p.part_number.empty()) << p.id;
  }
  // CS-T10100: 0.05 N mm/deg = 0.05e-3 * 180 / pi N m/rad; 90 deg; 4.5 N mm.
  const auto it = std::find_if(parts.begin(), parts.end(), [](const TorsionPart& p) { return p.id == "CS-T10100"; });
  ASSERT_NE(it, parts.end());
  EXPECT_NEAR(it->rate_Nm_per_rad, 0.05e-3 * 180 / M_PI, 1e-15);
  EXPECT_NEAR(it->max_deflection_rad, M_PI / 2, 1e-15);
  EXPECT_NEAR(it->max_torque_Nm, 4.5e-3, 1e-18);
}

TEST(Parts, TheNeutralAngleIsTheBestOfABruteForceScan) {
  const Fixture f;
  const CompensationModel model(f.platform, f.spec, f.strategy);
  const CompensationParams ideal = f.ideal(model);
  const std::vector<TorsionPart> parts{part("a", 0.006, 170), part("b", 0.011, 170), part("far", 5.0, 170)};
  const TorsionChoice c = chooseTorsionPart(f.platform, model, ideal, {&f.samples}, parts, 2);
  ASSERT_TRUE(c.evaluated) << c.note;
  EXPECT_EQ(c.candidates, 2);  // the two nearest in rate; "far" is not tried
  EXPECT_NE(c.id, "far");
  // The recomputed worst case at the chosen angle is the reported one, to rounding.
  EXPECT_NEAR(f.worst(model, ideal, c.rate_Nm_per_rad, c.neutral_angle_rad), c.sampled_worst_case_Nm, 1e-14);
  EXPECT_NEAR(f.worst(model, ideal, 0.008, ideal.torsion[0].neutral_angle_rad), c.ideal_sampled_worst_case_Nm, 1e-14);
  // No angle on a fine scan of the allowed interval does better, for either part.
  for (const TorsionPart& p : {parts[0], parts[1]}) {
    const TorsionChoice one = chooseTorsionPart(f.platform, model, ideal, {&f.samples}, {p}, 1);
    ASSERT_TRUE(one.evaluated);
    double scan_best = 1e300, th_lo = 1e300, th_hi = -1e300;
    PoseData d;
    for (const WorkspaceSample& s : f.samples.samples) {
      inverseKinematicsUnchecked(f.platform, s.pose, d);
      th_lo = std::min(th_lo, crankAngles(d).minCoeff());
      th_hi = std::max(th_hi, crankAngles(d).maxCoeff());
    }
    const double D = p.max_deflection_rad, lo = th_hi - D, hi = th_lo + D;
    for (int k = 0; k <= 400; ++k) scan_best = std::min(scan_best, f.worst(model, ideal, p.rate_Nm_per_rad, lo + (hi - lo) * k / 400));
    // The search stops at 1e-9 rad, where the worst case moves by at most k * 1e-9.
    EXPECT_LE(one.sampled_worst_case_Nm, scan_best + p.rate_Nm_per_rad * 1e-9) << p.id;
    // And the search lands within the scan's resolution of its best: the slope is at most k per rad.
    EXPECT_GE(one.sampled_worst_case_Nm, scan_best - p.rate_Nm_per_rad * (hi - lo) / 400) << p.id;
    EXPECT_LE(one.deflection_used, 1 + 1e-12);
  }
  // A part with the ideal's own rate and room to deflect (the ideal's angle inside its interval)
  // can do no worse than the ideal angle.
  const TorsionChoice same = chooseTorsionPart(f.platform, model, ideal, {&f.samples}, {part("same", 0.008, 300)}, 1);
  ASSERT_TRUE(same.evaluated);
  EXPECT_LE(same.sampled_worst_case_Nm, same.ideal_sampled_worst_case_Nm + 0.008 * 1e-9);
}

TEST(Parts, APartThatCannotDeflectAcrossTheSwingIsNotChosen) {
  const Fixture f;
  const CompensationModel model(f.platform, f.spec, f.strategy);
  const TorsionChoice c = chooseTorsionPart(f.platform, model, f.ideal(model), {&f.samples}, {part("stiff", 0.008, 10)}, 8);
  EXPECT_FALSE(c.evaluated);
  EXPECT_EQ(c.feasible, 0);
  EXPECT_NE(c.note.find("deflect too little for the cranks' swing"), std::string::npos) << c.note;
  // A torque limit counts as a deflection limit: 0.008 N m/rad with 1e-4 N m allows 0.7 deg.
  const TorsionChoice t = chooseTorsionPart(f.platform, model, f.ideal(model), {&f.samples}, {part("weak", 0.008, 170, 1e-4)}, 8);
  EXPECT_FALSE(t.evaluated);
}

}  // namespace
}  // namespace counterpoise
