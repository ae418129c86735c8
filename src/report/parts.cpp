#include "counterpoise/report/parts.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "counterpoise/design/interrupt.hpp"
#include "counterpoise/design/parse.hpp"
#include "counterpoise/optimisation/exchange.hpp"

namespace counterpoise {

extern const char* const kBuiltinTorsionPartsJson;
extern const char* const kBuiltinExtensionPartsJson;

PartCatalogues builtinPartCatalogues() {
  PartCatalogues c;
  c.torsion = parseTorsionPartsList(kBuiltinTorsionPartsJson, "designs/parts/torsion-springs.json (built in)");
  c.extension = parseExtensionPartsList(kBuiltinExtensionPartsJson, "designs/parts/extension-springs.json (built in)");
  return c;
}

namespace {

template <class P, class D>
std::vector<const P*> nearestBy(const std::vector<P>& parts, int count, D dist) {
  std::vector<std::pair<double, const P*>> order;
  for (const P& p : parts) {
    const double d = dist(p);
    if (std::isfinite(d)) order.push_back({d, &p});
  }
  const std::size_t take = std::min<std::size_t>(static_cast<std::size_t>(std::max(1, count)), order.size());
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(take), order.end(), [](const auto& a, const auto& b) {
    return a.first < b.first || (a.first == b.first && a.second->id < b.second->id);
  });
  std::vector<const P*> out;
  for (std::size_t k = 0; k < take; ++k) out.push_back(order[k].second);
  return out;
}

bool needed(const OptimiseResult& r, ElementKind k) {
  return r.strategy.has(k) && std::find(r.not_needed.begin(), r.not_needed.end(), k) == r.not_needed.end();
}

// One candidate design: the parts it uses and the design with their figures pinned.
struct Candidate {
  std::vector<ChosenPart> parts;
  std::unique_ptr<DesignSpec> spec;
  RefitResult refit;
  std::string label() const {
    std::string s;
    for (const ChosenPart& p : parts) s += (s.empty() ? "" : " + ") + p.id;
    return s;
  }
};

// What every catalogue entry has.
template <class P>
ChosenPart identity(const P& p, ElementKind element) {
  ChosenPart c;
  c.element = element;
  c.id = p.id;
  c.manufacturer = p.manufacturer;
  c.part_number = p.part_number;
  c.source = p.source;
  c.made_to_order = p.made_to_order;
  return c;
}

ChosenPart chosen(const TorsionPart& p) {
  ChosenPart c = identity(p, ElementKind::Torsion);
  c.rate = p.rate_Nm_per_rad;
  c.max_deflection_rad = p.max_deflection_rad;
  c.max_torque_Nm = p.max_torque_Nm;
  return c;
}

ChosenPart chosen(const ExtensionPart& p) {
  ChosenPart c = identity(p, ElementKind::Extension);
  c.rate = p.rate_N_per_m;
  c.initial_tension_N = p.initial_tension_N;
  c.free_length_m = p.free_length_m;
  c.max_extension_m = p.max_extension_m;
  c.tolerance_percent = p.rate_tolerance_percent;
  return c;
}

}  // namespace

std::vector<const TorsionPart*> nearestTorsionParts(const std::vector<TorsionPart>& parts, double k_ideal, int count) {
  if (!(k_ideal > 0)) return {};
  return nearestBy(parts, count, [&](const TorsionPart& p) { return std::abs(std::log(p.rate_Nm_per_rad / k_ideal)); });
}

