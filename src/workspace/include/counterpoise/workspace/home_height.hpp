#pragma once
// Finding a home height (`counterpoise home`, docs/workspace.md "Finding home"): the height at
// which every crank sits at 0, the band of heights the rods reach at the home orientation, and
// the height whose workspace box holds the largest reachable fraction.
#include <array>
#include <string>
#include <vector>

#include "counterpoise/workspace/workspace.hpp"

namespace counterpoise {

struct HomeHeightCandidate {
  double z_m = 0;                 // home height (z of P in B)
  double reachable_fraction = 0;  // of the common draws in the workspace box around that home
};

struct HomeHeightReport {
  double design_z_m = 0;
  // Per leg, the height at the home x, y and orientation that puts the crank at theta = 0 (on the
  // upper solution, the platform above the crank tip); NaN when the rod is too short to reach
  // the crank tip's vertical there.
  std::array<double, kLegs> zero_crank_z_m{};
  bool zero_crank_common = false;   // every leg's height agrees (to 1e-9 m): one height for all
  double zero_crank_z_mean_m = 0;   // their mean (the suggestion when they do not agree)
  double zero_crank_spread_m = 0;   // max - min
  double zero_crank_min_m = 0, zero_crank_max_m = 0;
  bool zero_within_crank_limits = true;
  // Heights at the home x, y and orientation at which every leg is reachable (rod reach, crank
  // limits; the cones recentred at each height as they would be for that home), as an interval
  // around the zero-crank height or, failing that, the design's height. lo > hi when empty.
  double reach_lo_m = 0, reach_hi_m = -1;
  std::vector<HomeHeightCandidate> scan;  // evenly over [reach_lo, reach_hi]
  double best_z_m = 0, best_fraction = 0, design_fraction = 0;
  int draws = 0;
  unsigned seed = 0;
};

// The largest-workspace scan needs the design's workspace section (without it `scan` is empty);
// `draws` poses per height (the same offsets at
// every height), `heights` evenly spaced candidates.
HomeHeightReport suggestHomeHeight(const DesignSpec& spec, int draws = 4000, int heights = 41, unsigned seed = 1);

}  // namespace counterpoise
