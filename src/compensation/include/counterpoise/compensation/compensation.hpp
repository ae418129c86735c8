#pragma once
// Compensation elements: springs and counterweights whose torques follow from their potential
// energy. tau_c is the torque motor i must add for the element (dV_element / dtheta_i), so the motor
// torque is tau_gravity + tau_c and a good element makes tau_c oppose gravity.
//   torsion spring at the shaft:  V = k (theta - theta0)^2 / 2            -> tau = k (theta - theta0)
//   extension spring, base anchor A to crank point Q(theta), length l = |Q - A|:
//                                 V = T0 (l - l0) + k (l - l0)^2 / 2   -> tau = (T0 + k (l - l0)) dl/dtheta
//   counterweight on the crank:   V = -m g . X(theta)                  -> tau = -m g . dX/dtheta
//   central spring, anchor A below the platform to a point X on it: force F along A->X (gas springs
//   push, extension springs pull) enters the exact statics as an external wrench on the platform.
//   pulley (hanging counterweight): a cable from X over a pulley at A above the platform to a mass
//   m; V = m |g| l + const, so a constant pull m |g| along X->A, the central wrench with k = 0.
// Parameters are typed per element (design/spec.hpp: TorsionParamsT ...); the physics below is
// templated on the scalar so the optimiser and the peak search differentiate it automatically.
#include <optional>
#include <string>
#include <vector>

#include "counterpoise/design/spec.hpp"
#include "counterpoise/kinematics/leg_ik.hpp"
#include "counterpoise/statics/statics.hpp"

namespace counterpoise {

enum class ElementKind : int { Torsion = 0, Extension, Counterweight, Central, Pulley };
constexpr int kElementKinds = 5;
// The central spring and the pulley act on the platform through one slot (CompensationModel::central):
// a strategy has at most one of them.
inline bool onPlatform(ElementKind k) { return k == ElementKind::Central || k == ElementKind::Pulley; }
const char* elementKey(ElementKind k);   // design-file key: "torsion_spring", ...
const char* elementWord(ElementKind k);  // strategy word: "torsion", ...

struct Strategy {
  bool torsion = false, extension = false, counterweight = false, central = false, pulley = false;
  bool has(ElementKind k) const;
  void set(ElementKind k, bool on);
  bool none() const { return !torsion && !extension && !counterweight && !central && !pulley; }
  int count() const;
  // Every element of `other` is in this strategy.
  bool contains(const Strategy& other) const;
  bool operator==(const Strategy& o) const { return name() == o.name(); }
  std::string name() const;  // "none" or e.g. "torsion+counterweight"
};
// "none", "torsion", "extension", "counterweight", "central", or a '+'-joined combination.
bool parseStrategy(const std::string& text, Strategy& out, std::string& error);

// ---- Element physics ----------------------------------------------------------------------------

template <class T>
T torsionTorque(const TorsionParamsT<T>& p, const T& theta) {
  return p.stiffness_Nm_per_rad * (theta - p.neutral_angle_rad);
}

// Extension spring length at crank angle theta; the geometry lies in the crank's plane (u, w).
template <class T>
T extensionLength(const ExtensionParamsT<T>& p, const T& theta) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T qa = p.attach_angle_rad + theta;
  const T du = p.attach_radius_m * cos(qa) - p.anchor_u_m, dw = p.attach_radius_m * sin(qa) - p.anchor_w_m;
  return sqrt(du * du + dw * dw);
}

// Tension T0 + k (l - l0).
template <class T>
T extensionForce(const ExtensionParamsT<T>& p, const T& theta) {
  return p.initial_tension_N + p.stiffness_N_per_m * (extensionLength(p, theta) - p.free_length_m);
}

// The torque from the attachment angle's cosine and sine, cq = cos(attach_angle + theta) and
// sq = sin(attach_angle + theta) (the pool's samples keep theta's, the addition formulas do the rest).
template <class T>
T extensionTorqueAt(const ExtensionParamsT<T>& p, const T& cq, const T& sq) {
  using std::sqrt;
  const T qu = p.attach_radius_m * cq, qw = p.attach_radius_m * sq;
  const T du = qu - p.anchor_u_m, dw = qw - p.anchor_w_m;
  const T l = sqrt(du * du + dw * dw);
  const T dl = (du * (-qw) + dw * qu) / l;  // d l / d theta, with dQ/dtheta = (-qw, qu)
  return (p.initial_tension_N + p.stiffness_N_per_m * (l - p.free_length_m)) * dl;
}

template <class T>
T extensionTorque(const ExtensionParamsT<T>& p, const T& theta) {
  using std::cos;
  using std::sin;
  const T qa = p.attach_angle_rad + theta;
  return extensionTorqueAt(p, T(cos(qa)), T(sin(qa)));
}

