#include "counterpoise/optimisation/rows.hpp"

#include <unsupported/Eigen/AutoDiff>
#include <algorithm>
#include <cmath>
#include <map>
#include <limits>
#include <stdexcept>
#include <tuple>
#include <type_traits>

#include "counterpoise/statics/batch_statics.hpp"

namespace counterpoise {

const char* toString(RowKind k) {
  switch (k) {
    case RowKind::TorqueUpper: return "torque_upper";
    case RowKind::TorqueLower: return "torque_lower";
    case RowKind::ExtensionAboveFree: return "extension_above_free_length";
    case RowKind::ExtensionBelowMax: return "extension_below_max_extension";
    case RowKind::TorsionDeflectionUpper: return "torsion_deflection_upper";
    case RowKind::TorsionDeflectionLower: return "torsion_deflection_lower";
    case RowKind::TorsionTorqueUpper: return "torsion_torque_upper";
    case RowKind::TorsionTorqueLower: return "torsion_torque_lower";
    case RowKind::CentralAboveMin: return "central_above_min_length";
    case RowKind::CentralBelowMax: return "central_below_max_length";
    case RowKind::CentralForce: return "central_force_sign";
  }
  return "unknown";
}

bool isTorqueRow(RowKind k) { return k == RowKind::TorqueUpper || k == RowKind::TorqueLower; }
bool isThetaRow(RowKind k) { return k >= RowKind::ExtensionAboveFree && k <= RowKind::TorsionTorqueLower; }

bool Row::operator<(const Row& o) const { return std::tie(kind, index, leg, scenario) < std::tie(o.kind, o.index, o.leg, o.scenario); }

namespace {

void setThetaTrig(PoolSample& p) {
  for (int i = 0; i < kLegs; ++i) {
    p.cos_theta(i) = std::cos(p.theta_rad(i));
    p.sin_theta(i) = std::sin(p.theta_rad(i));
  }
}

}  // namespace

void SamplePool::addSamples(const WorkspaceSamples& w) {
  // Room for the poses the peak search adds (addPose) without moving the whole pool.
  reserve(samples_.size() + w.size() + kAddedRoom);
  PoseBatch batch;
  BatchData data;
  const double l = platform_.crank_length_m, inv_lc = 1.0 / platform_.characteristic_length_m;
  for (std::size_t k0 = 0; k0 < w.size(); k0 += kLanes) {
    batch.count = static_cast<int>(std::min<std::size_t>(kLanes, w.size() - k0));
    for (int k = 0; k < batch.count; ++k) batch.set(k, w.samples[k0 + static_cast<std::size_t>(k)].pose);
    batch.fill();
    // The wrench map tau = -l M^-T S W, one column per unit wrench.
    Lanes map[6][6];
    if (wrench_map_) {
      inverseKinematicsBatch(platform_, batch, data);
      for (int c = 0; c < 6; ++c) {
        Lanes rhs[6], mu[6];
        for (int r = 0; r < 6; ++r) rhs[r] = Lanes::Constant(r == c ? (c < 3 ? 1.0 : inv_lc) : 0.0);
        solveTransposed(data, rhs, mu);
        for (int r = 0; r < 6; ++r) map[r][c] = -l * mu[r];
      }
    }
    for (int k = 0; k < batch.count; ++k) {
      const std::size_t j = k0 + static_cast<std::size_t>(k);
      PoolSample p;
      p.pose = w.samples[j].pose;
      p.theta_rad = w.samples[j].theta_rad;
      setThetaTrig(p);
      p.gravity_max_Nm = w.torque(j, 0);
      p.gravity_min_Nm = w.torque(j, 0);
      for (int ld = 1; ld < w.loads; ++ld) {
        p.gravity_max_Nm = p.gravity_max_Nm.cwiseMax(w.torque(j, ld));
        p.gravity_min_Nm = p.gravity_min_Nm.cwiseMin(w.torque(j, ld));
      }
      if (wrench_map_)
        for (int r = 0; r < 6; ++r)
          for (int c = 0; c < 6; ++c) p.wrench_to_torque(r, c) = map[r][c](k);
      else
        p.wrench_to_torque.setZero();
      push(p);
    }
  }
}

int SamplePool::addPose(const Pose& pose) {
  PoseData d;
  inverseKinematicsUnchecked(platform_, pose, d);
  PoolSample p;
  p.pose = pose;
  p.theta_rad = crankAngles(d);
  setThetaTrig(p);
  for (std::size_t ld = 0; ld < platform_.loads.size(); ++ld) {
    const Vec6 t = exactGravityTorques(platform_, d, pose, static_cast<int>(ld));
    p.gravity_max_Nm = ld == 0 ? t : Vec6(p.gravity_max_Nm.cwiseMax(t));
    p.gravity_min_Nm = ld == 0 ? t : Vec6(p.gravity_min_Nm.cwiseMin(t));
  }
  p.wrench_to_torque = wrench_map_ ? wrenchToTorque(d) : Mat6::Zero();
  push(p);
  return static_cast<int>(samples_.size()) - 1;
}

ThetaPoints spreadThetaPoints(const std::array<std::pair<double, double>, kLegs>& range, int per_leg) {
  ThetaPoints t;
  t.range_rad = range;
  for (int i = 0; i < kLegs; ++i) {
    const auto [lo, hi] = range[static_cast<std::size_t>(i)];
    for (int k = 0; k < per_leg; ++k)
      t.theta_rad[static_cast<std::size_t>(i)].push_back(per_leg == 1 ? lo : lo + (hi - lo) * k / (per_leg - 1));
  }
  return t;
}

namespace {

constexpr int kAd = kMaxElementSize;
using AD1 = Eigen::AutoDiffScalar<Eigen::Matrix<double, kAd, 1>>;
using AD2 = Eigen::AutoDiffScalar<Eigen::Matrix<AD1, kAd, 1>>;

// A row's central-spring function of its sample's central state: a torque row's map(leg, .) . W,
// a central row's length margin or signed push. It must stay affine in the state:
// addCentralHessianWeights reads its coefficients off unit states.
template <class T>
T centralRowFunction(const CompensationModel& m, const SamplePool& pool, const Row& r, const CentralStateT<T>& st) {
  const CentralSpringSpec& cs = *m.central();
  switch (r.kind) {
    case RowKind::TorqueUpper:
    case RowKind::TorqueLower: {
      const PoolSample& s = pool[static_cast<std::size_t>(r.index)];
      T tau(0.0);
      for (int c = 0; c < 6; ++c) tau += s.wrench_to_torque(r.leg, c) * st.wrench(c);
      return tau;
    }
    case RowKind::CentralAboveMin: return T(st.length_m - cs.min_length_m);
    case RowKind::CentralBelowMax: return T(cs.max_length_m - st.length_m);
    case RowKind::CentralForce: return cs.kind == CentralKind::GasSpring ? st.push_force_N : T(-st.push_force_N);
    default: return T(0.0);
  }
}

template <class T>
CentralStateT<T> centralStateAtSample(const CompensationModel& m, const SamplePool& pool, int sample, const T* v, const T& lref) {
  const PoolSample& s = pool[static_cast<std::size_t>(sample)];
  return centralState<T>(fromArray<CentralParamsT, T>(v), *m.central(), s.pose.p_BP_B.cast<T>(), s.pose.R_BP.cast<T>(), m.platform().home, lref);
}

template <class T>
T centralReference(const CompensationModel& m, const T* v) {
  return centralReferenceLength(fromArray<CentralParamsT, T>(v), *m.central(), m.platform().home);
}

// cos and sin of (gamma + theta) for a parameter angle gamma and a sample's crank angle theta, by
// the addition formulas from the sample's stored cos and sin of theta.
struct AngleSum {
  double c, s;
};
AngleSum angleSum(double cg, double sg, const PoolSample& p, int leg) {
  return {cg * p.cos_theta(leg) - sg * p.sin_theta(leg), sg * p.cos_theta(leg) + cg * p.sin_theta(leg)};
}
AngleSum angleSum(double gamma, const PoolSample& p, int leg) { return angleSum(std::cos(gamma), std::sin(gamma), p, leg); }

// The block function a row applies to one of its blocks (see rowAffine), over the block's values v.
template <class T>
T blockFunction(const CompensationModel& m, const SamplePool& pool, const ThetaPoints& th, const Row& r, const ElementBlock& b,
                const T* v) {
  switch (r.kind) {
    case RowKind::TorqueUpper:
    case RowKind::TorqueLower: {
      const PoolSample& s = pool[static_cast<std::size_t>(r.index)];
      const T theta(s.theta_rad(r.leg));
      switch (b.kind) {
        case ElementKind::Torsion: return torsionTorque(fromArray<TorsionParamsT, T>(v), theta);
        case ElementKind::Extension:
          if constexpr (std::is_same_v<T, double>) {
            const ExtensionParamsT<double> e = fromArray<ExtensionParamsT, double>(v);
            const AngleSum q = angleSum(e.attach_angle_rad, s, r.leg);
            return extensionTorqueAt(e, q.c, q.s);
          } else {
            return extensionTorque(fromArray<ExtensionParamsT, T>(v), theta);
          }
        case ElementKind::Counterweight:
          if constexpr (std::is_same_v<T, double>) {
            const CounterweightParamsT<double> c = fromArray<CounterweightParamsT, double>(v);
            const AngleSum a = angleSum(c.angle_offset_rad, s, r.leg);
            return counterweightTorqueAt(c, a.c, a.s, m.gravityAlongU(r.leg), m.gravityAlongW(r.leg));
          } else {
            return counterweightTorque(fromArray<CounterweightParamsT, T>(v), theta, m.gravityAlongU(r.leg), m.gravityAlongW(r.leg));
          }
        case ElementKind::Central:
        case ElementKind::Pulley: return centralRowFunction(m, pool, r, centralStateAtSample(m, pool, r.index, v, centralReference(m, v)));
      }
      return T(0.0);
    }
    case RowKind::ExtensionAboveFree:
    case RowKind::ExtensionBelowMax: {
      const ExtensionParamsT<T> p = fromArray<ExtensionParamsT, T>(v);
      const T l = extensionLength(p, T(th.theta_rad[static_cast<std::size_t>(r.leg)][static_cast<std::size_t>(r.index)]));
      return r.kind == RowKind::ExtensionAboveFree ? T(l - p.free_length_m)
                                                   : T(p.free_length_m + m.extension()->max_extension_m - l);
    }
    case RowKind::TorsionDeflectionUpper:
    case RowKind::TorsionDeflectionLower:
    case RowKind::TorsionTorqueUpper:
    case RowKind::TorsionTorqueLower: {
      const TorsionParamsT<T> p = fromArray<TorsionParamsT, T>(v);
      const T dev = th.theta_rad[static_cast<std::size_t>(r.leg)][static_cast<std::size_t>(r.index)] - p.neutral_angle_rad;
      const TorsionSpringSpec& ts = *m.torsion();
      // The deflection rows are k (max_deflection -+ (theta - theta0)) in N m: the same limit for
      // a spring (k > 0), and nothing for k = 0 (no spring); linear in (k, k theta0) as well.
      const T tq = p.stiffness_Nm_per_rad * dev;
      if (r.kind == RowKind::TorsionDeflectionUpper) return T(p.stiffness_Nm_per_rad * *ts.max_deflection_rad - tq);
      if (r.kind == RowKind::TorsionDeflectionLower) return T(p.stiffness_Nm_per_rad * *ts.max_deflection_rad + tq);
      return r.kind == RowKind::TorsionTorqueUpper ? T(*ts.max_torque_Nm - tq) : T(*ts.max_torque_Nm + tq);
    }
    case RowKind::CentralAboveMin:
    case RowKind::CentralBelowMax:
    case RowKind::CentralForce: return centralRowFunction(m, pool, r, centralStateAtSample(m, pool, r.index, v, centralReference(m, v)));
  }
  return T(0.0);
}

// A row is alpha * sum_b f_b(block b) + beta * t + gamma over its blocks.
struct Affine {
  double alpha, beta, gamma;
};

Affine rowAffine(const RowEvaluator& e, const Row& r) {
  const RowScales& s = e.scales();
  switch (r.kind) {
    case RowKind::TorqueUpper: {
      const PoolSample& p = e.pool()[static_cast<std::size_t>(r.index)];
      return {-1.0 / s.torque_Nm, 1.0 / s.torque_Nm, -p.gravity_max_Nm(r.leg) / s.torque_Nm};
    }
    case RowKind::TorqueLower: {
      const PoolSample& p = e.pool()[static_cast<std::size_t>(r.index)];
      return {1.0 / s.torque_Nm, 1.0 / s.torque_Nm, p.gravity_min_Nm(r.leg) / s.torque_Nm};
    }
    case RowKind::ExtensionAboveFree:
    case RowKind::ExtensionBelowMax:
    case RowKind::CentralAboveMin:
    case RowKind::CentralBelowMax: return {1.0 / s.length_m, 0, 0};
    case RowKind::TorsionDeflectionUpper:
    case RowKind::TorsionDeflectionLower:
    case RowKind::TorsionTorqueUpper:
    case RowKind::TorsionTorqueLower: return {1.0 / s.torque_Nm, 0, 0};
    case RowKind::CentralForce: return {s.length_m / s.torque_Nm, 0, 0};
  }
  return {1, 0, 0};
}

// The blocks a row depends on.
template <class F>
void forRowBlocks(const ParameterLayout& layout, const Row& r, F&& f) {
  if (isTorqueRow(r.kind)) {
    for (int b : layout.blocksOfLeg(r.leg)) f(layout.blocks()[static_cast<std::size_t>(b)]);
    return;
  }
  if (isThetaRow(r.kind)) {
    const bool ext = r.kind == RowKind::ExtensionAboveFree || r.kind == RowKind::ExtensionBelowMax;
    for (int b : layout.blocksOfLeg(r.leg)) {
      const ElementBlock& blk = layout.blocks()[static_cast<std::size_t>(b)];
      if (blk.kind == (ext ? ElementKind::Extension : ElementKind::Torsion)) f(blk);
    }
    return;
  }
  if (const ElementBlock* c = layout.centralBlock()) f(*c);
}

}  // namespace

RowEvaluator::RowEvaluator(const CompensationModel& model, const ParameterLayout& layout, const SamplePool& pool,
                           const ThetaPoints& theta, RowScales scales, const std::vector<ToleranceScenario>& scenarios)
    : model_(model), layout_(layout), pool_(pool), theta_(theta), scales_(scales), scenarios_(scenarios) {
  // Every evaluation may copy the parameters into a buffer of this size (derivativesOfRows).
  if (layout_.size() > kMaxParameters) throw std::logic_error("RowEvaluator: more parameters than kMaxParameters");
  if (scenarios_.empty()) {
    scenario_ids_ = {-1};
    return;
  }
  for (std::size_t k = 0; k < scenarios_.size(); ++k) {
    const ToleranceScenario& sc = scenarios_[k];
    scenario_ids_.push_back(static_cast<int>(k));
    std::array<double, kMaxParameters> scale, offset;
    scale.fill(1.0);
    offset.fill(0.0);
    // Field 0 is a torsion or extension spring's rate; a central spring's preload, then its rate
    // (spec.hpp's kFields). The friction is added after the scaling: F_R is a force, not a fraction.
    for (const ElementBlock& b : layout_.blocks()) {
      const std::size_t o = static_cast<std::size_t>(b.offset);
      if (b.kind == ElementKind::Torsion) scale[o] = sc.torsion_rate;
      if (b.kind == ElementKind::Extension) scale[o] = sc.extension_rate;
      if (b.kind == ElementKind::Central) {
        scale[o] = scale[o + 1] = sc.central_force;
        offset[o] = sc.central_friction_N;
      }
    }
    scale_.push_back(scale);
    offset_.push_back(offset);
  }
}

void RowEvaluator::parametersAt(int scenario, const double* x, double* out) const {
  const int n = layout_.size();
  if (scenario < 0) {
    std::copy(x, x + n, out);
    return;
  }
  const auto& s = scale_[static_cast<std::size_t>(scenario)];
  const auto& o = offset_[static_cast<std::size_t>(scenario)];
  for (int k = 0; k < n; ++k) out[k] = s[static_cast<std::size_t>(k)] * x[k] + o[static_cast<std::size_t>(k)];
}

const double* RowEvaluator::at(int scenario, const double* x, double* buf) const {
  if (scenario < 0) return x;
  parametersAt(scenario, x, buf);
  return buf;
}

// Rows that no scenario changes (lengths), or changes only by a positive factor (a torsion
// spring's deflection rows, k f (D -+ dev)), are held at the first scenario alone: copies would
// give the solver parallel constraints.
static bool sameAtEveryScenario(RowKind k) {
  return k == RowKind::CentralAboveMin || k == RowKind::CentralBelowMax || k == RowKind::ExtensionAboveFree || k == RowKind::ExtensionBelowMax ||
         k == RowKind::TorsionDeflectionUpper || k == RowKind::TorsionDeflectionLower;
}

void RowEvaluator::rowsAtSample(int sample, std::vector<Row>& out) const {
  for (int sc : scenario_ids_) {
    for (int i = 0; i < kLegs; ++i) {
      out.push_back(Row{RowKind::TorqueUpper, sample, i, sc});
      out.push_back(Row{RowKind::TorqueLower, sample, i, sc});
    }
    if (model_.hasCentral())
      for (RowKind k : {RowKind::CentralAboveMin, RowKind::CentralBelowMax, RowKind::CentralForce})
        if (sc == scenario_ids_.front() || !sameAtEveryScenario(k)) out.push_back(Row{k, sample, -1, sc});
  }
}

void RowEvaluator::rowsAtTheta(int leg, int point, std::vector<Row>& out) const {
  for (int sc : scenario_ids_) {
    const bool first = sc == scenario_ids_.front();
    if (model_.extension() && first) {
      out.push_back(Row{RowKind::ExtensionAboveFree, point, leg, sc});
      out.push_back(Row{RowKind::ExtensionBelowMax, point, leg, sc});
    }
    if (const TorsionSpringSpec* t = model_.torsion()) {
      if (t->max_deflection_rad && first) {
        out.push_back(Row{RowKind::TorsionDeflectionUpper, point, leg, sc});
        out.push_back(Row{RowKind::TorsionDeflectionLower, point, leg, sc});
      }
      if (t->max_torque_Nm) {
        out.push_back(Row{RowKind::TorsionTorqueUpper, point, leg, sc});
        out.push_back(Row{RowKind::TorsionTorqueLower, point, leg, sc});
      }
    }
  }
}

double RowEvaluator::value(const Row& r, const double* x0, double t) const {
  double buf[kMaxParameters];
  return valueAtScenario(r, at(r.scenario, x0, buf), t);
}

double RowEvaluator::valueAtScenario(const Row& r, const double* x, double t) const {
  const Affine a = rowAffine(*this, r);
  double sum = 0;
  forRowBlocks(layout_, r, [&](const ElementBlock& b) { sum += blockFunction<double>(model_, pool_, theta_, r, b, x + b.offset); });
  return a.alpha * sum + a.beta * t + a.gamma;
}

void RowEvaluator::derivatives(const Row& r, const double* x0, double t, bool hessian, RowDerivatives& out, bool central_hessian) const {
  double buf[kMaxParameters];
  const double* x = at(r.scenario, x0, buf);
  // d/dx = scale * d/dx' (x' = scale x + offset).
  const double* sc = r.scenario < 0 ? nullptr : scale_[static_cast<std::size_t>(r.scenario)].data();
  auto s = [sc](int i) { return sc ? sc[i] : 1.0; };
  const Affine a = rowAffine(*this, r);
  out.grad.clear();
  out.hess.clear();
  out.dt = a.beta;
  double sum = 0;
  forRowBlocks(layout_, r, [&](const ElementBlock& b) {
    if (hessian && (central_hessian || !onPlatform(b.kind))) {
      AD2 v[kAd];
      for (int k = 0; k < b.size; ++k) {
        v[k].value() = AD1(x[b.offset + k], kAd, k);
        v[k].derivatives() = Eigen::Matrix<AD1, kAd, 1>::Zero();
        v[k].derivatives()(k) = AD1(1.0, Eigen::Matrix<double, kAd, 1>::Zero());
      }
      const AD2 f = blockFunction<AD2>(model_, pool_, theta_, r, b, v);
      sum += f.value().value();
      for (int i = 0; i < b.size; ++i) {
        out.grad.push_back({b.offset + i, a.alpha * s(b.offset + i) * f.value().derivatives()(i)});
        for (int j = 0; j <= i; ++j) {
          const double h = f.derivatives()(i).derivatives()(j);
          if (h != 0) out.hess.push_back({{b.offset + i, b.offset + j}, a.alpha * s(b.offset + i) * s(b.offset + j) * h});
        }
      }
    } else {
      AD1 v[kAd];
      for (int k = 0; k < b.size; ++k) v[k] = AD1(x[b.offset + k], kAd, k);
      const AD1 f = blockFunction<AD1>(model_, pool_, theta_, r, b, v);
      sum += f.value();
      for (int i = 0; i < b.size; ++i) out.grad.push_back({b.offset + i, a.alpha * s(b.offset + i) * f.derivatives()(i)});
    }
  });
  out.value = a.alpha * sum + a.beta * t + a.gamma;
}

void RowEvaluator::derivativesOfRows(const std::vector<Row>& rows, const double* x0, double t, std::vector<RowDerivatives>& out) const {
  out.resize(rows.size());
  const ElementBlock* c = layout_.centralBlock();
  // Per scenario: its parameters, and the central parameters and reference length with their
  // gradients; the central state with its gradient once per (scenario, sample).
  struct AtScenario {
    std::array<double, kMaxParameters> x{};
    AD1 cv[kAd];
    AD1 lref{0.0};
  };
  std::map<int, AtScenario> scen;
  std::map<CentralKey, CentralStateT<AD1>> states;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Row& r = rows[k];
    auto si = scen.find(r.scenario);
    if (si == scen.end()) {
      si = scen.emplace(r.scenario, AtScenario{}).first;
      AtScenario& a = si->second;
      parametersAt(r.scenario, x0, a.x.data());
      if (c) {
        for (int q = 0; q < c->size; ++q) a.cv[q] = AD1(a.x[static_cast<std::size_t>(c->offset + q)], kAd, q);
        a.lref = centralReference(model_, a.cv);
      }
    }
    const double* x = si->second.x.data();
    const AD1* cv = si->second.cv;
    const AD1& lref = si->second.lref;
    const double* sc = r.scenario < 0 ? nullptr : scale_[static_cast<std::size_t>(r.scenario)].data();
    RowDerivatives& d = out[k];
    const Affine a = rowAffine(*this, r);
    d.grad.clear();
    d.hess.clear();
    d.dt = a.beta;
    double sum = 0;
    forRowBlocks(layout_, r, [&](const ElementBlock& b) {
      AD1 f;
      if (onPlatform(b.kind)) {
        const CentralKey key{r.scenario, r.index};
        auto it = states.find(key);
        if (it == states.end()) it = states.emplace(key, centralStateAtSample(model_, pool_, r.index, cv, lref)).first;
        f = centralRowFunction(model_, pool_, r, it->second);
      } else {
        AD1 v[kAd];
        for (int q = 0; q < b.size; ++q) v[q] = AD1(x[b.offset + q], kAd, q);
        f = blockFunction<AD1>(model_, pool_, theta_, r, b, v);
      }
      sum += f.value();
      for (int i = 0; i < b.size; ++i) d.grad.push_back({b.offset + i, a.alpha * (sc ? sc[b.offset + i] : 1.0) * f.derivatives()(i)});
    });
    d.value = a.alpha * sum + a.beta * t + a.gamma;
  }
}

