#pragma once
// Global optima where the problem is convex. In suitable coordinates these elements enter the
// motor torque linearly:
//   torsion spring   (a, b) = (k, k theta0):           tau = a theta - b,
//                    with a in [k_lo, k_hi], a theta0_lo <= b <= a theta0_hi;
//   counterweight    (A, B) = m r (cos gamma, sin gamma):
//                    tau = A (g_u sin theta - g_w cos theta) + B (g_u cos theta + g_w sin theta),
//                    with (A, B) in the sector |(A, B)| <= m_hi r_hi, gamma in [gamma_lo, gamma_hi]
//                    (convex when the sector spans at most 180 deg and m_lo r_lo = 0);
//   central spring of fixed geometry (preload P, stiffness K): tau = (P + K delta) w with delta
//                    and w fixed by the pose;
//   extension spring of fixed geometry (anchor and attachment) (T0, k, q) = (T0, k, k l0):
//                    tau = (T0 + k l - q) dl/dtheta, with k l0_lo <= q <= k l0_hi, and its limits
//                    l >= l0 and l <= l0 + max_extension as k l - q >= 0 and q + k (max_ext - l) >= 0.
// The minimax over the samples is then a linear program (the sector's arc by cutting planes,
// added until the arc holds to 1e-10), solved exactly by Clp's simplex in the exchange loop.
// The result maps back with the longest allowed arm (the least added mass: m = max(m_lo, rho /
// r_hi), r = rho / m), theta0 = b / a and l0 = q / k (for k = 0, the shortest length held).
#include <string>
#include <vector>

#include "counterpoise/optimisation/exchange.hpp"

namespace counterpoise {

// Whether the strategy has this convex form under the design's bounds; `why_not` says why not.
bool hasConvexForm(const CompensationModel& model, const ExchangeOptions& options, std::string* why_not = nullptr);

// The LP's optimum and multipliers where the exchange converged (unscaled columns), for the
// optimal value's slope in a bound (convexBoundSlope).
struct ConvexDuals {
  std::vector<double> columns;
  std::vector<double> reduced_costs;  // per column
  std::vector<double> row_duals;      // per LP row
  std::vector<int> row_fixed;         // the row's index among the rows the bounds set, or -1
  std::vector<int> row_arc_block;     // an arc cut's counterweight block (in column order), or -1
  std::vector<double> row_arc_phi;    // that cut's tangent angle
};

ExchangeResult exchangeConvex(const RowEvaluator& e, WorkingSet& ws, const ExchangeOptions& o, ConvexDuals* duals = nullptr);

// d(t / Ts)/dp of the LP's optimum in a bound p, from its multipliers `d` at p and the LP data of
// two layouts of the same strategy whose only difference is that bound, moved by h from `from` to
// `to` (either side of p: a central difference of data that are not all linear in p). The
// envelope theorem, first order.
double convexBoundSlope(const ParameterLayout& from, const ParameterLayout& to, double length_scale_m, const ConvexDuals& d,
                        double h);

}  // namespace counterpoise
