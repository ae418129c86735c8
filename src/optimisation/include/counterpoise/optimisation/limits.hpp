#pragma once
// What limits a design: the bounds the optimum sits on, and how much the worst case would fall if
// each were relaxed by 10 %. Each active bound gets a re-solve with that bound relaxed (by Clp for
// a convex strategy, else Ipopt warm from the optimum; on the working pool of the final solve: the
// training samples plus the poses the peak search added, no new search), and the first-order
// estimate from the base solve's multipliers (Nocedal & Wright, Numerical Optimization, 2nd ed.,
// Sec. 12.8: the derivative of the optimal value with respect to the bound).
#include <string>
#include <vector>

#include "counterpoise/optimisation/exchange.hpp"

namespace counterpoise {

struct BoundLimit {
  ElementKind element = ElementKind::Torsion;
  const FieldInfo* field = nullptr;
  bool upper = false;          // the upper bound (else the lower)
  int sets_at_bound = 0;       // parameter sets sitting on it (of the sharing mode's sets)
  double bound = 0;            // SI, the field's unit
  double relaxed = 0;          // the bound moved 10 % outward: 10 % of |bound|, or of the range when the bound is 0
  bool of_range = false;       // the step is 10 % of the range (the bound is 0)
  double worst_case_Nm = 0;           // re-solve at the design's bounds, over the working pool
  double relaxed_worst_case_Nm = 0;   // re-solve with this bound relaxed, same pool
  double change_percent = 0;          // 100 (relaxed - base) / base: negative lowers the worst case
  double multiplier_change_percent = 0;  // the bound's multiplier (Ipopt's, or the LP's by convexBoundSlope) times the relaxation, same scale
  bool solved = false;                // both re-solves converged
  std::string status;                 // the relaxed re-solve's outcome, in words
};

// The active bounds at parameters x (flat, ParameterLayout order) of the strategy's model on
// `pool`, biggest effect first. Bounds fixed by the design (lo == hi) are not limits; nor is a
// force-like parameter's lower bound at zero (the element's own floor: "not needed", not a bound
// to relax).
std::vector<BoundLimit> activeBoundLimits(const Platform& platform, const DesignSpec& spec, const Strategy& strategy,
                                          const SamplePool& pool, const ThetaPoints& theta, const RowScales& scales,
                                          const ExchangeOptions& options, const std::vector<double>& x, double relax_fraction = 0.1);

// The design's bound of one element parameter (field index in kFields order); nullptr when the
// design has no such element.
Bound* compensationBound(CompensationSpec& spec, ElementKind element, int field);

}  // namespace counterpoise
