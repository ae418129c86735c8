// `counterpoise workspace`: sample the reachable workspace, bound it, and write the results.
#include "workspace_command.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "counterpoise/cli/cli.hpp"
#include "counterpoise/design/atomic_file.hpp"
#include "counterpoise/design/parse.hpp"
#include "counterpoise/workspace/hull.hpp"
#include "counterpoise/workspace/workspace.hpp"
#include "cli_common.hpp"
#include "output_paths.hpp"
#include "progress.hpp"

namespace counterpoise {

namespace {

using Json = nlohmann::json;

std::string columnSuffix(int load) { return load == 0 ? std::string() : "_p" + std::to_string(load + 1); }

std::string csvHeader(int loads) {
  std::string s = "x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad";
  for (int i = 1; i <= 6; ++i) s += ",theta" + std::to_string(i) + "_rad";
  for (int l = 0; l < loads; ++l)
    for (int i = 1; i <= 6; ++i) s += ",torque" + std::to_string(i) + "_Nm" + columnSuffix(l);
  return s + "\n";
}

// The rows of one block of samples.
std::string csvRows(const WorkspaceSamples& ws) {
  std::string s;
  char buf[40];
  auto num = [&](double v) {
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return std::string(buf);
  };
  for (std::size_t k = 0; k < ws.size(); ++k) {
    const WorkspaceSample& smp = ws.samples[k];
    const Vec3 rpy = rpyFromRotation(smp.pose.R_BP);
    std::string row = num(smp.pose.p_BP_B.x()) + "," + num(smp.pose.p_BP_B.y()) + "," + num(smp.pose.p_BP_B.z()) +
                      "," + num(rpy(0)) + "," + num(rpy(1)) + "," + num(rpy(2));
    for (int i = 0; i < 6; ++i) row += "," + num(smp.theta_rad(i));
    for (int l = 0; l < ws.loads; ++l)
      for (int i = 0; i < 6; ++i) row += "," + num(ws.torque(k, l)(i));
    s += row + "\n";
  }
  return s;
}

// Positions gathered for the convex hull without keeping them all: whenever the buffer grows past
// kHullBuffer points it is replaced by its hull's vertices (the hull of a union is the hull of the
// parts' hulls), so memory stays bounded however many samples stream through.
class HullAccumulator {
 public:
  void add(const Vec3& p) {
    pts_.push_back(p);
    if (pts_.size() >= kHullBuffer) squeeze();
  }
  HullResult hull() {
    return convexHull(pts_);
  }

