#pragma once
// The minimax problem's rows (ifopt's constraint sets):
//   min t  s.t.  -t <= tau_g(sample, leg) + tau_c(p; sample, leg) <= t   (epigraph form),
//   and the elements' limits, which must hold everywhere in the workspace:
//     extension spring: l0 <= l(theta) <= l0 + max_extension at every crank angle the leg reaches,
//     torsion spring:   |theta - theta0| <= max_deflection, |k (theta - theta0)| <= max_torque there,
//     central spring:   stroke within [min, max] and its force never of the wrong sign, at every pose.
// Crank-element limits depend on the crank angle alone, so they are rows at crank angles spread over
// each leg's range in the workspace (ThetaPoints); torque and central rows are at poses (SamplePool).
// Each row has one definition (value and derivatives come from the same template), used by the
// exchange's violation scan, by Ipopt and by the LP.
#include <algorithm>
#include <array>
#include <map>
#include <utility>
#include <vector>

#include "counterpoise/optimisation/layout.hpp"
#include "counterpoise/workspace/workspace.hpp"

namespace counterpoise {

// One pose the optimiser holds rows for: a training sample or a pose the peak search found.
struct PoolSample {
  Pose pose;
  Vec6 theta_rad;
  Vec6 cos_theta, sin_theta;            // of theta_rad, for the crank elements' angle sums
  Vec6 gravity_max_Nm, gravity_min_Nm;  // over payload cases
  Mat6 wrench_to_torque;                // tau = map * W for a wrench W on the platform; filled only when needed
};

class SamplePool {
 public:
  SamplePool(const Platform& platform, bool wrench_map) : platform_(platform), wrench_map_(wrench_map) {}
  // A copy keeps room for the poses its owner's peak search adds (addPose) without moving it all.
  SamplePool(const SamplePool& o) : platform_(o.platform_), wrench_map_(o.wrench_map_) {
    reserve(o.samples_.size() + kAddedRoom);
    samples_.assign(o.samples_.begin(), o.samples_.end());
    for (std::size_t i = 0; i < static_cast<std::size_t>(kLegs); ++i) {
      theta_[i].assign(o.theta_[i].begin(), o.theta_[i].end());
      cos_[i].assign(o.cos_[i].begin(), o.cos_[i].end());
      sin_[i].assign(o.sin_[i].begin(), o.sin_[i].end());
    }
  }
  SamplePool(SamplePool&&) = default;
  static constexpr std::size_t kAddedRoom = 256;
  // Reachable workspace samples, through the batched statics.
  void addSamples(const WorkspaceSamples& samples);
  // One reachable pose (the peak search's); returns its index.
  int addPose(const Pose& pose);
  std::size_t size() const { return samples_.size(); }
  // Every k-th sample, k the least stride that keeps at most `at_most` (screening solves).
  SamplePool thinned(std::size_t at_most) const {
    SamplePool out(platform_, wrench_map_);
    const std::size_t k = std::max<std::size_t>(1, (samples_.size() + at_most - 1) / std::max<std::size_t>(1, at_most));
    for (std::size_t j = 0; j < samples_.size(); j += k) out.push(samples_[j]);
    return out;
  }
  const PoolSample& operator[](std::size_t k) const { return samples_[k]; }
  // The crank angles and their cosines and sines, leg by leg over the samples (for loops over
  // many samples that the compiler can vectorise).
  const double* thetaOfLeg(int leg) const { return theta_[static_cast<std::size_t>(leg)].data(); }
  const double* cosThetaOfLeg(int leg) const { return cos_[static_cast<std::size_t>(leg)].data(); }
  const double* sinThetaOfLeg(int leg) const { return sin_[static_cast<std::size_t>(leg)].data(); }
  bool hasWrenchMap() const { return wrench_map_; }