void RowEvaluator::addCentralHessianWeights(const Row& r, double lambda, CentralWeights& w) const {
  const ElementBlock* c = layout_.centralBlock();
  if (!c || isThetaRow(r.kind)) return;
  // centralRowFunction is affine in the state: its coefficients from unit states.
  const double a = lambda * rowAffine(*this, r).alpha;
  CentralStateT<double> zero;
  zero.wrench.setZero();
  zero.length_m = zero.push_force_N = 0;
  const double f0 = centralRowFunction(model_, pool_, r, zero);
  for (int q = 0; q < 6; ++q) {
    CentralStateT<double> u = zero;
    u.wrench(q) = 1;
    w.wrench[static_cast<std::size_t>(q)] += a * (centralRowFunction(model_, pool_, r, u) - f0);
  }
  CentralStateT<double> u = zero;
  u.length_m = 1;
  w.length += a * (centralRowFunction(model_, pool_, r, u) - f0);
  u = zero;
  u.push_force_N = 1;
  w.push += a * (centralRowFunction(model_, pool_, r, u) - f0);
}

void RowEvaluator::centralHessians(const std::map<CentralKey, CentralWeights>& weights, const double* x0,
                                   std::vector<std::pair<std::pair<int, int>, double>>& hess) const {
  const ElementBlock* c = layout_.centralBlock();
  if (!c || weights.empty()) return;
  const CentralSpringSpec& cs = *model_.central();
  std::array<double, kAd * kAd> sum{};
  // The map is ordered by scenario: the parameters and reference length once per scenario.
  int current = -2;
  CentralParamsT<AD2> p;
  AD2 lref;
  const double* sc = nullptr;
  for (const auto& [key, w] : weights) {
    if (key.first != current) {
      current = key.first;
      double buf[kMaxParameters];
      const double* x = at(current, x0, buf);
      sc = current < 0 ? nullptr : scale_[static_cast<std::size_t>(current)].data();
      AD2 v[kAd];
      for (int k = 0; k < c->size; ++k) {
        v[k].value() = AD1(x[c->offset + k], kAd, k);
        v[k].derivatives() = Eigen::Matrix<AD1, kAd, 1>::Zero();
        v[k].derivatives()(k) = AD1(1.0, Eigen::Matrix<double, kAd, 1>::Zero());
      }
      p = fromArray<CentralParamsT, AD2>(v);
      lref = centralReferenceLength(p, cs, model_.platform().home);
    }
    const PoolSample& s = pool_[static_cast<std::size_t>(key.second)];
    const CentralStateT<AD2> st = centralState<AD2>(p, cs, s.pose.p_BP_B.cast<AD2>(), s.pose.R_BP.cast<AD2>(), model_.platform().home, lref);
    for (int i = 0; i < c->size; ++i)
      for (int j = 0; j <= i; ++j) {
        double h = w.length * st.length_m.derivatives()(i).derivatives()(j) + w.push * st.push_force_N.derivatives()(i).derivatives()(j);
        for (int q = 0; q < 6; ++q) h += w.wrench[static_cast<std::size_t>(q)] * st.wrench(q).derivatives()(i).derivatives()(j);
        if (sc) h *= sc[c->offset + i] * sc[c->offset + j];
        sum[static_cast<std::size_t>(i * kAd + j)] += h;
      }
  }
  for (int i = 0; i < c->size; ++i)
    for (int j = 0; j <= i; ++j)
      if (const double h = sum[static_cast<std::size_t>(i * kAd + j)]; h != 0) hess.push_back({{c->offset + i, c->offset + j}, h});
}