 private:
  void squeeze() {
    const HullResult h = convexHull(pts_);
    if (h.solid) pts_ = h.mesh.vertices;
  }
  static constexpr std::size_t kHullBuffer = 1u << 20;
  std::vector<Vec3> pts_;
};

Json vec(const Vec3& v) { return Json::array({v.x(), v.y(), v.z()}); }

}  // namespace

int runWorkspace(const WorkspaceOptions& o, std::ostream& out, std::ostream& err) {
  const DesignSpec spec = loadDesignFile(o.design_path);
  if (!spec.workspace) throw InputError(o.design_path, "/workspace", "missing required key \"workspace\" (this command samples it)");
  const Platform platform = buildPlatform(spec);
  printDesignWarnings(spec, platform, err);
  const WorkspaceSpec& ws = *spec.workspace;
  SampleOptions so;
  if (const int rc = resolveSampling(ws, o.samples, o.seed, o.threads, err, so); rc != kExitOk) return rc;
  so.halton = o.halton;

  const std::string dir = o.out_dir ? *o.out_dir : "workspace/" + platform.name;
  const OutputDir target = prepareOutputDir(dir);
  target.refuseSymlinks({"samples.csv", "hull.off", "alpha.off", "summary.json"});

  // Streamed: each block of samples is written to samples.csv and folded into the hull, the peaks
  // and an evenly thinned subset for the alpha shape (at most kAlphaPoints, CGAL's alpha shape of
  // millions of points would not fit in memory); nothing else is kept (docs/workspace.md).
  // The stride doubles (and every other kept point goes) whenever the subset reaches kAlphaPoints,
  // so it ends with between half and all of kAlphaPoints, evenly spread over the reachable samples
  // however many of the draws are reachable.
  constexpr std::size_t kAlphaPoints = 50000;
  long long alpha_stride = 1;
  Progress progress("sampling", o.quiet);
  so.progress = [&](int done, int total) { progress.update(done, total); };
  AtomicFileWriter csv(target.path() + "/samples.csv");
  csv.append(csvHeader(static_cast<int>(platform.loads.size())));
  WorkspaceSamples samples;  // the counts only
  samples.loads = static_cast<int>(platform.loads.size());
  HullAccumulator hull_acc;
  std::vector<Vec3> alpha_pts;
  long long reachable = 0;
  // Peak gravity torque over all samples, payload cases and motors.
  double peak = 0;
  Pose peak_pose;
  bool have_peak = false;
  int peak_load = 0, peak_leg = 0;
  std::vector<double> peak_per_load(platform.loads.size(), 0.0);
  streamWorkspace(platform, ws, so, [&](const WorkspaceSamples& b) {
    samples.tried += b.tried;
    samples.exact_conditioning += b.exact_conditioning;
    for (int r = 0; r < kRejectionKinds; ++r) samples.rejected[static_cast<std::size_t>(r)] += b.rejected[static_cast<std::size_t>(r)];
    csv.append(csvRows(b));
    for (std::size_t k = 0; k < b.size(); ++k, ++reachable) {
      const Vec3& p = b.samples[k].pose.p_BP_B;
      hull_acc.add(p);
      if (reachable % alpha_stride == 0) {
        alpha_pts.push_back(p);
        if (alpha_pts.size() >= kAlphaPoints) {
          std::size_t keep = 0;
          for (std::size_t q = 0; q < alpha_pts.size(); q += 2) alpha_pts[keep++] = alpha_pts[q];
          alpha_pts.resize(keep);
          alpha_stride *= 2;
        }
      }
      for (int l = 0; l < b.loads; ++l)
        for (int i = 0; i < 6; ++i) {
          const double t = std::abs(b.torque(k, l)(i));
          peak_per_load[static_cast<std::size_t>(l)] = std::max(peak_per_load[static_cast<std::size_t>(l)], t);
          if (t > peak) {
            peak = t;
            peak_pose = b.samples[k].pose;
            have_peak = true;
            peak_load = l;
            peak_leg = i;
          }
        }
    }
  });
  SampleOptions co = so;
  co.constant_orientation = true;
  co.progress = nullptr;
  HullAccumulator constant_acc;
  long long constant_reachable = 0;
  streamWorkspace(platform, ws, co, [&](const WorkspaceSamples& b) {
    for (const auto& smp : b.samples) constant_acc.add(smp.pose.p_BP_B);
    constant_reachable += static_cast<long long>(b.size());
  });
  progress.finish();

  const HullResult hull = hull_acc.hull();
  const AlphaShapeResult alpha = alphaShape(alpha_pts);
  const HullResult chull = constant_acc.hull();
  const TaskCheck task = checkTaskWorkspace(platform, ws);
  const double reachable_fraction = samples.tried > 0 ? static_cast<double>(reachable) / samples.tried : 0.0;

  Json per_load = Json::array();
  for (int l = 0; l < samples.loads; ++l)
    per_load.push_back({{"payload", platform.loads[static_cast<std::size_t>(l)].name},
                        {"columns_suffix", columnSuffix(l)},
                        {"peak_gravity_torque_Nm", peak_per_load[static_cast<std::size_t>(l)]}});

  Json s;
  s["design"] = platform.name;
  s["sampler"] = so.halton ? "halton" : "random";
  s["seed"] = so.seed;
  s["samples_tried"] = samples.tried;
  s["samples_reachable"] = reachable;
  s["reachable_fraction"] = reachable_fraction;
  Json rej;
  for (int r = 0; r < kRejectionKinds; ++r) rej[toString(static_cast<Rejection>(r))] = samples.rejected[static_cast<std::size_t>(r)];
  s["rejected"] = rej;
  s["hull_volume_m3"] = hull.volume_m3;
  s["alpha_volume_m3"] = alpha.volume_m3;
  s["alpha_squared_radius_m2"] = alpha.alpha;
  s["alpha_shape_points"] = alpha_pts.size();
  s["constant_orientation_hull_volume_m3"] = chull.volume_m3;
  s["constant_orientation_samples_reachable"] = constant_reachable;
  s["peak_gravity_torque_Nm"] = peak;
  if (have_peak) {
    const Pose& x = peak_pose;
    s["peak_pose"] = {{"position_m", vec(x.p_BP_B)}, {"rpy_rad", vec(rpyFromRotation(x.R_BP))},
                      {"leg", peak_leg + 1}, {"payload", platform.loads[static_cast<std::size_t>(peak_load)].name}};
  } else {
    s["peak_pose"] = nullptr;
  }
  s["payloads"] = per_load;
  if (ws.task) {
    s["task_workspace_inside"] = task.inside;
    Json f = Json::array();
    for (const auto& t : task.failures)
      f.push_back({{"pose", t.label}, {"position_offset_m", vec(t.position_offset_m)},
                   {"rpy_offset_rad", vec(t.rpy_offset_rad)}, {"reason", t.reason}, {"message", t.message}});
    s["task_workspace_poses_checked"] = task.poses_checked;
    s["task_workspace_failures"] = f;
  } else {
    s["task_workspace_inside"] = nullptr;
  }
  s["files"] = {{"samples", "samples.csv"}, {"hull", "hull.off"}, {"alpha_shape", "alpha.off"}};
  s["csv_orientation"] = "roll_rad, pitch_rad, yaw_rad of the platform frame in the base frame, R = Rz(yaw) Ry(pitch) Rx(roll)";

  if (tooLittleReachable(o.design_path, reachable, samples.tried, o.strict, err)) return kExitBadInput;  // nothing committed
  csv.commit();
  target.write("hull.off", toOff(hull.mesh));
  target.write("alpha.off", toOff(alpha.mesh));
  target.write("summary.json", s.dump(2) + "\n");

  if (o.json) {
    out << s.dump(2) << "\n";
  } else {
    out << fmt::format("counterpoise workspace: {} ({} sampler, seed {})\n", platform.name, so.halton ? "halton" : "random", so.seed);
    out << fmt::format("reachable: {} of {} samples ({:.1f} %)\n", reachable, samples.tried, 100 * reachable_fraction);
    out << "rejected:";
    for (int r = 0; r < kRejectionKinds; ++r)
      out << fmt::format(" {} {}", toString(static_cast<Rejection>(r)), samples.rejected[static_cast<std::size_t>(r)]);
    out << "\n";
    const double L3 = std::pow(spec.units.length_m, 3);
    // In the design's unit as well, when it is not m (a litre for m: 1e-3 m^3).
    out << (spec.units.length_m == 1.0 ? fmt::format("convex hull volume: {:.6g} m^3 ({:.6g} L)\n", hull.volume_m3, 1e3 * hull.volume_m3)
                                       : fmt::format("convex hull volume: {:.6g} m^3 ({:.6g} {}^3)\n", hull.volume_m3, hull.volume_m3 / L3, spec.units.length_name));
    out << fmt::format("alpha shape volume: {:.6g} m^3 ({:.1f} % of the hull)\n", alpha.volume_m3,
                       hull.volume_m3 > 0 ? 100 * alpha.volume_m3 / hull.volume_m3 : 0.0);
    out << fmt::format("constant-orientation hull volume (home orientation): {:.6g} m^3\n", chull.volume_m3);
    // A sample maximum only: the worst case lies on the workspace limits, which samples rarely hit.
    out << fmt::format("peak gravity torque over the samples: {:.6g} N m (sampled, so it can read low; optimise --strategy none searches the "
                       "true worst case)\n", peak);
    if (ws.task) {
      out << fmt::format("task workspace: {} ({} poses checked)\n", task.inside ? "inside" : "NOT inside", task.poses_checked);
      for (const auto& t : task.failures) out << "  " << t.label << ": " << t.message << "\n";
    }
    out << "wrote " << target.path() << "/{samples.csv, hull.off, alpha.off, summary.json}\n";
  }
  return kExitOk;
}

}  // namespace counterpoise