 private:
  const Platform& platform_;
  bool wrench_map_;
  std::vector<PoolSample> samples_;
  std::array<std::vector<double>, kLegs> theta_, cos_, sin_;  // samples_' own, by leg
  void reserve(std::size_t n) {
    samples_.reserve(n);
    for (int i = 0; i < kLegs; ++i)
      for (auto* v : {&theta_[static_cast<std::size_t>(i)], &cos_[static_cast<std::size_t>(i)], &sin_[static_cast<std::size_t>(i)]}) v->reserve(n);
  }
  void push(const PoolSample& p) {
    samples_.push_back(p);
    for (int i = 0; i < kLegs; ++i) {
      theta_[static_cast<std::size_t>(i)].push_back(p.theta_rad(i));
      cos_[static_cast<std::size_t>(i)].push_back(p.cos_theta(i));
      sin_[static_cast<std::size_t>(i)].push_back(p.sin_theta(i));
    }
  }
};

// Crank angles at which the crank-element limit rows are held, per leg: spread over the leg's
// range [lo, hi] in the workspace, plus any the exchange adds.
struct ThetaPoints {
  std::array<std::vector<double>, kLegs> theta_rad;
  std::array<std::pair<double, double>, kLegs> range_rad{};
};
// `per_leg` points spread evenly over each leg's range (ends included).
ThetaPoints spreadThetaPoints(const std::array<std::pair<double, double>, kLegs>& range, int per_leg);

enum class RowKind : int {
  TorqueUpper,  // t - (g_max + tau_c) >= 0                 at (sample, leg)
  TorqueLower,  // t + g_min + tau_c >= 0
  ExtensionAboveFree,  // l - l0 >= 0                        at (theta point, leg)
  ExtensionBelowMax,   // l0 + max_extension - l >= 0
  TorsionDeflectionUpper,  // k (max_deflection - (theta - theta0)) >= 0 (nothing to hold for k = 0)
  TorsionDeflectionLower,  // k (max_deflection + (theta - theta0)) >= 0
  TorsionTorqueUpper,      // max_torque - k (theta - theta0) >= 0
  TorsionTorqueLower,      // max_torque + k (theta - theta0) >= 0
  CentralAboveMin,  // l - min_length >= 0                   at (sample)
  CentralBelowMax,  // max_length - l >= 0
  CentralForce,     // the force has the element's sign: push >= 0 (gas), pull >= 0 (extension)
};
constexpr int kRowKinds = 11;
const char* toString(RowKind k);
bool isTorqueRow(RowKind k);
bool isThetaRow(RowKind k);

struct Row {
  RowKind kind;
  int index;          // pool sample, or theta point of the leg
  int leg;            // -1 for central rows
  int scenario = -1;  // tolerance corner (RowEvaluator::scenarios()), -1 for the parameters as they are
  bool operator==(const Row& o) const { return kind == o.kind && index == o.index && leg == o.leg && scenario == o.scenario; }
  bool operator<(const Row& o) const;
};

// One corner of the chosen parts' tolerances (docs/optimise.md section 5.9): the rows of that
// corner see the optimiser's parameters with every torsion and extension spring's rate scaled,
// a central spring's whole force law (preload and rate) scaled and then a friction force added
// to its push. Each is affine in the parameters, x' = scale * x + offset, so a row stays as
// smooth as before and its derivatives are the nominal ones scaled. A motor torque is affine in
// each factor at a fixed pose, so its largest magnitude over a box of factors is at a corner:
// the corners alone bound the whole tolerance box.
struct ToleranceScenario {
  double torsion_rate = 1, extension_rate = 1, central_force = 1;
  double central_friction_N = 0;
};

// Row values are scaled: torques by the torque scale, lengths by the length scale, angles in rad,
// forces by torque scale / length scale. A row is satisfied when its value is >= 0.
struct RowScales {
  double torque_Nm = 1;
  double length_m = 1;
};

// A row's gradient over the flat parameters (the row's blocks only) and over t.
struct RowDerivatives {
  double value = 0;
  double dt = 0;
  std::vector<std::pair<int, double>> grad;               // (flat index, d value / d x)
  std::vector<std::pair<std::pair<int, int>, double>> hess;  // ((i, j) with i >= j, d2 value / dx_i dx_j)
};

class RowEvaluator {
 public:
  // With `scenarios`, every row is held at each of them (rowsAtSample and rowsAtTheta give one row
  // per scenario, motorTorques the extremes over them) and never at the parameters as they are.
  RowEvaluator(const CompensationModel& model, const ParameterLayout& layout, const SamplePool& pool,
               const ThetaPoints& theta, RowScales scales, const std::vector<ToleranceScenario>& scenarios = {});
  const CompensationModel& model() const { return model_; }
  const ParameterLayout& layout() const { return layout_; }
  const SamplePool& pool() const { return pool_; }
  const ThetaPoints& theta() const { return theta_; }
  const RowScales& scales() const { return scales_; }
  const std::vector<ToleranceScenario>& scenarios() const { return scenarios_; }
  // The scenario indices rows are made for: {-1} without scenarios, else 0 .. n-1.
  const std::vector<int>& scenarioIds() const { return scenario_ids_; }
  // The parameters a scenario's rows see (x itself for -1).
  void parametersAt(int scenario, const double* x, double* out) const;

