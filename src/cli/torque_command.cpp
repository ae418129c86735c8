// `counterpoise torque`: gravity torques at one pose of a design, or at one measured state.
#include "torque_command.hpp"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "cli_common.hpp"
#include "counterpoise/cli/cli.hpp"
#include "counterpoise/design/parse.hpp"
#include "counterpoise/kinematics/kinematics.hpp"
#include "counterpoise/kinematics/reachability.hpp"
#include "counterpoise/compensation/compensation.hpp"
#include "counterpoise/statics/statics.hpp"
#include "counterpoise/workspace/workspace.hpp"

namespace counterpoise {

namespace {

using Json = nlohmann::json;

Json vec(const Vec3& v) { return Json::array({v.x(), v.y(), v.z()}); }

Json stateJson(const StateSpec& s, const Vec6& tau, TorqueModel model, const Vec6* rod, const Vec6* comp = nullptr) {
  Json j;
  j["format"] = "counterpoise-state/1";
  j["units"] = {{"length", "m"}, {"angle", "rad"}};
  j["gravity"] = vec(s.gravity_B);
  j["masses"] = {{"platform_total", s.platform_total_mass_kg}, {"crank", s.crank_mass_kg}, {"rod", s.rod_mass_kg}};
  j["crank_com_fraction"] = s.crank_com_fraction;
  j["rod_com_fraction"] = s.rod_com_fraction;
  j["platform_com"] = vec(s.platform_com_B);
  Json legs = Json::array();
  for (int i = 0; i < kLegs; ++i) {
    const StateLegSpec& L = s.legs[i];
    Json l;
    l["pivot"] = vec(L.pivot_B);
    l["axis"] = vec(L.axis_B);
    l["crank_tip"] = vec(L.crank_tip_B);
    l["platform_joint"] = vec(L.platform_joint_B);
    l["theta_deg"] = stateCrankAngle(s, i) * 180.0 / M_PI;
    if (comp) {
      l["gravity_torque_Nm"] = tau(i);
      l["compensation_torque_Nm"] = (*comp)(i);
      l["motor_torque_Nm"] = tau(i) + (*comp)(i);
      l["torque_Nm"] = tau(i) + (*comp)(i);
    } else {
      l["torque_Nm"] = tau(i);
    }
    if (rod) l["rod_compression_N"] = (*rod)(i);
    legs.push_back(l);
  }
  j["legs"] = legs;
  j["model"] = toString(model);
  if (model != TorqueModel::Exact) j["model_note"] = "not the mechanism's torque: the seed report's minimum-norm force distribution (README, \"Torque models\")";
  j["peak_torque_Nm"] = comp ? (tau + *comp).cwiseAbs().maxCoeff() : tau.cwiseAbs().maxCoeff();
  j["reachable"] = true;
  return j;
}

void printTable(std::ostream& out, const StateSpec& s, const Vec6& gravity, const Vec6* rod, const Vec6* comp = nullptr) {
  const Vec6 tau = comp ? Vec6(gravity + *comp) : gravity;
  out << fmt::format("{:>4} {:>13}", "leg", "theta [deg]");
  if (comp) out << fmt::format(" {:>15} {:>15}", "gravity [N m]", "compens. [N m]");
  out << fmt::format(" {:>15} {:>15}", comp ? "motor [N m]" : "torque [N m]", comp ? "motor [N mm]" : "torque [N mm]");
  if (rod) out << fmt::format(" {:>18}", "rod compr. [N]");
  out << "\n";
  int peak = 0;
  for (int i = 0; i < kLegs; ++i) {
    out << fmt::format("{:>4} {:>13.4f}", i + 1, stateCrankAngle(s, i) * 180.0 / M_PI);
    if (comp) out << fmt::format(" {:>15.6g} {:>15.6g}", gravity(i), (*comp)(i));
    out << fmt::format(" {:>15.6g} {:>15.6g}", tau(i), tau(i) * 1e3);
    if (rod) out << fmt::format(" {:>18.6g}", (*rod)(i));
    out << "\n";
    if (std::abs(tau(i)) > std::abs(tau(peak))) peak = i;
  }
  out << fmt::format("peak |{}torque|: {:.6g} N m ({:.6g} N mm) at leg {}\n", comp ? "motor " : "", std::abs(tau(peak)),
                     std::abs(tau(peak)) * 1e3, peak + 1);
}

}  // namespace

int runTorque(const TorqueOptions& o, std::ostream& out, std::ostream& err) {
  TorqueModel model;
  if (!parseTorqueModel(o.model, model)) {
    err << "error: --model: expected exact, fda or seed-fda, got \"" << o.model << "\"\n";
    return kExitUsage;
  }
  // The seed's force distributions are not the mechanism's torques (README, "Torque models"):
  // said next to them, since they can read low.
  const std::string caution =
      model == TorqueModel::Exact ? std::string()
                                  : "model " + std::string(toString(model)) +
                                        " is the seed report's minimum-norm force distribution, not the mechanism's torque: it can read "
                                        "well below or above it on a leg (README, \"Torque models\"); size motors on model exact";
  if (!caution.empty()) err << "note: " << caution << "\n";
  if (o.design_path.empty() == o.points_path.empty()) {
    err << "error: give either a design file or --points STATE.json\n";
    return kExitUsage;
  }
  if (!o.points_path.empty()) {
    if (o.pose || o.payload) {
      err << "error: --pose and --payload apply to a design file, not to --points\n";
      return kExitUsage;
    }
    const StateSpec s = loadStateFile(o.points_path);
    if (!s.written_with_compensation.empty())
      err << "note: " << o.points_path << " was written from a design with compensation " << s.written_with_compensation
          << " installed; a state holds gravity alone, so these are gravity torques (the design file gives the motor torques; "
             "docs/state-format.md)\n";
    Vec6 rod;
    const Vec6 tau = model == TorqueModel::Exact ? exactTorques(s, &rod) : torques(s, model);
    const Vec6* rodp = model == TorqueModel::Exact ? &rod : nullptr;
    if (!tau.allFinite() || (rodp && !rod.allFinite())) {
      err << o.points_path << ": the state is singular: its rods cannot hold the platform in that configuration\n";
      return kExitUnreachable;
    }
    if (o.json) {
      out << stateJson(s, tau, model, rodp).dump(2) << "\n";
    } else {
      out << fmt::format("counterpoise torque: state {}, model {}\n", o.points_path, toString(model));
      printTable(out, s, tau, rodp);
    }
    return kExitOk;
  }

  const DesignSpec spec = loadDesignFile(o.design_path);
  const Platform platform = buildPlatform(spec);
  printDesignWarnings(spec, platform, err);
  double p[6] = {0, 0, 0, 0, 0, 0};
  if (o.pose && !parsePoseOffset(*o.pose, p)) {
    err << "error: --pose: expected six comma-separated numbers x,y,z,roll,pitch,yaw in the design's units ("
        << spec.units.length_name << ", " << spec.units.angle_name << "), got \"" << *o.pose << "\"\n";
    return kExitUsage;
  }
  int load = 0;
  if (o.payload && (load = findPayloadCase(platform, *o.payload, err)) < 0) return kExitUsage;
  const double L = spec.units.length_m, A = spec.units.angle_rad;
  const Vec3 dp(p[0] * L, p[1] * L, p[2] * L), rpy(p[3] * A, p[4] * A, p[5] * A);
  const Pose pose = poseFromOffset(platform, dp, rpy);
  PoseData data;
  const IkStatus st = inverseKinematics(platform, pose, data);
  if (!st.ok()) {
    const std::string msg = st.message(platform);
    if (o.json) {
      Json j;
      j["design"] = platform.name;
      j["model"] = toString(model);
      j["reachable"] = false;
      j["unreachable"] = {{"leg", st.leg + 1}, {"reason", toString(st.reason)}, {"message", msg}};
      out << j.dump(2) << "\n";
    }
    err << o.design_path << ": pose unreachable: " << msg << "\n";
    return kExitUnreachable;
  }
  if (const CollisionHit hit = findCollision(platform, data); hit.hit) {
    const std::string msg = describePose(platform, pose).message;
    if (o.json) {
      Json j;
      j["design"] = platform.name;
      j["model"] = toString(model);
      j["reachable"] = false;
      j["unreachable"] = {{"leg", hit.leg + 1}, {"reason", "collision"}, {"message", msg}};
      out << j.dump(2) << "\n";
    }
    err << o.design_path << ": pose unreachable: " << msg << "\n";
    return kExitUnreachable;
  }
  const StateSpec s = stateFromPose(platform, data, pose, load);
  Vec6 tau, rod;
  if (model == TorqueModel::Exact)
    exactTorquesFromWrench(platform, data, gravityWrench(platform, data, pose, load), tau, &rod);
  else
    tau = torques(s, model);
  const Vec6* rodp = model == TorqueModel::Exact ? &rod : nullptr;
  const JacobianConditioning cond = jacobianConditioning(platform, data);
  // Near a singularity the statics blow up: say so instead of printing huge torques. The rule is
  // the one every command applies (the design's singularity margin, or the default).
  if (!withinSingularityMargin(platform, data) || !tau.allFinite()) {
    const std::string msg = "the pose is " + describePose(platform, pose).message;
    if (o.json) {
      Json j;
      j["design"] = platform.name;
      j["model"] = toString(model);
      j["reachable"] = false;
      j["unreachable"] = {{"leg", nullptr}, {"reason", "near_singular"}, {"message", msg}};
      out << j.dump(2) << "\n";
    }
    err << o.design_path << ": pose unreachable: " << msg << "\n";
    return kExitUnreachable;
  }
  // Installed compensation (from `optimise --out`): its torques add to the gravity torques.
  InstalledCompensation inst;
  Vec6 comp = Vec6::Zero();
  const bool compensated = installedCompensation(platform, spec, inst);
  if (compensated) comp = CompensationModel(platform, spec, inst.strategy).torques(data, pose, inst.params);
  const Vec6* compp = compensated ? &comp : nullptr;
  if (spec.workspace) {
    const std::string broken = workspaceLimitBroken(*spec.workspace, spec.units, workspaceCoordinates(platform, *spec.workspace, pose));
    if (!broken.empty())
      err << "note: " << o.design_path << ": this pose lies outside the design's workspace limits (" << broken
          << "): the worst cases and motor choices of optimise, compare and report do not cover it\n";
  }
  if (o.json) {
    Json j = stateJson(s, tau, model, rodp, compp);
    if (compensated) j["compensation"] = inst.strategy.name();
    j["design"] = platform.name;
    j["payload"] = platform.loads[static_cast<std::size_t>(load)].name;
    j["pose"] = {{"offset_position_m", vec(dp)}, {"offset_rpy_rad", vec(rpy)},
                 {"position_m", vec(pose.p_BP_B)}, {"rpy_rad", vec(rpyFromRotation(pose.R_BP))}};
    j["jacobian_condition"] = cond.condition_number;
    out << j.dump(2) << "\n";
  } else {
    out << fmt::format("counterpoise torque: {} | model {} | payload \"{}\"\n", platform.name, toString(model),
                       platform.loads[static_cast<std::size_t>(load)].name);
    out << fmt::format("pose offset from home: x {} {u}, y {} {u}, z {} {u}, roll {} {a}, pitch {} {a}, yaw {} {a}\n",
                       p[0], p[1], p[2], p[3], p[4], p[5], fmt::arg("u", spec.units.length_name),
                       fmt::arg("a", spec.units.angle_name));
    if (compensated) out << "compensation installed: " << inst.strategy.name() << "\n";
    printTable(out, s, tau, rodp, compp);
    out << fmt::format("Jacobian condition number: {:.4g}\n", cond.condition_number);
  }
  return kExitOk;
}

}  // namespace counterpoise