// X = P + r (cos(theta + gamma) u + sin(theta + gamma) w); g_u, g_w: gravity along u and w; ca, sa
// the cosine and sine of a = gamma + theta.
template <class T>
T counterweightTorqueAt(const CounterweightParamsT<T>& p, const T& ca, const T& sa, double g_u, double g_w) {
  return -p.mass_kg * p.arm_radius_m * (-sa * g_u + ca * g_w);
}

template <class T>
T counterweightTorque(const CounterweightParamsT<T>& p, const T& theta, double g_u, double g_w) {
  using std::cos;
  using std::sin;
  const T a = p.angle_offset_rad + theta;
  return counterweightTorqueAt(p, T(cos(a)), T(sin(a)), g_u, g_w);
}

template <class T>
struct CentralStateT {
  Eigen::Matrix<T, 6, 1> wrench;  // on the platform, about its origin, in B
  T length_m;
  T push_force_N;  // positive pushes the platform away from the anchor
};

// The central element's anchor (a pulley's wheel) in B: home origin + (anchor_x, anchor_y, -depth).
template <class T>
Vec3T<T> centralAnchor(const CentralParamsT<T>& p, const Pose& home) {
  return home.p_BP_B.template cast<T>() + Vec3T<T>(p.anchor_x_m, p.anchor_y_m, -p.anchor_depth_m);
}

// The central spring's length at home.
template <class T>
T centralHomeLength(const CentralParamsT<T>& p, const Pose& home) {
  using std::sqrt;
  const Vec3T<T> d = home.p_BP_B.template cast<T>() + home.R_BP.template cast<T>() * Vec3T<T>(p.attachment_x_m, p.attachment_y_m, p.attachment_z_m) -
                     centralAnchor(p, home);
  return sqrt(d.squaredNorm());
}

// The length at which the central spring's force is preload_N: the home length, or the spec's
// fixed reference_length_m (a catalogue gas spring's extended length, where its force F1 is given).
template <class T>
T centralReferenceLength(const CentralParamsT<T>& p, const CentralSpringSpec& cs, const Pose& home) {
  return cs.reference_length_m ? T(*cs.reference_length_m) : centralHomeLength(p, home);
}

// Anchor at centralAnchor (`depth` below the platform's home origin along -z_B), attachment in P. The force is
// preload_N at the reference length (centralReferenceLength).
// `lref` is centralReferenceLength(p, cs, home), which depends on the parameters alone: callers
// that evaluate many poses at one parameter set compute it once.
template <class T>
CentralStateT<T> centralState(const CentralParamsT<T>& p, const CentralSpringSpec& cs, const Vec3T<T>& p_BP_B, const Mat3T<T>& R_BP,
                              const Pose& home, const T& lref) {
  using std::sqrt;
  CentralStateT<T> st;
  const Vec3T<T> att(p.attachment_x_m, p.attachment_y_m, p.attachment_z_m);
  const Vec3T<T> arm = R_BP * att;
  const Vec3T<T> d = p_BP_B + arm - centralAnchor(p, home);
  st.length_m = sqrt(d.squaredNorm());
  st.push_force_N = cs.kind == CentralKind::GasSpring       ? T(p.preload_N + p.stiffness_N_per_m * (lref - st.length_m))
                     : cs.kind == CentralKind::HangingMass ? T(-p.preload_N)
                                                           : T(-(p.preload_N + p.stiffness_N_per_m * (st.length_m - lref)));
  const Vec3T<T> f = d * (st.push_force_N / st.length_m);
  st.wrench.template head<3>() = f;
  st.wrench.template tail<3>() = arm.cross(f);
  return st;
}

template <class T>
CentralStateT<T> centralState(const CentralParamsT<T>& p, const CentralSpringSpec& cs, const Vec3T<T>& p_BP_B, const Mat3T<T>& R_BP,
                              const Pose& home) {
  return centralState<T>(p, cs, p_BP_B, R_BP, home, centralReferenceLength(p, cs, home));
}

// ---- A strategy's parameters and its constant model -----------------------------------------

// One value of every parameter of a strategy: a set per sharing set for the crank elements (empty
// vectors for elements not in the strategy), one platform element (central spring or pulley).
struct CompensationParams {
  std::vector<TorsionParams> torsion;
  std::vector<ExtensionParams> extension;
  std::vector<CounterweightParams> counterweight;
  std::optional<CentralParams> central;
};

class CompensationModel {
 public:
  // Throws InputError when the design's compensation section lacks an element the strategy uses.
  CompensationModel(const Platform& platform, const DesignSpec& spec, const Strategy& strategy);