  // The rows that apply to this strategy at a pool sample, or at a leg's theta point.
  void rowsAtSample(int sample, std::vector<Row>& out) const;
  void rowsAtTheta(int leg, int point, std::vector<Row>& out) const;

  // Value of a row at flat parameters x and t (N m).
  double value(const Row& r, const double* x, double t) const;
  // Value, gradient and (when `hessian`) the exact Hessian by nested automatic differentiation.
  // With `central_hessian` false the central-spring block gets no Hessian: the caller collects the
  // row's weights (addCentralHessianWeights) and sums the Hessians once per sample (centralHessians).
  void derivatives(const Row& r, const double* x, double t, bool hessian, RowDerivatives& out, bool central_hessian = true) const;
  // Values and gradients (no Hessians) of many rows, the central state once per sample: the same
  // numbers as derivatives() row by row.
  void derivativesOfRows(const std::vector<Row>& rows, const double* x, double t, std::vector<RowDerivatives>& out) const;
  // Weights of one sample's central-spring quantities in a weighted sum of row Hessians.
  struct CentralWeights {
    std::array<double, 6> wrench{};
    double length = 0, push = 0;
  };
  // Adds `lambda` times row r's dependence on its sample's central wrench, length and push
  // (nothing for a row without the central block).
  void addCentralHessianWeights(const Row& r, double lambda, CentralWeights& w) const;
  // sum over samples of the weighted Hessians of the central wrench, length and push over the
  // central block: one nested-AD evaluation per (scenario, sample) (the reference length once per
  // scenario); appended to `hess`. Keyed by (row scenario, sample).
  using CentralKey = std::pair<int, int>;
  void centralHessians(const std::map<CentralKey, CentralWeights>& weights, const double* x,
                       std::vector<std::pair<std::pair<int, int>, double>>& hess) const;
  // Every row at the samples [begin, end), and at every leg's every theta point, whose value is
  // below -tol, appended as (violation, row): each row's value() to the bit, with what depends on
  // the parameters alone (each scenario's parameters, the central spring's reference length)
  // formed once, and the central wrench once per sample for all six legs.
  void violationsInRange(int begin, int end, const double* x, double t, double tol, std::vector<std::pair<double, Row>>& out) const;
  void violationsAtThetaPoints(const double* x, double tol, std::vector<std::pair<double, Row>>& out) const;

  // Motor torques (gravity extremes over payload cases plus compensation; with scenarios, the
  // extremes over them too) at a sample, and over the samples [begin, end) with the parameters'
  // own quantities formed once (upper_Nm[j - begin] for sample j).
  void motorTorques(int sample, const double* x, Vec6& upper_Nm, Vec6& lower_Nm) const;
  void motorTorquesInRange(int begin, int end, const double* x, Vec6* upper_Nm, Vec6* lower_Nm) const;
  // The most flat parameters a scenario transform handles (six sets of every crank element and
  // the central one need 6 * (2 + 7 + 3) + 8 = 80).
  static constexpr int kMaxParameters = 96;
  // Samples per block of the range scans.
  static constexpr int kBlockSamples = 128;

 private:
  const CompensationModel& model_;
  const ParameterLayout& layout_;
  const SamplePool& pool_;
  const ThetaPoints& theta_;
  RowScales scales_;
  std::vector<ToleranceScenario> scenarios_;
  std::vector<int> scenario_ids_;
  std::vector<std::array<double, kMaxParameters>> scale_, offset_;  // per scenario, per flat index
  // x at a row's scenario: x itself, or `buf` filled.
  const double* at(int scenario, const double* x, double* buf) const;
  // One scenario's parameters and the central spring's reference length at them.
  struct AtScenario {
    int id = -1;
    std::array<double, kMaxParameters> x{};
    double lref_m = 0;
  };
  void prepare(const double* x, std::vector<AtScenario>& out) const;
  // value() at a scenario's parameters (x already transformed).
  double valueAtScenario(const Row& r, const double* x_scenario, double t) const;
  // The compensation torques at the samples [begin, begin + n), n <= kBlock, leg by leg:
  // tc[leg * kBlock + k] for sample begin + k; each sample's central-spring state through
  // `central` (n entries) when the strategy has one.
  static constexpr int kBlock = kBlockSamples;
  void compensationTorquesBlock(int begin, int n, const AtScenario& p, double* tc, CentralStateT<double>* central) const;
};

}  // namespace counterpoise