std::vector<const ExtensionPart*> nearestExtensionParts(const std::vector<ExtensionPart>& parts, const ExtensionSpringSpec& design,
                                                        const ExtensionParams& ideal, double x_min, double x_max, int count) {
  // The ideal's force at the ends of its travel; a part placed (by its anchor) so that its
  // extension at the shortest length is x0 gives IT + k x0 and IT + k (x0 + travel). The x0 in
  // [0, max_extension - travel] that matches best: e1 = a + k x0, e2 = b + k x0 have the same
  // slope, so max(|e1|, |e2|) is least at k x0 = -(a + b) / 2, clamped.
  const double travel = std::max(0.0, x_max - x_min);
  const double f_lo = ideal.initial_tension_N + ideal.stiffness_N_per_m * x_min;
  const double f_hi = ideal.initial_tension_N + ideal.stiffness_N_per_m * x_max;
  const double scale = std::max({std::abs(f_lo), std::abs(f_hi), 1e-12});
  const Bound& l0 = design.bounds.free_length_m;
  return nearestBy(parts, count, [&](const ExtensionPart& p) {
    if (p.free_length_m < l0.lo || p.free_length_m > l0.hi) return std::numeric_limits<double>::infinity();
    const double a = p.initial_tension_N - f_lo, b = p.initial_tension_N + p.rate_N_per_m * travel - f_hi;
    // A part shorter in travel than the ideal (its mounting may still shorten the travel; the
    // re-solve decides) is placed at x0 = 0.
    const double x0 = std::clamp(-(a + b) / (2 * p.rate_N_per_m), 0.0, std::max(0.0, p.max_extension_m - travel));
    return std::max(std::abs(a + p.rate_N_per_m * x0), std::abs(b + p.rate_N_per_m * x0)) / scale;
  });
}

DesignSpec withTorsionPart(const DesignSpec& spec, const TorsionPart& part) {
  DesignSpec s = spec;
  TorsionSpringSpec& t = *s.compensation->torsion;
  t.bounds.stiffness_Nm_per_rad = Bound{part.rate_Nm_per_rad, part.rate_Nm_per_rad};
  t.max_deflection_rad = part.max_deflection_rad;
  t.max_torque_Nm = part.max_torque_Nm;
  return s;
}

DesignSpec withExtensionPart(const DesignSpec& spec, const ExtensionPart& part) {
  DesignSpec s = spec;
  ExtensionSpringSpec& e = *s.compensation->extension;
  e.bounds.stiffness_N_per_m = Bound{part.rate_N_per_m, part.rate_N_per_m};
  e.bounds.free_length_m = Bound{part.free_length_m, part.free_length_m};
  e.bounds.initial_tension_N = Bound{part.initial_tension_N, part.initial_tension_N};
  e.max_extension_m = part.max_extension_m;
  return s;
}

