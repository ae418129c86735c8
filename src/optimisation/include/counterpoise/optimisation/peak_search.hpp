#pragma once
// The peak search: local maximisation of a function of the pose over the reachable workspace,
// inside the workspace limits and the reachability rule (rod reach, crank limits, joint cones,
// singularity margin), from given starts.
//
// Method: a feasible-path SQP in the six workspace coordinates (workspace.hpp). Each step solves a
// small convex QP (primal active set) with the constraints linearised, a damped-BFGS model of the
// Lagrangian's curvature and a box trust region; a step that leaves the reachable set gets a
// second-order correction (a minimum-norm step back onto the active constraints) or a smaller
// region, so every accepted iterate is reachable (Nocedal & Wright, Numerical Optimization, 2nd
// ed., Algorithms 16.3 and 18.3, Procedure 18.2). The maxima typically sit on faces of the limit
// box with a crank at its angle limit; the active set walks along them.
//
// Derivatives of the objective and of every constraint with respect to the pose are exact, by
// automatic differentiation through the inverse kinematics and the statics (tests compare them
// with central differences).
#include <vector>

#include "counterpoise/compensation/compensation.hpp"
#include "counterpoise/workspace/workspace.hpp"

namespace counterpoise {

enum class SearchObjective {
  MotorTorque,    // sign * (gravity + compensation torque) of motor `leg`, payload case `load`
  CrankAngle,     // sign * theta of leg `leg`
  CentralLength,  // sign * the central spring's length
};

struct SearchTarget {
  SearchObjective kind = SearchObjective::MotorTorque;
  int leg = 0;
  int load = 0;
  double sign = 1;
};

struct SearchResult {
  SearchTarget target;
  bool ok = false;     // the start was reachable (the result is then at least the start)
  Vec6 coords = Vec6::Zero();
  Pose pose;
  double value = 0;    // the objective at `pose`
  double start_value = 0;
  int iterations = 0;
  int evaluations = 0;
  bool converged = false;
};

// Constraint values (>= 0 when satisfied) and the objective with their gradients at a pose.
struct SearchEvaluation {
  bool reachable = false;  // every rod reaches (else nothing below is meaningful)
  double value = 0;
  Vec6 gradient = Vec6::Zero();
  int constraints = 0;
  // 6 reach + 12 crank limits + up to 24 cone rows (pin joints give two per joint) + 2 margin.
  static constexpr int kMaxConstraints = 44;
  std::array<double, kMaxConstraints> g{};
  std::array<Vec6, kMaxConstraints> dg{};
};

class PeakSearch {
 public:
  // `model` and `params` may be null (gravity alone, no central spring).
  PeakSearch(const Platform& platform, const WorkspaceSpec& ws, const CompensationModel* model, const CompensationParams* params);

  // The objective and the constraints at coordinates c (nothing checked against the limits).
  SearchEvaluation evaluate(const SearchTarget& target, const Vec6& c) const;
  // Local maximisation from a reachable start inside the limits.
  SearchResult maximise(const SearchTarget& target, const Vec6& start) const;

  // The coordinate box of the workspace limits (the tilt cone's tilt vector lies in its square).
  const Vec6& lower() const { return lo_; }
  const Vec6& upper() const { return hi_; }

 private:
  const Platform& m_;
  const WorkspaceSpec& ws_;
  const CompensationModel* model_;
  const CompensationParams* params_;
  Vec6 lo_, hi_, scale_;
};

// The corners and edge midpoints of the workspace limits, each pulled back towards home along a
// straight line until the reachability rule holds: starts for the peak search where the maxima
// usually are (on the limits). Parameter-independent.
std::vector<Pose> boundaryStarts(const Platform& platform, const WorkspaceSpec& ws);

}  // namespace counterpoise
