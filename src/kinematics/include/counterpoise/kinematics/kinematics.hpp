#pragma once
// Inverse and forward kinematics of a 6-RSS platform, and its Jacobians.
// Free functions over the constant Platform and per-pose PoseData (Pinocchio style); nothing here
// allocates.
#include <array>
#include <cmath>
#include <string>

#include "counterpoise/kinematics/leg_ik.hpp"
#include "counterpoise/model/platform.hpp"

namespace counterpoise {

enum class LegFailure { None, RodCannotReach, CrankLimit, CrankJointCone, PlatformJointCone };
const char* toString(LegFailure f);

using LegData = LegDataT<double>;

// Scratch and results for one pose.
struct PoseData {
  std::array<LegData, kLegs> legs;
  // Loop closure r_i . (v + w x q_i) = (l r_i . de_i) theta_dot_i, i.e. J_x * twist = diag(J_theta) * theta_dot,
  // with twist = (v of the platform origin, angular velocity), both in B.
  Mat6 J_x = Mat6::Zero();
  Vec6 J_theta = Vec6::Zero();
};

struct IkStatus {
  LegFailure reason = LegFailure::None;
  int leg = -1;        // 0-based leg that failed
  double value = 0;    // the offending quantity (see message())
  double limit = 0;
  bool pin = false;    // a cone failure at a pin joint: value and limit are tilts from the pin's normal plane
  bool ok() const { return reason == LegFailure::None; }
  // Human sentence, legs numbered from 1; lengths and angles in the model's display units.
  std::string message(const Platform& model) const;
};

// Closed-form inverse kinematics, leg by leg: A cos(theta) + B sin(theta) = K with
// A = d.u, B = d.w, K = (|d|^2 + l^2 - L^2) / (2 l), d = joint - pivot (algebraic, no trig in the solve).
// Fills `data` (legs and Jacobians) and checks crank limits and joint cones. The first failing
// leg is reported.
IkStatus inverseKinematics(const Platform& model, const Pose& pose, PoseData& data);

// Same, without the crank-limit and cone checks (for analysis beyond the limits).
IkStatus inverseKinematicsUnchecked(const Platform& model, const Pose& pose, PoseData& data);

Vec6 crankAngles(const PoseData& data);

// The inverse Jacobian J_inv = diag(J_theta)^-1 J_x maps the twist to crank rates.
Mat6 inverseJacobian(const PoseData& data);
// The forward Jacobian J = J_x^-1 diag(J_theta) maps crank rates to the twist.
Mat6 forwardJacobian(const PoseData& data);

// Condition number (2-norm) of the dimensionless inverse Jacobian
// diag(1 / (r_hat . de)) [r_hat^T, (q x r_hat)^T / L_c], L_c = characteristic length of the platform.
// Infinity at a singular pose.
struct JacobianConditioning {
  double condition_number;
  double min_singular_value;
  double max_singular_value;
};
JacobianConditioning jacobianConditioning(const Platform& model, const PoseData& data);
// That dimensionless inverse Jacobian itself (non-finite entries at a singular pose).
Mat6 dimensionlessInverseJacobian(const Platform& model, const PoseData& data);

enum class FkStatus { Converged, NoConvergence, Singular, WrongBranch };
const char* toString(FkStatus s);

struct FkOptions {
  int max_iterations = 60;
  double tolerance_m = 1e-13;  // on every leg's closure residual
};

struct FkResult {
  FkStatus status = FkStatus::NoConvergence;
  Pose pose;
  int iterations = 0;
  double residual_m = 0;  // max |rod length - L| at the end
  bool ok() const { return status == FkStatus::Converged; }
};

// Newton iteration on the six closure equations |S_i - C_i(theta_i)| = L_i, from `guess`.
// When the guess is itself a configuration (its inverse kinematics succeeds), the crank angles are
// moved from the guess's to the target's by continuation, and every sub-step must converge
// without trust-region clipping and keep the sign of det J_x: the answer is then the configuration
// connected to the guess, never another assembly mode. Otherwise plain damped Newton is used.
// Either way, a result on another IK branch of any leg is reported as WrongBranch, and
// non-convergence or a singular Jacobian as such; nothing fails silently.
FkResult forwardKinematics(const Platform& model, const Vec6& theta_rad, const Pose& guess,
                           const FkOptions& options = {});

// The validated model: assemblePlatform() plus home reachability on the chosen branch within the
// crank limits, and the cone axes (rod directions at home). Throws InputError (file, JSON path).
Platform buildPlatform(const DesignSpec& spec);

}  // namespace counterpoise
