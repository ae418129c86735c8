#include "counterpoise/kinematics/reachability.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>

namespace counterpoise {

const char* toString(Rejection r) {
  switch (r) {
    case Rejection::RodCannotReach: return "rod_cannot_reach";
    case Rejection::CrankLimit: return "crank_limit";
    case Rejection::CrankJointCone: return "crank_joint_cone";
    case Rejection::PlatformJointCone: return "platform_joint_cone";
    case Rejection::NearSingular: return "near_singular";
    case Rejection::Collision: return "collision";
  }
  return "unknown";
}

Rejection fromLegFailure(LegFailure f) {
  switch (f) {
    case LegFailure::CrankLimit: return Rejection::CrankLimit;
    case LegFailure::CrankJointCone: return Rejection::CrankJointCone;
    case LegFailure::PlatformJointCone: return Rejection::PlatformJointCone;
    default: return Rejection::RodCannotReach;
  }
}

namespace {

// Whether B - shift I is positive definite (a Cholesky factorisation succeeds).
bool positiveDefiniteAfter(const Mat6& B, double shift) {
  const Eigen::LLT<Mat6> llt(B - shift * Mat6::Identity());
  return llt.info() == Eigen::Success;
}

}  // namespace

// Screened first, as the batched path does (batch.hpp's header): with B = M^T M and
// lambda_max(B)^2 <= ||B^2||_F <= sqrt(6) lambda_max(B)^2, kappa <= kmax holds when
// B - (U^2 / kmax^2) I is positive definite and fails when B - (L^2 / kmax^2) I is not, U^2 and
// L^2 the bounds on lambda_max; the minimum singular value alike with smin^2. Each test keeps a
// relative margin of 1e-6 against rounding in B, and what the screen cannot decide goes to the SVD,
// so the decision is the exact one (tests/test_kinematics.cpp compares them).
bool withinSingularityMargin(const Platform& m, const PoseData& data) {
  constexpr double kMargin = 1e-6;
  const Mat6 M = dimensionlessInverseJacobian(m, data);
  if (!M.allFinite()) return false;
  const Mat6 B = M.transpose() * M;
  const double F = (B * B).norm();
  const double hi = std::sqrt(F), lo = std::sqrt(F / std::sqrt(6.0));  // bounds on lambda_max(B)
  bool decided = true, pass = true;
  const double kmax = m.margin.max_condition_number;
  if (std::isfinite(kmax)) {
    const double k2 = kmax * kmax;
    if (positiveDefiniteAfter(B, hi / k2 * (1 + kMargin))) {
    } else if (!positiveDefiniteAfter(B, lo / k2 * (1 - kMargin))) {
      return false;
    } else {
      decided = false;
    }
  }
  if (m.margin.min_singular_value) {
    const double s2 = *m.margin.min_singular_value * *m.margin.min_singular_value;
    if (positiveDefiniteAfter(B, s2 * (1 + kMargin))) {
    } else if (!positiveDefiniteAfter(B, s2 * (1 - kMargin))) {
      return false;
    } else {
      decided = false;
    }
  }
  if (decided) return pass;
  return withinSingularityMarginExact(m, data);
}

bool withinSingularityMarginExact(const Platform& m, const PoseData& data) {
  const JacobianConditioning c = jacobianConditioning(m, data);
  if (!(c.condition_number <= m.margin.max_condition_number)) return false;
  if (m.margin.min_singular_value && !(c.min_singular_value >= *m.margin.min_singular_value)) return false;
  return true;
}

double segmentDistance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a <= 1e-300 && e <= 1e-300) return r.norm();
  if (a <= 1e-300) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-300) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), den = a * e - b * b;
      s = den > 0 ? std::clamp((b * f - c * e) / den, 0.0, 1.0) : 0.0;  // parallel: any s, take 0
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return (p0 + s * d1 - (q0 + t * d2)).norm();
}

