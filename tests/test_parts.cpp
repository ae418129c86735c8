// Real parts (issue 12): the built-in catalogues read, made-to-order rates follow from their
// geometry (the spring formulas, not the code), a part pins its figures, and the nearest parts
// rank by force. The choice itself against brute force: test_parts_choice.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "counterpoise/report/parts.hpp"
#include "parts_fixture.hpp"
#include "test_support.hpp"

namespace counterpoise {
namespace {

using test::PartsFixture;
using test::torsionPart;

using nlohmann::json;

TEST(Parts, TheBuiltInCataloguesReadWithSourcesAndUnits) {
  const PartCatalogues c = builtinPartCatalogues();
  ASSERT_GE(c.torsion.size(), 25u);
  ASSERT_GE(c.extension.size(), 25u);
  for (const TorsionPart& p : c.torsion) {
    EXPECT_FALSE(p.source.empty()) << p.id;
    EXPECT_GT(p.rate_Nm_per_rad, 0) << p.id;
    EXPECT_EQ(p.made_to_order, p.part_number.empty()) << p.id;
  }
  for (const ExtensionPart& p : c.extension) {
    EXPECT_FALSE(p.source.empty()) << p.id;
    EXPECT_EQ(p.made_to_order, p.part_number.empty()) << p.id;
    // The catalogue's maximum load is reached within its maximum extension.
    EXPECT_LE(p.initial_tension_N + p.rate_N_per_m * p.max_extension_m, p.max_load_N * (1 + 1e-2)) << p.id;
  }
  // CS-T10100: 0.05 N mm/deg = 0.05e-3 * 180 / pi N m/rad; 90 deg; 4.5 N mm.
  const auto it = std::find_if(c.torsion.begin(), c.torsion.end(), [](const TorsionPart& p) { return p.id == "CS-T10100"; });
  ASSERT_NE(it, c.torsion.end());
  EXPECT_NEAR(it->rate_Nm_per_rad, 0.05e-3 * 180 / M_PI, 1e-15);
  EXPECT_NEAR(it->max_deflection_rad, M_PI / 2, 1e-15);
  EXPECT_NEAR(it->max_torque_Nm, 4.5e-3, 1e-18);
  // Lee Spring EIM 020A 01 M, as printed: 0.099 N/mm, 0.13 N, 10 mm.
  const auto e = std::find_if(c.extension.begin(), c.extension.end(), [](const ExtensionPart& p) { return p.id == "lee-EIM020A01M"; });
  ASSERT_NE(e, c.extension.end());
  EXPECT_NEAR(e->rate_N_per_m, 99.0, 1e-12);
  EXPECT_NEAR(e->initial_tension_N, 0.13, 1e-15);
  EXPECT_NEAR(e->free_length_m, 0.010, 1e-15);
}

TEST(Parts, MadeToOrderRatesFollowFromTheirGeometry) {
  // Helical extension: k = G d^4 / (8 D^3 n); torsion: k = E d^4 / (64 D n) per radian
  // (DIN EN 13906-2/-3). The catalogues print the rate rounded (torsion to 4 digits).
  const json ext = json::parse(readTextFile(test::repoPath("designs/parts/extension-springs.json")));
  int n_ext = 0;
  for (const json& p : ext["parts"]) {
    if (!p["made_to_order"].get<bool>()) continue;
    ++n_ext;
    const double G = p["shear_modulus_GPa"].get<double>() * 1e3, d = p["wire_diameter_mm"], D = p["mean_diameter_mm"], n = p["active_coils"];
    EXPECT_NEAR(p["rate_N_per_mm"].get<double>(), G * std::pow(d, 4) / (8 * D * D * D * n), 1e-6 * p["rate_N_per_mm"].get<double>())
        << p["id"];
  }
  const json tor = json::parse(readTextFile(test::repoPath("designs/parts/torsion-springs.json")));
  int n_tor = 0;
  for (const json& p : tor["parts"]) {
    if (!p["made_to_order"].get<bool>()) continue;
    ++n_tor;
    const double E = p["youngs_modulus_GPa"].get<double>() * 1e3, d = p["wire_diameter_mm"], D = p["mean_diameter_mm"], n = p["active_coils"];
    const double k_Nmm_per_deg = E * std::pow(d, 4) / (64 * D * n) * M_PI / 180;
    EXPECT_NEAR(p["rate_Nmm_per_deg"].get<double>(), k_Nmm_per_deg, 1e-3 * k_Nmm_per_deg) << p["id"];
  }
  EXPECT_GT(n_ext, 0);
  EXPECT_GT(n_tor, 0);
}

TEST(Parts, APartPinsItsFiguresAndTheDesignKeepsItsGeometry) {
  const PartsFixture f(200);
  const PartCatalogues c = builtinPartCatalogues();
  const ExtensionPart& p = c.extension.front();
  const DesignSpec s = withExtensionPart(f.spec, p);
  const ExtensionSpringSpec& e = *s.compensation->extension;
  EXPECT_TRUE(e.bounds.stiffness_N_per_m.fixed());
  EXPECT_EQ(e.bounds.stiffness_N_per_m.lo, p.rate_N_per_m);
  EXPECT_EQ(e.bounds.free_length_m.lo, p.free_length_m);
  EXPECT_EQ(e.bounds.initial_tension_N.lo, p.initial_tension_N);
  EXPECT_EQ(e.max_extension_m, p.max_extension_m);
  EXPECT_EQ(e.bounds.anchor_u_m.lo, f.spec.compensation->extension->bounds.anchor_u_m.lo);
  EXPECT_EQ(e.bounds.anchor_u_m.hi, f.spec.compensation->extension->bounds.anchor_u_m.hi);
  const TorsionPart t = torsionPart("t", 0.01, 120, 0.02);
  const DesignSpec st = withTorsionPart(f.spec, t);
  EXPECT_EQ(st.compensation->torsion->bounds.stiffness_Nm_per_rad.lo, 0.01);
  EXPECT_EQ(*st.compensation->torsion->max_deflection_rad, t.max_deflection_rad);
  EXPECT_EQ(*st.compensation->torsion->max_torque_Nm, 0.02);
}

TEST(Parts, NearestExtensionPartsFilterByFreeLengthAndTravelAndRankByForce) {
  const PartsFixture f(200);
  ExtensionSpringSpec design = *f.spec.compensation->extension;  // free length 10-80 mm
  ExtensionParams ideal{};
  ideal.stiffness_N_per_m = 50;
  ideal.initial_tension_N = 0.5;
  ideal.free_length_m = 0.03;
  auto part = [](const std::string& id, double k, double it, double l0, double xmax) {
    ExtensionPart p;
    p.id = id;
    p.rate_N_per_m = k;
    p.initial_tension_N = it;
    p.free_length_m = l0;
    p.max_extension_m = xmax;
    p.max_load_N = it + k * xmax;
    return p;
  };
  // Travel 10-30 mm: the ideal pulls 1.0 N to 2.0 N.
  const std::vector<ExtensionPart> parts = {part("exact", 50, 0.5, 0.03, 0.05),      // the same law, placed at x0 = 10 mm
                                            part("too-long", 50, 0.5, 0.09, 0.05),   // free length above the 80 mm bound
                                            part("short-travel", 50, 0.5, 0.03, 0.005),  // stretches 5 mm: placed at x0 = 0, 1.0 N off at 30 mm
                                            part("stiff", 100, 0.5, 0.03, 0.05),     // doubles the force change
                                            part("shifted", 50, 0.0, 0.03, 0.05)};   // no tension: placed 10 mm further
  const std::vector<const ExtensionPart*> near = nearestExtensionParts(parts, design, ideal, 0.010, 0.030, 8);
  ASSERT_EQ(near.size(), 4u);
  // "exact" and "shifted" reproduce the law (shifted at x0 = 20 mm); "stiff" misses by 0.5 N of 2 N;
  // "short-travel" at x0 = 0 pulls 0.5 N and 1.5 N against 1 N and 2 N (the same 0.5 N miss, its
  // id after "stiff" breaks the tie).
  EXPECT_EQ(near[2]->id, "short-travel");
  EXPECT_EQ(near[3]->id, "stiff");
  EXPECT_TRUE((near[0]->id == "exact" && near[1]->id == "shifted") || (near[0]->id == "shifted" && near[1]->id == "exact"));
}

}  // namespace
}  // namespace counterpoise
