// State file format (docs/state-format.md): one measured configuration, e.g. read off CAD.
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>

#include "counterpoise/design/parse.hpp"
#include "json_reader.hpp"

namespace counterpoise {

using detail::Cursor;

StateSpec parseStateText(const std::string& text, const std::string& file_label) {
  const detail::Json j = detail::parseJsonWithPaths(text, file_label);
  const Cursor root(j, "", file_label);
  root.requireObject();
  // The last group are fields that `torque --json` writes; they are accepted and ignored so that
  // its output can be fed back as input.
  root.allowOnlyKeys({"$schema", "format", "units", "gravity", "masses", "crank_com_fraction", "rod_com_fraction",
                      "platform_com", "legs", "description", "sources",
                      "model", "model_note", "peak_torque_Nm", "reachable", "design", "payload", "pose", "jacobian_condition",
                      "compensation"});
  StateSpec s;
  s.source_file = file_label;
  if (root.has("format")) root.at("format").oneOf({"counterpoise-state/1"});
  if (root.has("description")) root.at("description").string();
  s.units = detail::readUnits(root);
  const double L = s.units.length_m;
  s.gravity_B = root.at("gravity").vec3();
  if (s.gravity_B.norm() < 1e-9) root.at("gravity").fail("expected a non-zero gravity vector (m/s^2)");
  const Cursor m = root.at("masses");
  m.allowOnlyKeys({"platform_total", "crank", "rod"});
  s.platform_total_mass_kg = m.at("platform_total").nonNegative();
  s.crank_mass_kg = m.at("crank").nonNegative();
  s.rod_mass_kg = m.at("rod").nonNegative();
  s.crank_com_fraction = root.has("crank_com_fraction") ? root.at("crank_com_fraction").number() : 0.5;
  s.rod_com_fraction = root.has("rod_com_fraction") ? root.at("rod_com_fraction").fraction() : 0.5;
  s.platform_com_B = root.at("platform_com").vec3(L);
  if (root.has("compensation")) {  // torque writes a strategy name, and only for a compensated design
    const Cursor c = root.at("compensation");
    if (c.isString() && c.raw().get<std::string>() != "none") s.written_with_compensation = c.raw().get<std::string>();
  }
  const Cursor legs = root.at("legs");
  legs.arraySize(kLegs, kLegs);
  for (int i = 0; i < kLegs; ++i) {
    const Cursor l = legs.at(static_cast<std::size_t>(i));
    l.allowOnlyKeys({"pivot", "axis", "crank_tip", "platform_joint", "theta_deg",
                     "torque_Nm", "rod_compression_N", "gravity_torque_Nm", "compensation_torque_Nm", "motor_torque_Nm"});
    StateLegSpec& leg = s.legs[i];
    leg.pivot_B = l.at("pivot").vec3(L);
    leg.axis_B = l.at("axis").unitVec3();
    leg.crank_tip_B = l.at("crank_tip").vec3(L);
    leg.platform_joint_B = l.at("platform_joint").vec3(L);
    if (l.has("theta_deg")) leg.theta_rad = l.at("theta_deg").number(M_PI / 180.0);
    const Eigen::Vector3d d = leg.crank_tip_B - leg.pivot_B;
    if (d.norm() < 1e-12) l.at("crank_tip").fail("expected a crank tip away from the pivot (zero-length crank)");
    // CAD points are not exact, but a crank far from perpendicular to its axis is a wrong axis.
    const double c = std::abs(d.normalized().dot(leg.axis_B));
    if (c > 0.02)
      l.at("axis").fail("expected a motor axis perpendicular to the crank (pivot -> crank_tip); the cosine between them is " +
                        detail::formatNumber(c));
    if ((leg.platform_joint_B - leg.crank_tip_B).norm() < 1e-12)
      l.at("platform_joint").fail("expected a platform joint away from the crank tip (zero-length rod)");
  }
  return s;
}

StateSpec loadStateFile(const std::string& path) { return parseStateText(readTextFile(path), path); }

}  // namespace counterpoise
