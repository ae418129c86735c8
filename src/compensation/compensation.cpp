#include "counterpoise/compensation/compensation.hpp"

#include <Eigen/LU>
#include <cmath>
#include <sstream>

#include "counterpoise/design/errors.hpp"
#include "counterpoise/design/parse.hpp"

namespace counterpoise {

const char* elementKey(ElementKind k) {
  switch (k) {
    case ElementKind::Torsion: return "torsion_spring";
    case ElementKind::Extension: return "extension_spring";
    case ElementKind::Counterweight: return "counterweight";
    case ElementKind::Central: return "central_spring";
    case ElementKind::Pulley: return "pulley";
  }
  return "unknown";
}

const char* elementWord(ElementKind k) {
  switch (k) {
    case ElementKind::Torsion: return "torsion";
    case ElementKind::Extension: return "extension";
    case ElementKind::Counterweight: return "counterweight";
    case ElementKind::Central: return "central";
    case ElementKind::Pulley: return "pulley";
  }
  return "unknown";
}

bool Strategy::has(ElementKind k) const {
  switch (k) {
    case ElementKind::Torsion: return torsion;
    case ElementKind::Extension: return extension;
    case ElementKind::Counterweight: return counterweight;
    case ElementKind::Central: return central;
    case ElementKind::Pulley: return pulley;
  }
  return false;
}

void Strategy::set(ElementKind k, bool on) {
  switch (k) {
    case ElementKind::Torsion: torsion = on; break;
    case ElementKind::Extension: extension = on; break;
    case ElementKind::Counterweight: counterweight = on; break;
    case ElementKind::Central: central = on; break;
    case ElementKind::Pulley: pulley = on; break;
  }
}

int Strategy::count() const { return int(torsion) + int(extension) + int(counterweight) + int(central) + int(pulley); }

bool Strategy::contains(const Strategy& o) const {
  for (int k = 0; k < kElementKinds; ++k)
    if (o.has(static_cast<ElementKind>(k)) && !has(static_cast<ElementKind>(k))) return false;
  return true;
}

std::string Strategy::name() const {
  std::string s;
  for (int k = 0; k < kElementKinds; ++k) {
    if (!has(static_cast<ElementKind>(k))) continue;
    if (!s.empty()) s += "+";
    s += elementWord(static_cast<ElementKind>(k));
  }
  return s.empty() ? "none" : s;
}

bool parseStrategy(const std::string& text, Strategy& out, std::string& error) {
  out = Strategy{};
  if (text == "none") return true;
  std::stringstream ss(text);
  std::string item;
  bool any = false;
  // An empty element ("torsion+", "+torsion", "torsion++central") is a typo, not a shorter strategy.
  if (!text.empty() && (text.front() == '+' || text.back() == '+' || text.find("++") != std::string::npos)) {
    error = "\"" + text + "\" has an empty element: join elements with one '+', as in torsion+central";
    return false;
  }
  while (std::getline(ss, item, '+')) {
    int found = -1;
    for (int k = 0; k < kElementKinds; ++k)
      if (item == elementWord(static_cast<ElementKind>(k))) found = k;
    if (found < 0 && item == "none") {
      error = "\"none\" stands alone: it cannot be combined with an element";
      return false;
    }
    if (found < 0) {
      std::vector<std::string> words{"none"};
      for (int k = 0; k < kElementKinds; ++k) words.push_back(elementWord(static_cast<ElementKind>(k)));
      const std::string near = closestMatch(item, words);
      error = "unknown element \"" + item + "\"" + (near.empty() ? std::string() : " (did you mean \"" + near + "\"?)") +
              "; use none, torsion, extension, counterweight, central, pulley, or a '+' combination";
      return false;
    }
    if (out.has(static_cast<ElementKind>(found))) {
      error = "element \"" + item + "\" appears twice";
      return false;
    }
    out.set(static_cast<ElementKind>(found), true);
    any = true;
  }
  if (!any) {
    error = "empty strategy";
    return false;
  }
  if (out.central && out.pulley) {
    error = "central and pulley both act at the platform's one central slot; choose one of them";
    return false;
  }
  return true;
}

CompensationModel::CompensationModel(const Platform& platform, const DesignSpec& spec, const Strategy& strategy)
    : platform_(platform), file_(spec.source_file), strategy_(strategy) {
  if (!strategy.none() && !spec.compensation)
    throw InputError(file_, "/compensation", "missing required key \"compensation\" (strategy " + strategy.name() +
                                                 " needs its parameter bounds)");
  if (spec.compensation) spec_ = *spec.compensation;
  sets_ = spec_.sharing == Sharing::All ? 1 : spec_.sharing == Sharing::PerPair ? 3 : 6;
  auto need = [&](bool has, ElementKind k) {
    if (!has)
      throw InputError(file_, std::string("/compensation/") + elementKey(k),
                       std::string("missing required key \"") + elementKey(k) + "\" (strategy " + strategy.name() + " uses it)");
  };
  if (strategy.torsion) need(spec_.torsion.has_value(), ElementKind::Torsion);
  if (strategy.extension) need(spec_.extension.has_value(), ElementKind::Extension);
  if (strategy.counterweight) need(spec_.counterweight.has_value(), ElementKind::Counterweight);
  if (strategy.central) need(spec_.central.has_value(), ElementKind::Central);
  if (strategy.pulley) need(spec_.pulley.has_value(), ElementKind::Pulley);
  if (strategy.central && strategy.pulley)
    throw InputError(file_, "/compensation", "strategy " + strategy.name() + ": central and pulley share the platform's central slot");
  for (int i = 0; i < kLegs; ++i) {
    g_u_[static_cast<std::size_t>(i)] = platform.g_B.dot(platform.legs[static_cast<std::size_t>(i)].u_B);
    g_w_[static_cast<std::size_t>(i)] = platform.g_B.dot(platform.legs[static_cast<std::size_t>(i)].w_B);
  }
}

CentralStateT<double> CompensationModel::centralAt(const Pose& pose, const CompensationParams& p) const {
  return centralState<double>(*p.central, *central(), pose.p_BP_B, pose.R_BP, platform_.home);
}

Mat6 wrenchToTorque(const PoseData& d) {
  const Mat6 inv_t = d.J_x.transpose().partialPivLu().inverse();
  return -(d.J_theta.asDiagonal() * inv_t);
}

Vec6 CompensationModel::torques(const PoseData& d, const Pose& pose, const CompensationParams& p) const {
  Vec6 tau = Vec6::Zero();
  if (hasCrankElements())
    for (int i = 0; i < kLegs; ++i) tau(i) = crankTorque(i, d.legs[static_cast<std::size_t>(i)].theta_rad(), p);
  if (hasCentral()) {
    // Exact statics with only this wrench (no gravity): tau = -diag(J_theta) J_x^-T W.
    const Vec6 lambda = d.J_x.transpose().partialPivLu().solve(centralAt(pose, p).wrench);
    for (int i = 0; i < kLegs; ++i) tau(i) -= d.J_theta(i) * lambda(i);
  }
  return tau;
}

double CompensationModel::addedMovingMassKg(const CompensationParams& p) const {
  double m = hangingMassKg(p);
  if (strategy_.counterweight)
    for (int i = 0; i < kLegs; ++i) m += p.counterweight[static_cast<std::size_t>(setOfLeg(i))].mass_kg;
  return m;
}

double CompensationModel::hangingMassKg(const CompensationParams& p) const {
  return strategy_.pulley && p.central ? p.central->preload_N / platform_.g_B.norm() : 0.0;
}

Vec6 CompensationModel::addedInertiaKgm2(const CompensationParams& p) const {
  Vec6 I = Vec6::Zero();
  if (!strategy_.counterweight) return I;
  for (int i = 0; i < kLegs; ++i) {
    const CounterweightParams& c = p.counterweight[static_cast<std::size_t>(setOfLeg(i))];
    I(i) = c.mass_kg * c.arm_radius_m * c.arm_radius_m;  // point mass at the arm radius
  }
  return I;
}

namespace {

// A force-like parameter at the bound nearest zero; any other mid-range.
template <template <class> class E>
E<double> neutralOf(const E<Bound>& b) {
  Bound bs[E<double>::kSize];
  toArray<E, Bound>(b, bs);
  double x[E<double>::kSize];
  for (int k = 0; k < E<double>::kSize; ++k) {
    const Bound& q = bs[k];
    x[k] = E<double>::kFields[k].force_like ? std::max(q.lo, std::min(q.hi, 0.0)) : 0.5 * (q.lo + q.hi);
  }
  return fromArray<E, double>(x);
}

}  // namespace

namespace {
// Each set's neutral values: from its own bounds where the element gives them set by set (spec.hpp: set_bounds).
template <template <class> class E, class S>
std::vector<E<double>> neutralSets(const S& spec, std::size_t n) {
  if (spec.set_bounds.empty()) return std::vector<E<double>>(n, neutralOf<E>(spec.bounds));
  std::vector<E<double>> v;
  for (std::size_t k = 0; k < n; ++k) v.push_back(neutralOf<E>(spec.set_bounds.at(k)));
  return v;
}
}  // namespace

CompensationParams CompensationModel::neutral() const {
  CompensationParams p;
  const std::size_t n = static_cast<std::size_t>(sets_);
  if (strategy_.torsion) p.torsion = neutralSets<TorsionParamsT>(*spec_.torsion, n);
  if (strategy_.extension) p.extension = neutralSets<ExtensionParamsT>(*spec_.extension, n);
  if (strategy_.counterweight) p.counterweight = neutralSets<CounterweightParamsT>(*spec_.counterweight, n);
  if (hasCentral()) p.central = neutralOf<CentralParamsT>(central()->bounds);
  return p;
}

CompensationParams CompensationModel::fromInstalled(const CompensationValues& v) const {
  CompensationParams p;
  auto take = [&](bool on, const auto& sets, auto& out, ElementKind k) {
    if (!on) return;
    if (static_cast<int>(sets.size()) != sets_)
      throw InputError(file_, std::string("/compensation/installed/") + elementKey(k),
                       "expected " + std::to_string(sets_) + " installed parameter set(s)");
    out = sets;
  };
  take(strategy_.torsion, v.torsion, p.torsion, ElementKind::Torsion);
  take(strategy_.extension, v.extension, p.extension, ElementKind::Extension);
  take(strategy_.counterweight, v.counterweight, p.counterweight, ElementKind::Counterweight);
  if (strategy_.central) {
    if (!v.central) throw InputError(file_, "/compensation/installed/central_spring", "missing installed central spring");
    p.central = v.central;
  }
  if (strategy_.pulley) {
    if (!v.pulley) throw InputError(file_, "/compensation/installed/pulley", "missing installed pulley");
    p.central = v.pulley;
  }
  return p;
}

CompensationValues CompensationModel::toInstalled(const CompensationParams& p) const {
  CompensationValues v;
  v.strategy = strategy_.name();
  v.torsion = p.torsion;
  v.extension = p.extension;
  v.counterweight = p.counterweight;
  (strategy_.pulley ? v.pulley : v.central) = p.central;
  return v;
}

bool installedCompensation(const Platform& platform, const DesignSpec& spec, InstalledCompensation& out) {
  if (!spec.compensation || spec.compensation->values.strategy.empty()) return false;
  std::string error;
  if (!parseStrategy(spec.compensation->values.strategy, out.strategy, error))
    throw InputError(spec.source_file, "/compensation/installed/strategy", error);
  if (out.strategy.none()) return false;
  const CompensationModel model(platform, spec, out.strategy);
  out.params = model.fromInstalled(spec.compensation->values);
  return true;
}

}  // namespace counterpoise
