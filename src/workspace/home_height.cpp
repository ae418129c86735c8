#include "counterpoise/workspace/home_height.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "counterpoise/design/errors.hpp"
#include "counterpoise/kinematics/reachability.hpp"

namespace counterpoise {

namespace {

// The design with its home moved to height z, or false when that home is not a valid design
// (unreachable, outside the crank limits or a joint limit, singular).
bool platformAt(const DesignSpec& spec, double z, Platform& out) {
  DesignSpec s = spec;
  s.home.p_BP_B.z() = z;
  try {
    out = buildPlatform(s);
    return true;
  } catch (const InputError&) {
    return false;
  }
}

}  // namespace

HomeHeightReport suggestHomeHeight(const DesignSpec& spec, int draws, int heights, unsigned seed) {
  HomeHeightReport r;
  r.design_z_m = spec.home.p_BP_B.z();
  r.draws = draws;
  r.seed = seed;
  // Crank at 0: tip C = O + l u. |p + R s - C| = L with p = (x, y, z): z = C_z - (R s)_z + sqrt(L^2 - |h|^2),
  // h the horizontal part of p + R s - C.
  const Eigen::Matrix3d R = rotationFromRpy(spec.home.rpy_rad);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, sum = 0;
  bool all = true;
  for (int i = 0; i < kLegs; ++i) {
    const BaseLegSpec& b = spec.base[static_cast<std::size_t>(i)];
    const Eigen::Vector3d C = b.p_BO_B + spec.crank.length_m * b.crank_zero_B;
    const Eigen::Vector3d Rs = R * spec.platform.p_PS_P[static_cast<std::size_t>(i)];
    const Eigen::Vector2d h(spec.home.p_BP_B.x() + Rs.x() - C.x(), spec.home.p_BP_B.y() + Rs.y() - C.y());
    const double L = spec.rod.length_m[static_cast<std::size_t>(i)], d2 = L * L - h.squaredNorm();
    double& z = r.zero_crank_z_m[static_cast<std::size_t>(i)];
    z = d2 >= 0 ? C.z() - Rs.z() + std::sqrt(d2) : std::numeric_limits<double>::quiet_NaN();
    all = all && d2 >= 0;
    if (d2 >= 0) {
      lo = std::min(lo, z);
      hi = std::max(hi, z);
      sum += z;
    }
  }
  r.zero_within_crank_limits = spec.crank.min_angle_rad <= 0 && 0 <= spec.crank.max_angle_rad;
  if (all) {
    r.zero_crank_spread_m = hi - lo;
    r.zero_crank_min_m = lo;
    r.zero_crank_max_m = hi;
    r.zero_crank_common = r.zero_crank_spread_m <= 1e-9;
    r.zero_crank_z_mean_m = sum / kLegs;
  }
  // The reachable band of heights, by stepping out from a valid start and bisecting the edges.
  Platform p;
  double start = all && platformAt(spec, r.zero_crank_z_mean_m, p) ? r.zero_crank_z_mean_m : r.design_z_m;
  if (!platformAt(spec, start, p)) return r;  // the design's own home is invalid: buildPlatform says why
  const double step = 0.02 * (spec.rod.length_m[0] + spec.crank.length_m);
  auto edge = [&](double dir) {
    double ok = start, bad = start;
    for (int k = 1; k <= 400; ++k) {
      bad = start + dir * step * k;
      if (!platformAt(spec, bad, p)) break;
      ok = bad;
    }
    for (int it = 0; it < 50; ++it) {
      const double mid = 0.5 * (ok + bad);
      (platformAt(spec, mid, p) ? ok : bad) = mid;
    }
    return ok;
  };
  r.reach_lo_m = edge(-1);
  r.reach_hi_m = edge(+1);
  if (!spec.workspace) return r;  // no box to compare
  const WorkspaceSpec& ws = *spec.workspace;
  // Common draws: offsets uniform in the box of workspace coordinates (tilt cone: uniform in the
  // disc of tilt vectors), the same at every height.
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Vec6> offsets;
  offsets.reserve(static_cast<std::size_t>(draws));
  while (static_cast<int>(offsets.size()) < draws) {
    Vec6 c;
    for (int k = 0; k < 3; ++k) c(k) = ws.position_m[static_cast<std::size_t>(k)].lo + u(rng) * (ws.position_m[static_cast<std::size_t>(k)].hi - ws.position_m[static_cast<std::size_t>(k)].lo);
    if (ws.orientation_kind == OrientationLimitKind::RpyBox) {
      for (int k = 0; k < 3; ++k) c(3 + k) = ws.rpy_rad[static_cast<std::size_t>(k)].lo + u(rng) * (ws.rpy_rad[static_cast<std::size_t>(k)].hi - ws.rpy_rad[static_cast<std::size_t>(k)].lo);
    } else {
      c(3) = ws.max_tilt_rad * (2 * u(rng) - 1);
      c(4) = ws.max_tilt_rad * (2 * u(rng) - 1);
      c(5) = ws.yaw_rad.lo + u(rng) * (ws.yaw_rad.hi - ws.yaw_rad.lo);
      if (c(3) * c(3) + c(4) * c(4) > ws.max_tilt_rad * ws.max_tilt_rad) continue;
    }
    offsets.push_back(c);
  }
  auto fraction = [&](double z) {
    Platform m;
    if (!platformAt(spec, z, m)) return 0.0;
    int ok = 0;
    PoseData d;
    for (const Vec6& c : offsets) ok += classifyPose(m, poseFromWorkspaceCoordinates(m, ws, c), d).reachable ? 1 : 0;
    return static_cast<double>(ok) / static_cast<double>(std::max(1, draws));
  };
  for (int k = 0; k < heights; ++k) {
    const double z = heights == 1 ? 0.5 * (r.reach_lo_m + r.reach_hi_m) : r.reach_lo_m + (r.reach_hi_m - r.reach_lo_m) * k / (heights - 1);
    r.scan.push_back({z, fraction(z)});
  }
  // The best; ties go to the height nearest the middle of the band (more margin either way).
  const double mid = 0.5 * (r.reach_lo_m + r.reach_hi_m);
  for (const HomeHeightCandidate& c : r.scan)
    if (c.reachable_fraction > r.best_fraction || (c.reachable_fraction == r.best_fraction && std::abs(c.z_m - mid) < std::abs(r.best_z_m - mid))) {
      r.best_fraction = c.reachable_fraction;
      r.best_z_m = c.z_m;
    }
  r.design_fraction = fraction(r.design_z_m);
  return r;
}

}  // namespace counterpoise
