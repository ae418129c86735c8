#include "counterpoise/optimisation/convex.hpp"

#include <ClpSimplex.hpp>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "counterpoise/design/interrupt.hpp"

namespace counterpoise {

namespace {

double wrapInto(double a, double lo) {
  while (a < lo) a += 2 * M_PI;
  while (a >= lo + 2 * M_PI) a -= 2 * M_PI;
  return a;
}

bool fixedGeometry(const CentralSpringSpec& c) {
  const auto& b = c.bounds;
  return b.anchor_depth_m.fixed() && b.anchor_x_m.fixed() && b.anchor_y_m.fixed() && b.attachment_x_m.fixed() && b.attachment_y_m.fixed() &&
         b.attachment_z_m.fixed();
}

bool fixedGeometry(const ExtensionSpringSpec& e) {
  const auto& b = e.bounds;
  return b.anchor_u_m.fixed() && b.anchor_w_m.fixed() && b.attach_radius_m.fixed() && b.attach_angle_rad.fixed();
}

// Columns of the LP and how the physical parameters follow from them.
struct Columns {
  struct Block {
    const ElementBlock* blk;
    int c0;        // first column (two per element; three for an extension spring)
  };
  std::vector<Block> blocks;
  int n = 1;  // column 0 is t / Ts
};

}  // namespace

bool hasConvexForm(const CompensationModel& m, const ExchangeOptions& o, std::string* why) {
  auto no = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (m.strategy().none()) return no("nothing to optimise");
  if (m.extension() && !fixedGeometry(*m.extension())) return no("an extension spring's free anchor or attachment enters the torque nonlinearly");
  if (o.rms_weight > 0) return no("the RMS term of the objective is not linear");
  if (const CounterweightSpec* c = m.counterweight()) {
    const auto& b = c->bounds;
    if (b.mass_kg.lo * b.arm_radius_m.lo > 0) return no("the counterweight's least mass times least arm is not zero (an annulus)");
    if (b.angle_offset_rad.hi - b.angle_offset_rad.lo > M_PI) return no("the counterweight's angle range exceeds 180 deg");
    // The LP's moment coordinates fix m r but not m r^2: with a price on inertia the arm is a
    // real choice (m r^2 = |m r| r), which the LP cannot make.
    if (o.inertia_weight_Nm_per_kgm2 > 0) return no("the inertia term prices m r^2, which is not linear in the moment m r");
  }
  if (const CentralSpringSpec* c = m.central())
    if (!fixedGeometry(*c)) return no("the central spring's anchor or attachment is free");
  return true;
}

namespace {

// The LP's columns and the part of its data the element bounds set: column bounds and the rows
// that bound one coordinate by another, with the sector's first arc cuts among them. An arc cut
// approximates the disc |(A, B)| <= m_hi r_hi: its tangent angle is not a bound's (RowTag).
struct LpRow {
  std::vector<int> idx;
  std::vector<double> val;
  double lo;
};

// What an LP row is, for the optimal value's sensitivity to the bounds: a working row (no bound
// in it), one of BoundData's fixed rows, or an arc cut of a counterweight's column block.
struct RowTag {
  int fixed = -1;  // index into BoundData::fixed_rows
  int arc_block = -1;
  double arc_phi = 0;
};

struct BoundData {
  Columns cols;
  std::vector<double> clo, chi;
  std::vector<LpRow> fixed_rows;
  std::vector<RowTag> tags;  // parallel to fixed_rows
};

// The disc's radius, m_hi r_hi (the counterweight's fields: mass, arm, angle).
double counterweightRhoMax(const ElementBlock& b) { return b.bounds[0].hi * b.bounds[1].hi; }

// An arc cut, tangent to the disc |(A, B)| <= rho_max at angle phi: (A cos phi + B sin phi) / rho_max <= 1.
LpRow arcCut(const Columns::Block& cb, double phi) {
  const double lim = counterweightRhoMax(*cb.blk);
  return LpRow{{cb.c0, cb.c0 + 1}, {-std::cos(phi) / lim, -std::sin(phi) / lim}, -1.0};
}

BoundData boundData(const ParameterLayout& L, double Ls) {
  BoundData d;
  Columns& cols = d.cols;
  for (const ElementBlock& b : L.blocks()) {
    Columns::Block cb{&b, cols.n};
    cols.n += b.kind == ElementKind::Extension ? 3 : 2;
    cols.blocks.push_back(cb);
  }
  d.clo.assign(static_cast<std::size_t>(cols.n), -COIN_DBL_MAX);
  d.chi.assign(static_cast<std::size_t>(cols.n), COIN_DBL_MAX);
  d.clo[0] = 0;
  std::vector<double>& clo = d.clo;
  std::vector<double>& chi = d.chi;
  auto boundRow = [&](LpRow r) {
    d.tags.push_back({static_cast<int>(d.fixed_rows.size())});
    d.fixed_rows.push_back(std::move(r));
  };
  for (std::size_t q = 0; q < cols.blocks.size(); ++q) {
    const Columns::Block& cb = cols.blocks[q];
    const ElementBlock& b = *cb.blk;
    const std::size_t a = static_cast<std::size_t>(cb.c0), bb = a + 1;
    if (b.kind == ElementKind::Torsion) {
      const Bound k = b.bounds[0], th0 = b.bounds[1];
      clo[a] = k.lo;
      chi[a] = k.hi;
      // a theta0_lo <= b <= a theta0_hi.
      boundRow({{static_cast<int>(bb), static_cast<int>(a)}, {1.0, -th0.lo}, 0.0});
      boundRow({{static_cast<int>(a), static_cast<int>(bb)}, {th0.hi, -1.0}, 0.0});
    } else if (b.kind == ElementKind::Counterweight) {
      const Bound gb = b.bounds[2];
      const double rho_max = counterweightRhoMax(b);
      clo[a] = clo[bb] = -rho_max;
      chi[a] = chi[bb] = rho_max;
      // The sector's edges: cross(e_lo, (A, B)) >= 0 and cross((A, B), e_hi) >= 0.
      boundRow({{static_cast<int>(a), static_cast<int>(bb)}, {-std::sin(gb.lo), std::cos(gb.lo)}, 0.0});
      boundRow({{static_cast<int>(a), static_cast<int>(bb)}, {std::sin(gb.hi), -std::cos(gb.hi)}, 0.0});
      // The arc: tangent cuts at both edges and the middle to start with.
      for (double phi : {gb.lo, 0.5 * (gb.lo + gb.hi), gb.hi}) {
        d.tags.push_back({-1, static_cast<int>(q), phi});
        d.fixed_rows.push_back(arcCut(cb, phi));
      }
    } else if (onPlatform(b.kind)) {
      clo[a] = b.bounds[0].lo;
      chi[a] = b.bounds[0].hi;
      clo[bb] = b.bounds[1].lo;
      chi[bb] = b.bounds[1].hi;
    } else if (b.kind == ElementKind::Extension) {
      // Fields: k (0), l0 (1), T0 (2). Columns T0, k, q.
      const Bound k = b.bounds[0], l0 = b.bounds[1], t0 = b.bounds[2];
      const std::size_t qc = a + 2;
      clo[a] = t0.lo;
      chi[a] = t0.hi;
      clo[bb] = k.lo;
      chi[bb] = k.hi;
      clo[qc] = std::min({0.0, k.lo * l0.lo, k.hi * l0.lo});
      chi[qc] = std::max({0.0, k.hi * l0.hi, k.lo * l0.hi});
      // k l0_lo <= q <= k l0_hi (rows of order one in length units).
      boundRow({{static_cast<int>(qc), static_cast<int>(bb)}, {1.0 / Ls, -l0.lo / Ls}, 0.0});
      boundRow({{static_cast<int>(bb), static_cast<int>(qc)}, {l0.hi / Ls, -1.0 / Ls}, 0.0});
    }
  }
  return d;
}


}  // namespace

ExchangeResult exchangeConvex(const RowEvaluator& e, WorkingSet& ws, const ExchangeOptions& o, ConvexDuals* duals) {
  ExchangeResult res;
  const CompensationModel& model = e.model();
  const ParameterLayout& L = e.layout();
  const double Ts = e.scales().torque_Nm;

  // Columns: t / Ts; torsion (a, b); counterweight (A, B); central (P, K); extension spring of
  // fixed geometry (T0, k, q) with q = k l0: tension T0 + k l - q, so tau = (T0 + k l - q) dl/dtheta.
  const double Ls = e.scales().length_m;
  BoundData bd = boundData(L, Ls);
  const Columns& cols = bd.cols;
  std::vector<double>& clo = bd.clo;
  std::vector<double>& chi = bd.chi;
  std::vector<double> obj(static_cast<std::size_t>(cols.n), 0.0);
  obj[0] = 1;
  const double max_extension_m = model.extension() ? model.extension()->max_extension_m : 0.0;
  // Physical parameters from the columns (geometry of a fixed central spring at its value).
  const std::vector<double> xmid = L.pack(model.neutral());
  auto physical = [&](const double* c) {
    std::vector<double> x = xmid;
    for (const auto& cb : cols.blocks) {
      const ElementBlock& b = *cb.blk;
      double* v = x.data() + b.offset;
      const double ca = c[cb.c0], cbv = c[cb.c0 + 1];
      if (b.kind == ElementKind::Torsion) {
        v[0] = std::max(b.bounds[0].lo, std::min(b.bounds[0].hi, ca));
        v[1] = ca > 1e-300 ? std::max(b.bounds[1].lo, std::min(b.bounds[1].hi, cbv / ca)) : 0.5 * (b.bounds[1].lo + b.bounds[1].hi);
      } else if (b.kind == ElementKind::Counterweight) {
        const Bound mb = b.bounds[0], rb = b.bounds[1], gb = b.bounds[2];
        const double rho = std::min(std::hypot(ca, cbv), counterweightRhoMax(b));
        const double m = std::max(mb.lo, rho / rb.hi);
        v[0] = std::min(mb.hi, m);
        v[1] = m > 0 ? std::max(rb.lo, std::min(rb.hi, rho / m)) : rb.hi;
        v[2] = rho > 0 ? std::max(gb.lo, std::min(gb.hi, wrapInto(std::atan2(cbv, ca), gb.lo - 1e-12))) : 0.5 * (gb.lo + gb.hi);
      } else if (onPlatform(b.kind)) {
        v[0] = std::max(b.bounds[0].lo, std::min(b.bounds[0].hi, ca));
        v[1] = std::max(b.bounds[1].lo, std::min(b.bounds[1].hi, cbv));
      } else if (b.kind == ElementKind::Extension) {
        // l0 = q / k. Without stiffness every free length gives the same torques, and the limits
        // ask only that the spring stay extended: l0 at the shortest length over the crank
        // angles held (within its bounds).
        const double k = std::max(b.bounds[0].lo, std::min(b.bounds[0].hi, cbv)), q = c[cb.c0 + 2];
        v[0] = k;
        v[2] = std::max(b.bounds[2].lo, std::min(b.bounds[2].hi, ca));
        double l0 = k > 1e-300 ? q / k : std::numeric_limits<double>::infinity();
        if (!(k > 1e-300)) {
          const ExtensionParams g = fromArray<ExtensionParamsT, double>(v);
          for (int leg = 0; leg < kLegs; ++leg)
            for (int bi : L.blocksOfLeg(leg))
              if (&L.blocks()[static_cast<std::size_t>(bi)] == &b)
                for (double th : e.theta().theta_rad[static_cast<std::size_t>(leg)]) l0 = std::min(l0, extensionLength(g, th));
          if (!std::isfinite(l0)) l0 = b.bounds[1].lo;
        }
        v[1] = std::max(b.bounds[1].lo, std::min(b.bounds[1].hi, l0));
      }
    }
    return x;
  };

  // A row's LP coefficients, from the same physics the rows use: each coordinate's coefficient
  // is the row's block function at a unit value of that coordinate.
  auto lpRow = [&](const Row& r, LpRow& out) -> bool {
    out.idx.clear();
    out.val.clear();
    std::vector<double> x = xmid;
    // Value with every linear coordinate zero (the constant part).
    auto setCoords = [&](const Columns::Block& cb, double ca, double cbv) {
      double* v = x.data() + cb.blk->offset;
      if (cb.blk->kind == ElementKind::Extension) {
        v[0] = cbv;  // k, with l0 = 0: tension T0 + k l
        v[1] = 0.0;
        v[2] = ca;   // T0
      } else if (cb.blk->kind == ElementKind::Torsion) {
        v[0] = ca;  // k
        v[1] = ca != 0 ? cbv / ca : 0.0;
      } else if (cb.blk->kind == ElementKind::Counterweight) {
        v[0] = std::hypot(ca, cbv);  // m with r = 1
        v[1] = 1.0;
        v[2] = std::atan2(cbv, ca);
      } else {
        v[0] = ca;
        v[1] = cbv;
      }
    };
    for (const auto& cb : cols.blocks) setCoords(cb, 0, 0);
    if (r.kind == RowKind::ExtensionAboveFree || r.kind == RowKind::ExtensionBelowMax) {
      // With l0 = 0 the rows give l / Ls and (max_extension - l) / Ls; in the columns they are
      // k l - q >= 0 and q + k (max_extension - l) >= 0, over Ls.
      const Columns::Block* ext = nullptr;
      for (const auto& cb : cols.blocks)
        if (cb.blk->kind == ElementKind::Extension)
          for (int b : L.blocksOfLeg(r.leg))
            if (&L.blocks()[static_cast<std::size_t>(b)] == cb.blk) ext = &cb;
      if (!ext) return false;
      const double v0 = e.value(r, x.data(), 0.0);
      const double l = r.kind == RowKind::ExtensionAboveFree ? v0 * Ls : max_extension_m - v0 * Ls;
      out.idx = {ext->c0 + 1, ext->c0 + 2};
      out.val = r.kind == RowKind::ExtensionAboveFree ? std::vector<double>{l / Ls, -1.0 / Ls}
                                                       : std::vector<double>{(max_extension_m - l) / Ls, 1.0 / Ls};
      out.lo = 0.0;
      return true;
    }
    const double t_coef = isTorqueRow(r.kind) ? 1.0 : 0.0;  // value is (t - ...) / Ts with t = Ts * col0
    const double base = e.value(r, x.data(), 0.0);
    out.idx.push_back(0);
    out.val.push_back(t_coef);
    for (const auto& cb : cols.blocks) {
      if (cb.blk->kind == ElementKind::Extension) {
        // tau = T0 dl + k l dl - q dl: unit T0, unit k (l0 = 0), and q's coefficient is -T0's.
        setCoords(cb, 1, 0);
        const double vt = e.value(r, x.data(), 0.0) - base;
        setCoords(cb, 0, 1);
        const double vk = e.value(r, x.data(), 0.0) - base;
        setCoords(cb, 0, 0);
        out.idx.insert(out.idx.end(), {cb.c0, cb.c0 + 1, cb.c0 + 2});
        out.val.insert(out.val.end(), {vt, vk, -vt});
      } else if (cb.blk->kind == ElementKind::Torsion) {
        // tau = a theta - b: unit a (b = 0), then unit b with a = 1 (theta0 = 1) minus the former.
        setCoords(cb, 1, 0);
        const double va = e.value(r, x.data(), 0.0) - base;
        setCoords(cb, 1, 1);
        const double vb = e.value(r, x.data(), 0.0) - base - va;
        setCoords(cb, 0, 0);
        out.idx.push_back(cb.c0);
        out.val.push_back(va);
        out.idx.push_back(cb.c0 + 1);
        out.val.push_back(vb);
      } else {
        setCoords(cb, 1, 0);
        const double va = e.value(r, x.data(), 0.0) - base;
        setCoords(cb, 0, 1);
        const double vb = e.value(r, x.data(), 0.0) - base;
        setCoords(cb, 0, 0);
        out.idx.push_back(cb.c0);
        out.val.push_back(va);
        out.idx.push_back(cb.c0 + 1);
        out.val.push_back(vb);
      }
    }
    out.lo = -base;
    // Rows with no variable (a central spring's stroke) cannot be fixed by the LP.
    bool any = t_coef != 0;
    for (std::size_t k = 1; k < out.val.size(); ++k) any = any || out.val[k] != 0;
    return any;
  };

  // Columns scaled to order one (x_j = sigma_j y_j), so that the simplex's absolute tolerances mean
  // the same for a 1e-3 kg m counterweight moment as for a 100 N preload.
  std::vector<double> sigma(static_cast<std::size_t>(cols.n), 1.0);
  for (int j = 1; j < cols.n; ++j) {
    const double m = std::max(std::abs(clo[static_cast<std::size_t>(j)]), std::abs(chi[static_cast<std::size_t>(j)]));
    if (std::isfinite(m) && m < COIN_DBL_MAX / 2 && m > 0) sigma[static_cast<std::size_t>(j)] = m;
  }
  for (const auto& cb : cols.blocks)
    if (cb.blk->kind == ElementKind::Torsion)  // b = k theta0 is bounded through its rows only
      sigma[static_cast<std::size_t>(cb.c0 + 1)] =
          sigma[static_cast<std::size_t>(cb.c0)] * std::max({1.0, std::abs(cb.blk->bounds[1].lo), std::abs(cb.blk->bounds[1].hi)});
  for (int j = 0; j < cols.n; ++j) {
    const std::size_t k = static_cast<std::size_t>(j);
    if (clo[k] > -COIN_DBL_MAX) clo[k] /= sigma[k];
    if (chi[k] < COIN_DBL_MAX) chi[k] /= sigma[k];
    obj[k] *= sigma[k];
  }
  ClpSimplex lp;
  lp.setLogLevel(0);
  lp.setPrimalTolerance(1e-10);
  lp.setDualTolerance(1e-10);
  lp.setPerturbation(100);  // no bound perturbation: cuts violated by 1e-9 must count
  lp.scaling(0);            // the columns are scaled above and the rows are of order one
  {
    std::vector<CoinBigIndex> start(static_cast<std::size_t>(cols.n) + 1, 0);
    lp.loadProblem(cols.n, 0, start.data(), nullptr, nullptr, clo.data(), chi.data(), obj.data(), nullptr, nullptr);
  }
  // Each LP row's tag (a working row's is the default), for the bounds' sensitivity.
  std::vector<RowTag> lp_tags;
  auto addRows = [&](const std::vector<LpRow>& rows, const std::vector<RowTag>* tags) {
    if (rows.empty()) return;
    for (std::size_t k = 0; k < rows.size(); ++k) lp_tags.push_back(tags ? (*tags)[k] : RowTag{});
    std::vector<double> lo, hi, val;
    std::vector<CoinBigIndex> starts{0};
    std::vector<int> idx;
    for (const LpRow& r : rows) {
      lo.push_back(r.lo);
      hi.push_back(COIN_DBL_MAX);
      idx.insert(idx.end(), r.idx.begin(), r.idx.end());
      for (std::size_t q = 0; q < r.val.size(); ++q) val.push_back(r.val[q] * sigma[static_cast<std::size_t>(r.idx[q])]);
      starts.push_back(static_cast<CoinBigIndex>(idx.size()));
    }
    lp.addRows(static_cast<int>(rows.size()), lo.data(), hi.data(), starts.data(), idx.data(), val.data());
  };
  addRows(bd.fixed_rows, &bd.tags);
  auto addWorking = [&](const std::vector<Row>& rows, std::string* problem) {
    std::vector<LpRow> out;
    LpRow lr;
    for (const Row& r : rows) {
      if (!lpRow(r, lr)) {
        if (e.value(r, xmid.data(), 0.0) < -o.tol && problem)
          *problem = std::string("a ") + toString(r.kind) + " row fails whatever the parameters (the geometry is fixed)";
        continue;
      }
      out.push_back(lr);
    }
    addRows(out, nullptr);
  };
  std::string problem;
  addWorking(ws.rows, &problem);
  if (!problem.empty()) {
    res.status = ExchangeStatus::DidNotConverge;
    res.solver_status = "infeasible_geometry";
    res.message = problem;
    return res;
  }
  bool first = true;
  const std::size_t add = 64;
  for (int round = 0; round < o.max_rounds * 4; ++round) {
    throwIfInterrupted();
    ++res.rounds;
    if (first) lp.primal();
    else lp.dual();
    if (!lp.isProvenOptimal()) lp.primal();
    first = false;
    res.iterations += lp.numberIterations();
    res.solver_status = lp.isProvenOptimal() ? "Clp_optimal" : "Clp_status_" + std::to_string(lp.status());
    if (!lp.isProvenOptimal()) {
      res.status = ExchangeStatus::SolverFailed;
      res.message = "the linear program is not solved (" + res.solver_status + ")";
      return res;
    }
    std::vector<double> cv(static_cast<std::size_t>(cols.n));
    for (int j = 0; j < cols.n; ++j) cv[static_cast<std::size_t>(j)] = lp.primalColumnSolution()[j] * sigma[static_cast<std::size_t>(j)];
    const double* c = cv.data();
    // The arc first: a cut where (A, B) leaves it.
    std::vector<LpRow> cuts;
    std::vector<RowTag> cut_tags;
    for (std::size_t q = 0; q < cols.blocks.size(); ++q) {
      const Columns::Block& cb = cols.blocks[q];
      if (cb.blk->kind != ElementKind::Counterweight) continue;
      const double A = c[cb.c0], B = c[cb.c0 + 1], rho = std::hypot(A, B);
      const double lim = counterweightRhoMax(*cb.blk);
      if (rho > lim * (1 + 1e-10) + 1e-300) {
        const double phi = std::atan2(B, A);
        cuts.push_back(arcCut(cb, phi));
        cut_tags.push_back({-1, static_cast<int>(q), phi});
      }
    }
    if (!cuts.empty()) {
      addRows(cuts, &cut_tags);
      continue;
    }
    res.x = physical(c);
    // The peak over the working set at these parameters, then every row of the pool.
    double t = 0;
    for (const Row& r : ws.rows)
      if (isTorqueRow(r.kind)) t = std::max(t, -e.value(r, res.x.data(), 0.0) * Ts);
    res.t_Nm = t;
    for (const Row& r : ws.rows)
      if (!isTorqueRow(r.kind) && e.value(r, res.x.data(), t) < -o.tol) {
        res.status = ExchangeStatus::DidNotConverge;
        res.message = std::string("a held ") + toString(r.kind) + " row is still violated after the linear program";
        return res;
      }
    const auto viol = scanViolations(e, res.x.data(), t, o.tol, add, o.threads);
    if (viol.empty()) {
      if (duals) {
        // Row duals are those of the rows as written (column scaling leaves them alone); a
        // scaled column's reduced cost is sigma times the unscaled one.
        duals->columns = cv;
        duals->reduced_costs.assign(static_cast<std::size_t>(cols.n), 0.0);
        for (int j = 0; j < cols.n; ++j)
          duals->reduced_costs[static_cast<std::size_t>(j)] = lp.dualColumnSolution()[j] / sigma[static_cast<std::size_t>(j)];
        const int m = lp.numberRows();
        duals->row_duals.assign(lp.dualRowSolution(), lp.dualRowSolution() + m);
        duals->row_fixed.resize(static_cast<std::size_t>(m));
        duals->row_arc_block.resize(static_cast<std::size_t>(m));
        duals->row_arc_phi.resize(static_cast<std::size_t>(m));
        for (std::size_t k = 0; k < static_cast<std::size_t>(m); ++k) {
          duals->row_fixed[k] = lp_tags[k].fixed;
          duals->row_arc_block[k] = lp_tags[k].arc_block;
          duals->row_arc_phi[k] = lp_tags[k].arc_phi;
        }
      }
      return res;
    }
    std::vector<Row> fresh;
    for (const auto& [v, r] : viol)
      if (ws.add(r)) fresh.push_back(r);
    if (fresh.empty()) {
      res.status = ExchangeStatus::DidNotConverge;
      res.message = "violated rows are all held already";
      return res;
    }
    addWorking(fresh, &problem);
    if (!problem.empty()) {
      res.status = ExchangeStatus::DidNotConverge;
      res.solver_status = "infeasible_geometry";
      res.message = problem;
      return res;
    }
  }
  res.status = ExchangeStatus::DidNotConverge;
  res.message = "no convergence of the linear program's exchange";
  return res;
}

double convexBoundSlope(const ParameterLayout& from, const ParameterLayout& to, double length_scale_m, const ConvexDuals& d,
                        double h) {
  const BoundData a = boundData(from, length_scale_m), b = boundData(to, length_scale_m);
  if (a.cols.n != b.cols.n || a.fixed_rows.size() != b.fixed_rows.size() || static_cast<int>(d.columns.size()) != a.cols.n)
    throw std::logic_error("convexBoundSlope: the two layouts differ in more than a bound");
  const double* x = d.columns.data();
  // The envelope theorem: d(t/Ts)/dp = sum_i y_i d(lo_i - A_i x)/dp + sum_j d_j d(bound_j)/dp at
  // the optimum (x, y, d) (Nocedal and Wright, Numerical Optimization, 2nd ed., sec. 12.8),
  // by the change of the bound-set data from one layout to the other.
  auto rowGap = [&](const LpRow& r) {
    double g = r.lo;
    for (std::size_t k = 0; k < r.idx.size(); ++k) g -= r.val[k] * x[r.idx[k]];
    return g;
  };
  double dG = 0;
  for (std::size_t i = 0; i < d.row_duals.size(); ++i) {
    const double y = d.row_duals[i];
    if (y == 0) continue;
    if (d.row_fixed[i] >= 0) {
      const std::size_t k = static_cast<std::size_t>(d.row_fixed[i]);
      dG += y * (rowGap(b.fixed_rows[k]) - rowGap(a.fixed_rows[k]));
    } else if (d.row_arc_block[i] >= 0) {
      const std::size_t q = static_cast<std::size_t>(d.row_arc_block[i]);
      dG += y * (rowGap(arcCut(b.cols.blocks[q], d.row_arc_phi[i])) - rowGap(arcCut(a.cols.blocks[q], d.row_arc_phi[i])));
    }
  }
  for (std::size_t j = 0; j < d.reduced_costs.size(); ++j) {
    const double dj = d.reduced_costs[j];
    if (dj == 0) continue;
    const double ba = dj > 0 ? a.clo[j] : a.chi[j], bb = dj > 0 ? b.clo[j] : b.chi[j];
    if (std::abs(ba) < COIN_DBL_MAX / 2 && std::abs(bb) < COIN_DBL_MAX / 2) dG += dj * (bb - ba);
  }
  return dG / h;
}

}  // namespace counterpoise
