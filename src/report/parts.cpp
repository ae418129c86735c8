#include "counterpoise/report/parts.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "counterpoise/design/parse.hpp"

namespace counterpoise {

extern const char* const kBuiltinTorsionPartsJson;

std::vector<TorsionPart> builtinTorsionParts() { return parseTorsionPartsList(kBuiltinTorsionPartsJson, "designs/parts/torsion-springs.json (built in)"); }

TorsionChoice chooseTorsionPart(const Platform& m, const CompensationModel& model, const CompensationParams& ideal,
                                const std::vector<const WorkspaceSamples*>& sets, const std::vector<TorsionPart>& parts, int nearest) {
  TorsionChoice c;
  if (!model.strategy().torsion) return c;
  if (model.sets() != 1) {
    c.note = "the torsion springs are not shared by all six motors (sharing per_leg or per_pair): no part chosen";
    return c;
  }
  if (parts.empty()) {
    c.note = "the parts list is empty";
    return c;
  }
  const double k_ideal = ideal.torsion[0].stiffness_Nm_per_rad;
  if (!(k_ideal > 0)) {
    c.note = "the ideal torsion spring has no rate: not needed";
    return c;
  }
  // Per sample and payload case: total torque = a + theta0 * b (affine in the neutral angle), and
  // the crank angles for the deflection limit.
  std::vector<Vec6> a, b;
  double th_min = std::numeric_limits<double>::infinity(), th_max = -th_min;
  PoseData d;
  CompensationParams p0 = ideal, p1 = ideal;
  p0.torsion[0].neutral_angle_rad = 0;
  p1.torsion[0].neutral_angle_rad = 1;
  // With rate 1: the part's rate scales the spring's torque (k (theta - theta0) is linear in k).
  p0.torsion[0].stiffness_Nm_per_rad = p1.torsion[0].stiffness_Nm_per_rad = 1;
  CompensationParams pz = ideal;
  pz.torsion[0].stiffness_Nm_per_rad = 0;
  std::vector<Vec6> rest, s0, s1;  // the other elements, and the unit-rate spring at theta0 = 0 and 1
  std::vector<std::size_t> first;  // index of each sample's first payload case in `rest`
  for (const WorkspaceSamples* w : sets)
    for (std::size_t k = 0; k < w->size(); ++k) {
      const Pose& pose = w->samples[k].pose;
      inverseKinematicsUnchecked(m, pose, d);
      const Vec6 th = crankAngles(d);
      th_min = std::min(th_min, th.minCoeff());
      th_max = std::max(th_max, th.maxCoeff());
      const Vec6 other = model.torques(d, pose, pz);
      s0.push_back(model.torques(d, pose, p0) - other);
      s1.push_back(model.torques(d, pose, p1) - other);
      first.push_back(rest.size());
      for (int l = 0; l < w->loads; ++l) rest.push_back(w->torque(k, l) + other);
    }
  if (rest.empty()) {
    c.note = "no samples";
    return c;
  }
  c.evaluated = true;
  // The ideal optimum over the same samples.
  auto worst = [&](double k, double t0) {
    double best = 0;
    for (std::size_t j = 0; j < first.size(); ++j) {
      const Vec6 spring = k * (s0[j] + t0 * (s1[j] - s0[j]));
      const std::size_t e = j + 1 < first.size() ? first[j + 1] : rest.size();
      for (std::size_t q = first[j]; q < e; ++q) best = std::max(best, (rest[q] + spring).cwiseAbs().maxCoeff());
    }
    return best;
  };
  c.ideal_sampled_worst_case_Nm = worst(k_ideal, ideal.torsion[0].neutral_angle_rad);
  // The nearest parts by rate.
  std::vector<const TorsionPart*> order;
  for (const TorsionPart& p : parts) order.push_back(&p);
  auto dist = [&](const TorsionPart* p) { return std::abs(std::log(p->rate_Nm_per_rad / k_ideal)); };
  const std::size_t take = std::min<std::size_t>(static_cast<std::size_t>(std::max(1, nearest)), order.size());
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(take), order.end(), [&](const TorsionPart* x, const TorsionPart* y) {
    return dist(x) < dist(y) || (dist(x) == dist(y) && x->id < y->id);
  });
  double best = std::numeric_limits<double>::infinity();
  std::string why_none;
  for (std::size_t q = 0; q < take; ++q) {
    const TorsionPart& part = *order[q];
    ++c.candidates;
    // Every sample's deflection |theta - theta0| within the part's limit: theta0 in [th_max - D, th_min + D].
    const double D = std::min(part.max_deflection_rad, part.max_torque_Nm / part.rate_Nm_per_rad);
    const double lo = th_max - D, hi = th_min + D;
    if (lo > hi) {
      if (why_none.empty())
        why_none = fmt::format("the nearest parts deflect too little for the cranks' swing over the workspace ({:.3g} deg; {} allows {:.3g} deg)",
                               (th_max - th_min) * 180 / M_PI, part.id, 2 * D * 180 / M_PI);
      continue;
    }
    ++c.feasible;
    // Ternary search of the convex largest |torque| on [lo, hi], to 1e-9 rad.
    double x0 = lo, x1 = hi;
    for (int it = 0; it < 100 && x1 - x0 > 1e-9; ++it) {
      const double m1 = x0 + (x1 - x0) / 3, m2 = x1 - (x1 - x0) / 3;
      if (worst(part.rate_Nm_per_rad, m1) <= worst(part.rate_Nm_per_rad, m2))
        x1 = m2;
      else
        x0 = m1;
    }
    const double t0 = 0.5 * (x0 + x1), w = worst(part.rate_Nm_per_rad, t0);
    if (w < best) {
      best = w;
      c.id = part.id;
      c.manufacturer = part.manufacturer;
      c.part_number = part.part_number;
      c.source = part.source;
      c.made_to_order = part.made_to_order;
      c.rate_Nm_per_rad = part.rate_Nm_per_rad;
      c.neutral_angle_rad = t0;
      c.max_deflection_rad = D;
      c.deflection_used = std::max(std::abs(th_max - t0), std::abs(th_min - t0)) / D;
      c.sampled_worst_case_Nm = w;
    }
  }
  if (c.feasible == 0) {
    c.evaluated = false;
    c.note = why_none;
  }
  return c;
}

}  // namespace counterpoise
