#pragma once
// The reachability rule, one for every command (torque, workspace, optimise, the peak search,
// dynamics): inverse kinematics on the design's branch, the crank angle limits, the spherical
// joints' cones, and the singularity margin (the design's workspace.singularity_margin, or
// SingularityMargin's default). docs/workspace.md describes it.
#include <string>

#include "counterpoise/kinematics/kinematics.hpp"

namespace counterpoise {

// Why a pose is not reachable. The first four mirror LegFailure.
enum class Rejection : int { RodCannotReach = 0, CrankLimit, CrankJointCone, PlatformJointCone, NearSingular, Collision };
constexpr int kRejectionKinds = 6;
const char* toString(Rejection r);
Rejection fromLegFailure(LegFailure f);

struct PoseVerdict {
  bool reachable = false;
  Rejection reason = Rejection::RodCannotReach;
  int leg = -1;         // 0-based, -1 when the reason is not a single leg's (near-singular)
  std::string message;  // filled only by describePose()
};

// Whether a solved pose lies within the platform's singularity margin: the exact decision on the
// singular values of the dimensionless inverse Jacobian (jacobianConditioning()), screened by
// Cholesky tests so that the SVD runs only near the threshold.
bool withinSingularityMargin(const Platform& model, const PoseData& data);
// The same decision by the SVD alone (the reference for the screen).
bool withinSingularityMarginExact(const Platform& model, const PoseData& data);

// Minimum distance between segments [p0, p1] and [q0, q1] (Ericson, Real-Time Collision
// Detection, 5.1.9: the closest points by clamped parameters).
double segmentDistance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1);

// The collision rule on solved legs: pivots O, crank tips C and platform joints S. Rod i is the
// capsule [C_i, S_i] of the rod diameter; crank j the capsule [O_j, C_j] of the crank width. A
// pair collides when its axes come closer than the sum of the radii: rods i < k, and rod i against
// crank j != i (rod i is joined to its own crank's tip). The first hit by leg order.
struct CollisionHit {
  bool hit = false;
  bool with_crank = false;  // rod `leg` against crank `other`, else rods `leg` and `other`
  int leg = -1, other = -1;
  double distance_m = 0, limit_m = 0;
};
CollisionHit findCollision(const Platform& model, const std::array<Vec3, kLegs>& O, const std::array<Vec3, kLegs>& C,
                           const std::array<Vec3, kLegs>& S);
CollisionHit findCollision(const Platform& model, const PoseData& data);

// Classification of one pose; on success `data` holds the solved pose.
PoseVerdict classifyPose(const Platform& model, const Pose& pose, PoseData& data);
// Same, with a human sentence in `message`.
PoseVerdict describePose(const Platform& model, const Pose& pose);

}  // namespace counterpoise