void RowEvaluator::prepare(const double* x, std::vector<AtScenario>& out) const {
  out.resize(scenario_ids_.size());
  const ElementBlock* c = layout_.centralBlock();
  for (std::size_t k = 0; k < scenario_ids_.size(); ++k) {
    AtScenario& p = out[k];
    p.id = scenario_ids_[k];
    parametersAt(p.id, x, p.x.data());
    p.lref_m = c ? centralReference<double>(model_, p.x.data() + c->offset) : 0.0;
  }
}

void RowEvaluator::motorTorques(int sample, const double* x, Vec6& upper, Vec6& lower) const {
  motorTorquesInRange(sample, sample + 1, x, &upper, &lower);
}

void RowEvaluator::motorTorquesInRange(int begin, int end, const double* x, Vec6* upper, Vec6* lower) const {
  std::vector<AtScenario> at;
  prepare(x, at);
  std::vector<double> tc(static_cast<std::size_t>(kLegs * kBlock)), hi(tc.size()), lw(tc.size());
  for (int j0 = begin; j0 < end; j0 += kBlock) {
    const int n = std::min(kBlock, end - j0);
    if (scenarios_.empty()) {
      compensationTorquesBlock(j0, n, at.front(), hi.data(), nullptr);
      lw = hi;
    } else {
      std::fill(hi.begin(), hi.end(), -std::numeric_limits<double>::infinity());
      std::fill(lw.begin(), lw.end(), std::numeric_limits<double>::infinity());
      for (const AtScenario& p : at) {
        compensationTorquesBlock(j0, n, p, tc.data(), nullptr);
        for (std::size_t q = 0; q < tc.size(); ++q) {
          hi[q] = std::max(hi[q], tc[q]);
          lw[q] = std::min(lw[q], tc[q]);
        }
      }
    }
    for (int k = 0; k < n; ++k) {
      const PoolSample& s = pool_[static_cast<std::size_t>(j0 + k)];
      for (int i = 0; i < kLegs; ++i) {
        upper[j0 + k - begin](i) = s.gravity_max_Nm(i) + hi[static_cast<std::size_t>(i * kBlock + k)];
        lower[j0 + k - begin](i) = s.gravity_min_Nm(i) + lw[static_cast<std::size_t>(i * kBlock + k)];
      }
    }
  }
}