BuildableChoice chooseBuildable(OptimiseContext& ctx, const OptimiseResult& ideal, const PartCatalogues& cats, const PartsOptions& options) {
  BuildableChoice c;
  const Strategy& s = ideal.strategy;
  if (!ideal.summary.IsSolutionUsable() || s.none()) return c;
  const bool torsion = needed(ideal, ElementKind::Torsion), extension = needed(ideal, ElementKind::Extension);
  if (needed(ideal, ElementKind::Counterweight)) c.left_ideal.push_back("counterweight: a machined mass, made to the optimum (no catalogue)");
  if (needed(ideal, ElementKind::Central))
    c.left_ideal.push_back("central_spring: kept ideal; no catalogue choice for the central spring (docs/report.md section 4.4)");
  if (!torsion && !extension) return c;
  c.needed = true;
  const CompensationModel model(ctx.platform(), ctx.spec(), s);
  if (model.sets() != 1) {
    c.note = "the crank springs are not shared by all six motors (sharing per_leg or per_pair): no catalogue part chosen";
    return c;
  }

  // Candidates per element, then every combination of them (one element in the shipped strategies).
  std::vector<const TorsionPart*> tp;
  std::vector<const ExtensionPart*> ep;
  if (torsion) {
    tp = nearestTorsionParts(cats.torsion, ideal.params.torsion[0].stiffness_Nm_per_rad, options.nearest);
    if (tp.empty()) {
      c.note = "no torsion spring in the catalogue";
      return c;
    }
  }
  if (extension) {
    // The ideal spring's travel: its extension over each leg's crank-angle range in the workspace.
    const ExtensionParams& e = ideal.params.extension[0];
    double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min;
    for (const auto& [lo, hi] : ctx.thetaRange())
      for (int k = 0; k <= 256; ++k) {
        const double x = extensionLength(e, lo + (hi - lo) * k / 256.0) - e.free_length_m;
        x_min = std::min(x_min, x);
        x_max = std::max(x_max, x);
      }
    ep = nearestExtensionParts(cats.extension, *model.extension(), e, std::max(0.0, x_min), x_max, options.nearest);
    if (ep.empty()) {
      c.note = "no extension spring in the catalogue has its free length within the design's bounds";
      return c;
    }
  }
  std::vector<Candidate> cands;
  const std::size_t nt = torsion ? tp.size() : 1, ne = extension ? ep.size() : 1;
  for (std::size_t a = 0; a < nt; ++a)
    for (std::size_t b = 0; b < ne; ++b) {
      Candidate cd;
      DesignSpec spec = ctx.spec();
      if (torsion) {
        spec = withTorsionPart(spec, *tp[a]);
        cd.parts.push_back(chosen(*tp[a]));
      }
      if (extension) {
        spec = withExtensionPart(spec, *ep[b]);
        cd.parts.push_back(chosen(*ep[b]));
      }
      cd.spec = std::make_unique<DesignSpec>(std::move(spec));
      cands.push_back(std::move(cd));
    }
  c.candidates = static_cast<int>(cands.size());

  // Rank: a warm re-solve on the training samples each, in parallel.
  const int threads = options.threads > 0 ? options.threads : ctx.threads();
  parallelChunks(static_cast<int>(cands.size()), threads, [&](int b, int e, int) {
    for (int q = b; q < e; ++q) {
      throwIfInterrupted();
      Candidate& cd = cands[static_cast<std::size_t>(q)];
      cd.refit = refitOnTraining(ctx, s, *cd.spec, ideal.params, 1);
    }
  });
  std::vector<int> ok;
  for (int q = 0; q < static_cast<int>(cands.size()); ++q)
    if (cands[static_cast<std::size_t>(q)].refit.ok) ok.push_back(q);
  c.refits_ok = static_cast<int>(ok.size());
  if (ok.empty()) {
    c.note = "none of the " + std::to_string(cands.size()) + " nearest catalogue parts fits: " + cands[0].label() + ": " + cands[0].refit.message;
    return c;
  }
  std::stable_sort(ok.begin(), ok.end(), [&](int a, int b) {
    return cands[static_cast<std::size_t>(a)].refit.training_peak_Nm < cands[static_cast<std::size_t>(b)].refit.training_peak_Nm;
  });

  // The best few in full (peak search, limits everywhere); the best usable worst case wins.
  double best = std::numeric_limits<double>::infinity();
  std::string last_failure;
  for (std::size_t k = 0; k < ok.size() && static_cast<int>(k) < std::max(1, options.full_runs); ++k) {
    throwIfInterrupted();
    Candidate& cd = cands[static_cast<std::size_t>(ok[k])];
    OptimiseResult r = optimiseStrategy(ctx, s, threads, cd.spec.get(), &cd.refit.params);
    ++c.full_runs;
    if (!r.summary.IsSolutionUsable()) {
      last_failure = cd.label() + ": " + toString(r.summary.termination) + (r.summary.message.empty() ? "" : " (" + r.summary.message + ")");
      continue;
    }
    if (r.peak_worst_case_Nm < best) {
      best = r.peak_worst_case_Nm;
      c.result = std::move(r);
      c.parts = cd.parts;
      c.evaluated = true;
    }
  }
  if (!c.evaluated) c.note = "the full optimisation with the best-ranked parts failed: " + last_failure;
  return c;
}

}  // namespace counterpoise
