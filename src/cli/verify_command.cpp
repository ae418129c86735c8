// `counterpoise export-mjcf` and `counterpoise verify`: the platform in MuJoCo.
#include "verify_command.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "counterpoise/cli/cli.hpp"
#include "counterpoise/design/atomic_file.hpp"
#include "counterpoise/design/interrupt.hpp"
#include "counterpoise/design/parse.hpp"
#include "counterpoise/report/report.hpp"
#include "counterpoise/verify/verify.hpp"
#include "cli_common.hpp"
#include "progress.hpp"

namespace counterpoise {

namespace {

struct Installed {
  InstalledCompensation inst;
  std::unique_ptr<CompensationModel> model;
  CompensationInUse use() const { return model ? CompensationInUse{model.get(), &inst.params} : CompensationInUse{}; }
};

void loadInstalled(const Platform& p, const DesignSpec& spec, Installed& out) {
  if (installedCompensation(p, spec, out.inst)) out.model = std::make_unique<CompensationModel>(p, spec, out.inst.strategy);
}

}  // namespace

int runExportMjcf(const ExportMjcfOptions& o, std::ostream& out, std::ostream& err) {
  const DesignSpec spec = loadDesignFile(o.design_path);
  const Platform platform = buildPlatform(spec);
  printDesignWarnings(spec, platform, err);
  double p[6] = {0, 0, 0, 0, 0, 0};
  if (o.pose && !parsePoseOffset(*o.pose, p)) {
    err << "error: --pose: expected six comma-separated numbers x,y,z,roll,pitch,yaw in the design's units\n";
    return kExitUsage;
  }
  MjcfOptions mo;
  if (o.payload && (mo.load = findPayloadCase(platform, *o.payload, err)) < 0) return kExitUsage;
  const double L = spec.units.length_m, A = spec.units.angle_rad;
  const Pose pose = poseFromOffset(platform, Vec3(p[0] * L, p[1] * L, p[2] * L), Vec3(p[3] * A, p[4] * A, p[5] * A));
  PoseData d;
  const IkStatus st = inverseKinematics(platform, pose, d);
  if (!st.ok()) {
    err << o.design_path << ": pose unreachable: " << st.message(platform) << "\n";
    return kExitUnreachable;
  }
  Installed ins;
  loadInstalled(platform, spec, ins);
  const std::string xml = exportMjcf(platform, pose, d, ins.use(), mo);
  const std::string problem = checkMjcfLoads(xml);
  if (!problem.empty()) {
    err << "internal error: the exported model does not load in MuJoCo: " << problem << "\n";
    return kExitInternal;
  }
  writeFileAtomically(o.out_file, xml);
  out << "wrote " << o.out_file << " (" << platform.name << (ins.model ? ", compensation " + ins.inst.strategy.name() : std::string()) << ")\n";
  return kExitOk;
}

namespace {

// verify --trajectory / --duty-cycle: MuJoCo driven along the motion (verify.hpp's verifyMotion).
int runVerifyMotion(const VerifyOptions& o, std::ostream& out, std::ostream& err) {
  if (!(o.motion_tolerance > 0) || !(o.crank_mass_factor > 0)) {
    err << "error: --motion-tolerance and --crank-mass-factor must be positive\n";
    return kExitUsage;
  }
  const DesignSpec spec = loadDesignFile(o.design_path);
  const Platform platform = buildPlatform(spec);
  printDesignWarnings(spec, platform, err);
  Installed ins;
  loadInstalled(platform, spec, ins);
  int load = 0;
  if (o.payload && (load = findPayloadCase(platform, *o.payload, err)) < 0) return kExitUsage;
  std::unique_ptr<Motion> motion;
  if (o.trajectory)
    motion = std::make_unique<SplineMotion>(readTrajectoryCsv(*o.trajectory, spec.units));
  else {
    std::vector<std::string> cycle_notes;
    motion = makeDutyCycle(platform, spec, *o.duty_cycle, cycle_notes);
  }
  const DynamicsModel dm = buildDynamicsModel(platform, spec, ins.model ? ins.model->addedInertiaKgm2(ins.inst.params) : Vec6::Zero());
  Progress progress("simulating the motion", o.quiet);
  progress.update(0, 1);
  const MotionVerify r = verifyMotion(platform, dm, *motion, ins.use(), load, o.motion_tolerance, o.crank_mass_factor);
  progress.finish();
  const std::string what = o.trajectory ? *o.trajectory : dutyCycleLabel(motion->name());
  if (o.json) {
    nlohmann::ordered_json j;
    j["design"] = platform.name;
    j["compensation"] = ins.model ? ins.inst.strategy.name() : std::string("none");
    j["engine"] = "MuJoCo " + mujocoVersion();
    j["motion"] = what;
    j["payload"] = platform.loads[static_cast<std::size_t>(load)].name;
    j["pass"] = r.error.empty() && r.pass;
    j["error"] = r.error;
    j["duration_s"] = r.duration_s;
    j["steps"] = r.steps;
    j["torque_scale_Nm"] = r.torque_scale_Nm;
    j["rms_relative_torque_difference"] = r.rms_relative_difference;
    j["peak_relative_torque_difference"] = r.peak_relative_difference;
    j["worst"] = {{"t_s", r.worst_t_s}, {"leg", r.worst_leg}};
    j["max_tracking_error_rad"] = r.max_tracking_error_rad;
    j["tolerance_rms_relative"] = o.motion_tolerance;
    out << j.dump(2) << "\n";
  }
  if (!r.error.empty()) {
    // An unreachable motion is worded and prefixed as `dynamics` words it (exit 3, no "error:").
    const bool unreachable = r.error.rfind("motion unreachable", 0) == 0;
    err << (unreachable ? "" : "error: ") << o.design_path << ": " << r.error << "\n";
    return unreachable ? kExitUnreachable : kExitVerifyFailed;
  }
  if (!o.json) {
    out << fmt::format("counterpoise verify: {} along {} ({:.4g} s, {} steps of MuJoCo {}), payload \"{}\"\n", platform.name,
                       o.trajectory ? "the trajectory " + what : "the " + what,
                       r.duration_s, r.steps, mujocoVersion(), platform.loads[static_cast<std::size_t>(load)].name);
    out << fmt::format("total motor torque against Counterpoise's: RMS {:.3g}, peak {:.3g} of the motion's torque scale {:.4g} N m (motor {} at t = {:.4g} s); "
                       "largest tracking error {:.3g} mrad\n",
                       r.rms_relative_difference, r.peak_relative_difference, r.torque_scale_Nm, r.worst_leg, r.worst_t_s, 1e3 * r.max_tracking_error_rad);
    out << fmt::format("overall: {} (RMS tolerance {:.3g})\n", r.pass ? "PASS" : "FAIL", o.motion_tolerance);
  }
  return r.pass ? kExitOk : kExitVerifyFailed;
}

}  // namespace

int runVerify(const VerifyOptions& o, std::ostream& out, std::ostream& err) {
  if (o.trajectory || o.duty_cycle) return runVerifyMotion(o, out, err);
  if (o.poses < 0 || o.poses > 100000) {
    err << "error: --poses: expected a whole number from 0 to 100000\n";
    return kExitUsage;
  }
  if (!(o.torque_tolerance > 0) || !(o.drift_mm > 0) || !(o.drift_deg > 0) || !(o.crank_mass_factor > 0)) {
    err << "error: tolerances and --crank-mass-factor must be positive\n";
    return kExitUsage;
  }
  const DesignSpec spec = loadDesignFile(o.design_path);
  if (!spec.workspace) throw InputError(o.design_path, "/workspace", "missing required key \"workspace\" (verify draws its poses from it)");
  const Platform platform = buildPlatform(spec);
  printDesignWarnings(spec, platform, err);
  Installed ins;
  loadInstalled(platform, spec, ins);
  int load = 0;
  if (o.payload && (load = findPayloadCase(platform, *o.payload, err)) < 0) return kExitUsage;
  const std::string payload = platform.loads[static_cast<std::size_t>(load)].name;
  // Poses: home, N from the workspace (seeded), and the worst ones under the installed compensation.
  SampleOptions so;
  so.seed = o.seed ? static_cast<unsigned>(*o.seed) : spec.workspace->seed;
  so.samples = std::max(200, 20 * o.poses);
  prepareOmpl(so.seed);
  const WorkspaceSamples ws = sampleWorkspace(platform, *spec.workspace, so);
  std::vector<std::pair<std::string, Pose>> poses = {{"home", platform.home}};
  for (int k = 0; k < o.poses && k < static_cast<int>(ws.size()); ++k) poses.push_back({"sample " + std::to_string(k + 1), ws.samples[static_cast<std::size_t>(k)].pose});
  {
    std::vector<std::pair<double, std::size_t>> peaks;
    PoseData d;
    for (std::size_t k = 0; k < ws.size(); ++k) {
      Vec6 t = ws.torque(k, load);
      if (ins.model) {
        inverseKinematicsUnchecked(platform, ws.samples[k].pose, d);
        t += ins.model->torques(d, ws.samples[k].pose, ins.inst.params);
      }
      peaks.push_back({t.cwiseAbs().maxCoeff(), k});
    }
    std::stable_sort(peaks.begin(), peaks.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    for (std::size_t k = 0; k < std::min<std::size_t>(3, peaks.size()); ++k)
      poses.push_back({"worst " + std::to_string(k + 1), ws.samples[peaks[k].second].pose});
  }
  VerifySettings vs;
  vs.torque_tolerance = o.torque_tolerance;
  vs.drift_tolerance_mm = o.drift_mm;
  vs.drift_tolerance_deg = o.drift_deg;
  vs.mjcf.crank_mass_factor = o.crank_mass_factor;
  vs.mjcf.load = load;
  Progress progress("simulating", o.quiet);
  std::vector<VerifyPose> results;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    throwIfInterrupted();
    progress.update(static_cast<long>(k), static_cast<long>(poses.size()));
    results.push_back(verifyPose(platform, poses[k].first, poses[k].second, ins.use(), vs));
  }
  progress.finish();
  bool pass = true;
  double worst_rel = 0, worst_mm = 0, worst_deg = 0;
  for (const auto& r : results) {
    pass = pass && r.pass && r.error.empty();
    worst_rel = std::max(worst_rel, r.max_relative_difference);
    worst_mm = std::max(worst_mm, r.drift_mm);
    worst_deg = std::max(worst_deg, r.drift_deg);
  }
  if (o.json) {
    nlohmann::ordered_json j;
    j["design"] = platform.name;
    j["compensation"] = ins.model ? ins.inst.strategy.name() : "none";
    j["payload"] = payload;  // the hold check's case (docs/verify.md)
    j["engine"] = "MuJoCo " + mujocoVersion();
    j["pass"] = pass;
    j["poses"] = results.size();
    j["max_relative_torque_difference"] = worst_rel;
    j["max_drift_mm"] = worst_mm;
    j["max_drift_deg"] = worst_deg;
    j["tolerances"] = {{"relative_torque", o.torque_tolerance}, {"drift_mm", o.drift_mm}, {"drift_deg", o.drift_deg},
                       {"drift_seconds", vs.drift_seconds}};
    nlohmann::ordered_json arr = nlohmann::ordered_json::array();
    for (const auto& r : results)
      arr.push_back({{"label", r.label}, {"pose", poseOffsetString(platform, r.pose)}, {"pass", r.pass && r.error.empty()},
                     {"max_relative_torque_difference", r.max_relative_difference},
                     {"mujoco_torque_Nm", std::vector<double>(r.mujoco_torque_Nm.data(), r.mujoco_torque_Nm.data() + 6)},
                     {"counterpoise_torque_Nm", std::vector<double>(r.counterpoise_torque_Nm.data(), r.counterpoise_torque_Nm.data() + 6)},
                     {"drift_mm", r.drift_mm}, {"drift_deg", r.drift_deg}, {"error", r.error}});
    j["results"] = arr;
    out << j.dump(2) << "\n";
  } else {
    out << fmt::format("counterpoise verify: {} in MuJoCo, compensation {}, payload \"{}\"{}, {} poses\n", platform.name,
                       ins.model ? ins.inst.strategy.name() : "none", payload, o.payload ? "" : " (the first case; --payload picks another)",
                       results.size());
    out << fmt::format("{:<12} {:>14} {:>11} {:>11}  {}\n", "pose", "max rel. diff", "drift [mm]", "drift [deg]", "result");
    for (const auto& r : results)
      out << fmt::format("{:<12} {:>14.3g} {:>11.3g} {:>11.3g}  {}\n", r.label, r.max_relative_difference, r.drift_mm, r.drift_deg,
                         !r.error.empty() ? "ERROR: " + r.error : r.pass ? "pass" : "FAIL");
    out << fmt::format("overall: {} (max relative torque difference {:.3g}, tolerance {:.3g}; max drift {:.3g} mm, {:.3g} deg in {} s)\n",
                       pass ? "PASS" : "FAIL", worst_rel, o.torque_tolerance, worst_mm, worst_deg, vs.drift_seconds);
  }
  if (!pass) err << o.design_path << ": verification failed\n";
  return pass ? kExitOk : kExitVerifyFailed;
}

}  // namespace counterpoise