void RowEvaluator::compensationTorquesBlock(int begin, int n, const AtScenario& p, double* tc, CentralStateT<double>* central) const {
  const double* x = p.x.data();
  // blockFunction's crank elements over the block, leg by leg: the same arithmetic as the row by
  // row values (the angle sums from the samples' cosines and sines, as angleSum).
  for (int i = 0; i < kLegs; ++i) {
    double* t = tc + i * kBlock;
    std::fill(t, t + n, 0.0);
    const double* th = pool_.thetaOfLeg(i) + begin;
    const double* ct = pool_.cosThetaOfLeg(i) + begin;
    const double* st = pool_.sinThetaOfLeg(i) + begin;
    for (int bi : layout_.blocksOfLeg(i)) {
      const ElementBlock& b = layout_.blocks()[static_cast<std::size_t>(bi)];
      const double* v = x + b.offset;
      switch (b.kind) {
        case ElementKind::Torsion: {
          const TorsionParamsT<double> q = fromArray<TorsionParamsT, double>(v);
          for (int k = 0; k < n; ++k) t[k] += torsionTorque(q, th[k]);
          break;
        }
        case ElementKind::Counterweight: {
          const CounterweightParamsT<double> q = fromArray<CounterweightParamsT, double>(v);
          const double cg = std::cos(q.angle_offset_rad), sg = std::sin(q.angle_offset_rad);
          const double gu = model_.gravityAlongU(i), gw = model_.gravityAlongW(i);
          for (int k = 0; k < n; ++k) t[k] += counterweightTorqueAt(q, cg * ct[k] - sg * st[k], sg * ct[k] + cg * st[k], gu, gw);
          break;
        }
        case ElementKind::Extension: {
          const ExtensionParamsT<double> q = fromArray<ExtensionParamsT, double>(v);
          const double cg = std::cos(q.attach_angle_rad), sg = std::sin(q.attach_angle_rad);
          for (int k = 0; k < n; ++k) t[k] += extensionTorqueAt(q, cg * ct[k] - sg * st[k], sg * ct[k] + cg * st[k]);
          break;
        }
        case ElementKind::Central:
        case ElementKind::Pulley: break;  // the platform's elements: below, once for all six legs
      }
    }
  }
  if (const ElementBlock* c = layout_.centralBlock())
    for (int k = 0; k < n; ++k) {
      // The wrench once for the six legs (blockFunction's central case, evaluated once).
      const CentralStateT<double> s = centralStateAtSample<double>(model_, pool_, begin + k, x + c->offset, p.lref_m);
      const Vec6 w = pool_[static_cast<std::size_t>(begin + k)].wrench_to_torque * s.wrench;
      for (int i = 0; i < kLegs; ++i) tc[i * kBlock + k] += w(i);
      if (central) central[k] = s;
    }
}