CollisionHit findCollision(const Platform& m, const std::array<Vec3, kLegs>& O, const std::array<Vec3, kLegs>& C,
                           const std::array<Vec3, kLegs>& S) {
  CollisionHit h;
  if (m.check_rod_rod)
    for (int i = 0; i < kLegs; ++i)
      for (int k = i + 1; k < kLegs; ++k) {
        const double dist = segmentDistance(C[static_cast<std::size_t>(i)], S[static_cast<std::size_t>(i)], C[static_cast<std::size_t>(k)], S[static_cast<std::size_t>(k)]);
        if (dist < m.rod_diameter_m) return {true, false, i, k, dist, m.rod_diameter_m};
      }
  if (m.check_rod_crank) {
    const double lim = 0.5 * (m.rod_diameter_m + m.crank_width_m);
    for (int i = 0; i < kLegs; ++i)
      for (int j = 0; j < kLegs; ++j) {
        if (j == i) continue;
        const double dist = segmentDistance(C[static_cast<std::size_t>(i)], S[static_cast<std::size_t>(i)], O[static_cast<std::size_t>(j)], C[static_cast<std::size_t>(j)]);
        if (dist < lim) return {true, true, i, j, dist, lim};
      }
  }
  return h;
}

CollisionHit findCollision(const Platform& m, const PoseData& data) {
  std::array<Vec3, kLegs> O, C, S;
  for (int i = 0; i < kLegs; ++i) {
    O[static_cast<std::size_t>(i)] = m.legs[static_cast<std::size_t>(i)].p_BO_B;
    C[static_cast<std::size_t>(i)] = data.legs[static_cast<std::size_t>(i)].p_BC_B;
    S[static_cast<std::size_t>(i)] = data.legs[static_cast<std::size_t>(i)].p_BS_B;
  }
  return findCollision(m, O, C, S);
}

PoseVerdict classifyPose(const Platform& m, const Pose& pose, PoseData& data) {
  PoseVerdict v;
  const IkStatus st = inverseKinematics(m, pose, data);
  if (!st.ok()) {
    v.reason = fromLegFailure(st.reason);
    v.leg = st.leg;
    return v;
  }
  if (m.check_rod_rod || m.check_rod_crank) {
    const CollisionHit h = findCollision(m, data);
    if (h.hit) {
      v.reason = Rejection::Collision;
      v.leg = h.leg;
      return v;
    }
  }
  if (!withinSingularityMargin(m, data)) {
    v.reason = Rejection::NearSingular;
    return v;
  }
  v.reachable = true;
  return v;
}

PoseVerdict describePose(const Platform& m, const Pose& pose) {
  PoseData d;
  PoseVerdict v = classifyPose(m, pose, d);
  if (v.reachable) {
    v.message = "reachable";
  } else if (v.reason == Rejection::NearSingular) {
    const JacobianConditioning c = jacobianConditioning(m, d);
    char buf[320];
    if (m.margin.min_singular_value && !std::isfinite(m.margin.max_condition_number))
      std::snprintf(buf, sizeof buf, "near-singular: smallest singular value %.4g (limit %.4g), Jacobian condition number %.4g",
                    c.min_singular_value, *m.margin.min_singular_value, c.condition_number);
    else if (m.margin.min_singular_value)
      std::snprintf(buf, sizeof buf,
                    "near-singular: Jacobian condition number %.4g (limit %.4g), smallest singular value %.4g (limit %.4g)",
                    c.condition_number, m.margin.max_condition_number, c.min_singular_value, *m.margin.min_singular_value);
    else
      std::snprintf(buf, sizeof buf, "near-singular: Jacobian condition number %.4g (limit %.4g%s), smallest singular value %.4g",
                    c.condition_number, m.margin.max_condition_number,
                    m.margin.from_design ? "" : ", the default when the design gives no singularity_margin",
                    c.min_singular_value);
    v.message = buf;
  } else if (v.reason == Rejection::Collision) {
    const CollisionHit h = findCollision(m, d);
    const double L = m.units.length_m;
    char buf[320];
    if (h.with_crank)
      std::snprintf(buf, sizeof buf, "collision: rod %d passes %.4g %s from the axis of crank %d (rod radius plus crank half-width %.4g %s)", h.leg + 1,
                    h.distance_m / L, m.units.length_name.c_str(), h.other + 1, h.limit_m / L, m.units.length_name.c_str());
    else
      std::snprintf(buf, sizeof buf, "collision: rods %d and %d come within %.4g %s of each other's axis (rod diameter %.4g %s)", h.leg + 1, h.other + 1,
                    h.distance_m / L, m.units.length_name.c_str(), h.limit_m / L, m.units.length_name.c_str());
    v.message = buf;
  } else {
    v.message = inverseKinematics(m, pose, d).message(m);
  }
  return v;
}

}  // namespace counterpoise