  const Platform& platform() const { return platform_; }
  const Strategy& strategy() const { return strategy_; }
  const std::string& file() const { return file_; }
  int sets() const { return sets_; }
  int setOfLeg(int leg) const { return sets_ == 1 ? 0 : sets_ == 3 ? leg / 2 : leg; }
  bool hasCrankElements() const { return strategy_.torsion || strategy_.extension || strategy_.counterweight; }
  // The platform element: the central spring or the pulley (a CentralSpringSpec of kind HangingMass).
  bool hasCentral() const { return strategy_.central || strategy_.pulley; }
  bool hasPulley() const { return strategy_.pulley; }
  const TorsionSpringSpec* torsion() const { return strategy_.torsion ? &*spec_.torsion : nullptr; }
  const ExtensionSpringSpec* extension() const { return strategy_.extension ? &*spec_.extension : nullptr; }
  const CounterweightSpec* counterweight() const { return strategy_.counterweight ? &*spec_.counterweight : nullptr; }
  const CentralSpringSpec* central() const {
    return strategy_.central ? &*spec_.central : strategy_.pulley ? &*spec_.pulley : nullptr;
  }
  ElementKind platformKind() const { return strategy_.pulley ? ElementKind::Pulley : ElementKind::Central; }
  const CompensationSpec& spec() const { return spec_; }
  double gravityAlongU(int leg) const { return g_u_[static_cast<std::size_t>(leg)]; }
  double gravityAlongW(int leg) const { return g_w_[static_cast<std::size_t>(leg)]; }

  // Sum of the crank-mounted elements' torques at leg `leg`, crank angle theta.
  template <class T>
  T crankTorqueT(int leg, const T& theta, const CompensationParams& p) const;
  double crankTorque(int leg, double theta, const CompensationParams& p) const { return crankTorqueT<double>(leg, theta, p); }
  CentralStateT<double> centralAt(const Pose& pose, const CompensationParams& p) const;

  // Motor torque contributions at a solved pose: crank elements plus the central wrench through
  // the exact statics.
  Vec6 torques(const PoseData& data, const Pose& pose, const CompensationParams& p) const;

  // Moving mass the strategy adds (counterweights and a pulley's hanging mass; springs are
  // massless here), and rotating inertia on the cranks (counterweights as point masses; the
  // hanging mass moves with its cable instead, which the dynamics layer models).
  double addedMovingMassKg(const CompensationParams& p) const;
  Vec6 addedInertiaKgm2(const CompensationParams& p) const;  // about each motor axis
  double hangingMassKg(const CompensationParams& p) const;   // the pulley's mass, 0 without one

  // Every parameter at its bound nearest to "does nothing" (no spring force, no counterweight
  // mass where the bounds allow), the others mid-range.
  CompensationParams neutral() const;
  // Installed values <-> parameters (throws InputError if the installed block does not match).
  CompensationParams fromInstalled(const CompensationValues& v) const;
  CompensationValues toInstalled(const CompensationParams& p) const;

 private:
  const Platform& platform_;
  CompensationSpec spec_;
  std::string file_;
  Strategy strategy_;
  int sets_ = 1;
  std::array<double, kLegs> g_u_{}, g_w_{};  // gravity along each crank's u and w
};

template <class T>
T CompensationModel::crankTorqueT(int leg, const T& theta, const CompensationParams& p) const {
  const std::size_t s = static_cast<std::size_t>(setOfLeg(leg));
  T tau = T(0.0);
  if (strategy_.torsion) {
    const TorsionParams& e = p.torsion[s];
    tau += torsionTorque(TorsionParamsT<T>{T(e.stiffness_Nm_per_rad), T(e.neutral_angle_rad)}, theta);
  }
  if (strategy_.extension) tau += extensionTorque(castParams<T, ExtensionParamsT>(p.extension[s]), theta);
  if (strategy_.counterweight) {
    const CounterweightParams& e = p.counterweight[s];
    tau += counterweightTorque(CounterweightParamsT<T>{T(e.mass_kg), T(e.arm_radius_m), T(e.angle_offset_rad)}, theta,
                               g_u_[static_cast<std::size_t>(leg)], g_w_[static_cast<std::size_t>(leg)]);
  }
  return tau;
}

// The compensation installed in a design (its compensation.installed block), if any.
struct InstalledCompensation {
  Strategy strategy;
  CompensationParams params;
};
// Returns false when the design installs nothing.
bool installedCompensation(const Platform& platform, const DesignSpec& spec, InstalledCompensation& out);

// Wrench -> motor torque map at a solved pose: tau = -diag(J_theta) J_x^-T W (exact statics).
Mat6 wrenchToTorque(const PoseData& data);

}  // namespace counterpoise
