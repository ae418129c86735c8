#include "test_support.hpp"

#include <random>

namespace counterpoise::test {

std::string repoPath(const std::string& relative) { return std::string(COUNTERPOISE_SOURCE_DIR) + "/" + relative; }

Platform loadPlatform(const std::string& relative) { return buildPlatform(loadDesignFile(repoPath(relative))); }

std::vector<Pose> randomReachablePoses(const Platform& m, int count, unsigned seed, double max_offset_m,
                                       double max_angle_rad, double max_condition) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Pose> out;
  PoseData d;
  for (int tries = 0; static_cast<int>(out.size()) < count && tries < count * 1000; ++tries) {
    const Vec3 dp(u(rng) * max_offset_m, u(rng) * max_offset_m, u(rng) * max_offset_m);
    const Vec3 rpy(u(rng) * max_angle_rad, u(rng) * max_angle_rad, u(rng) * max_angle_rad);
    const Pose x = poseFromOffset(m, dp, rpy);
    if (!inverseKinematics(m, x, d).ok()) continue;
    if (!(jacobianConditioning(m, d).condition_number < max_condition)) continue;
    out.push_back(x);
  }
  return out;
}

double potentialEnergy(const DesignSpec& spec, int load, const Vec6& theta, const Pose& pose) {
  // Straight from the spec: every mass at its own centre, V = -sum m g . x.
  const Vec3 g = spec.gravity_B;
  double V = 0;
  for (int i = 0; i < kLegs; ++i) {
    const BaseLegSpec& L = spec.base[i];
    const Vec3 w = L.axis_B.cross(L.crank_zero_B);
    const Vec3 e = std::cos(theta(i)) * L.crank_zero_B + std::sin(theta(i)) * w;
    const Vec3 crank_com = L.p_BO_B + spec.crank.com_distance_m * e;
    const Vec3 tip = L.p_BO_B + spec.crank.length_m * e;
    const Vec3 joint = pose.p_BP_B + pose.R_BP * spec.platform.p_PS_P[i];
    const Vec3 rod_com = tip + spec.rod.com_fraction * (joint - tip);
    V -= spec.crank.mass_kg * g.dot(crank_com) + spec.rod.mass_kg * g.dot(rod_com);
  }
  const PayloadSpec& pl = spec.platform.payloads[static_cast<std::size_t>(load)];
  V -= spec.platform.mass_kg * g.dot(pose.p_BP_B + pose.R_BP * spec.platform.com_P);
  V -= pl.mass_kg * g.dot(pose.p_BP_B + pose.R_BP * pl.com_P);
  return V;
}

Pose applyTwist(const Pose& x, const Vec6& t) {
  Pose y = x;
  y.p_BP_B += t.head<3>();
  const double a = t.tail<3>().norm();
  if (a > 0) y.R_BP = Eigen::AngleAxisd(a, t.tail<3>() / a).toRotationMatrix() * x.R_BP;
  return y;
}

std::vector<std::string> csvFields(const std::string& line) {
  std::vector<std::string> f;
  std::string cell;
  bool quoted = false;
  for (char ch : line) {
    if (ch == '"') quoted = !quoted;
    else if (ch == ',' && !quoted) f.push_back(cell), cell.clear();
    else cell += ch;
  }
  f.push_back(cell);
  return f;
}

}  // namespace counterpoise::test