void RowEvaluator::violationsInRange(int begin, int end, const double* x, double t, double tol,
                                     std::vector<std::pair<double, Row>>& out) const {
  const double ts = scales_.torque_Nm;
  std::vector<AtScenario> at;
  prepare(x, at);
  const std::size_t n_sc = at.size();
  const bool central = model_.hasCentral();
  std::vector<double> tc(n_sc * static_cast<std::size_t>(kLegs * kBlock));
  std::vector<CentralStateT<double>> states(central ? n_sc * static_cast<std::size_t>(kBlock) : 0);
  for (int j0 = begin; j0 < end; j0 += kBlock) {
    const int n = std::min(kBlock, end - j0);
    for (std::size_t q = 0; q < n_sc; ++q)
      compensationTorquesBlock(j0, n, at[q], tc.data() + q * kLegs * kBlock, central ? states.data() + q * kBlock : nullptr);
    for (int k = 0; k < n; ++k) {
      const int sample = j0 + k;
      const PoolSample& s = pool_[static_cast<std::size_t>(sample)];
      for (std::size_t q = 0; q < n_sc; ++q) {
        const int sc = at[q].id;
        const double* tq = tc.data() + q * kLegs * kBlock;
        for (int i = 0; i < kLegs; ++i) {
          // rowAffine's torque rows: (t - upper) / Ts and (t + lower) / Ts.
          const double tci = tq[i * kBlock + k];
          const double vu = (t - (s.gravity_max_Nm(i) + tci)) / ts, vl = (t + (s.gravity_min_Nm(i) + tci)) / ts;
          if (vu < -tol) out.push_back({-vu, Row{RowKind::TorqueUpper, sample, i, sc}});
          if (vl < -tol) out.push_back({-vl, Row{RowKind::TorqueLower, sample, i, sc}});
        }
        if (central)
          for (RowKind kind : {RowKind::CentralAboveMin, RowKind::CentralBelowMax, RowKind::CentralForce}) {
            if (sc != scenario_ids_.front() && sameAtEveryScenario(kind)) continue;
            // value()'s arithmetic on the state just computed: a central row has the central block alone.
            const Row r{kind, sample, -1, sc};
            const Affine a = rowAffine(*this, r);
            const double v = a.alpha * (0.0 + centralRowFunction<double>(model_, pool_, r, states[q * kBlock + static_cast<std::size_t>(k)])) +
                             a.beta * t + a.gamma;
            if (v < -tol) out.push_back({-v, r});
          }
      }
    }
  }
}

void RowEvaluator::violationsAtThetaPoints(const double* x, double tol, std::vector<std::pair<double, Row>>& out) const {
  std::vector<AtScenario> at;
  prepare(x, at);
  std::vector<Row> rows;
  for (int i = 0; i < kLegs; ++i)
    for (int k = 0; k < static_cast<int>(theta_.theta_rad[static_cast<std::size_t>(i)].size()); ++k) {
      rows.clear();
      rowsAtTheta(i, k, rows);
      for (const Row& r : rows) {
        // value()'s arithmetic, the scenario's parameters formed once.
        const double v = valueAtScenario(r, at[static_cast<std::size_t>(std::max(0, r.scenario))].x.data(), 0.0);
        if (v < -tol) out.push_back({-v, r});
      }
    }
}

}  // namespace counterpoise
