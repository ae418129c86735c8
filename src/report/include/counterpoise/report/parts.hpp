#pragma once
// Real parts for an optimum (docs/report.md section 4.4): the torsion spring nearest the ideal
// rate in a parts list, with the mounting (neutral angle) re-optimised for the part's fixed rate
// within its deflection and torque limits.
#include <string>
#include <vector>

#include "counterpoise/compensation/compensation.hpp"
#include "counterpoise/workspace/workspace.hpp"

namespace counterpoise {

// designs/parts/torsion-springs.json, compiled in.
std::vector<TorsionPart> builtinTorsionParts();

struct TorsionChoice {
  bool evaluated = false;
  std::string note;  // why no part was chosen, or what limits the choice
  std::string id, manufacturer, part_number, source;
  bool made_to_order = false;
  double rate_Nm_per_rad = 0, neutral_angle_rad = 0;
  double max_deflection_rad = 0;    // the part's, after its torque limit (min(deflection, torque / rate))
  double deflection_used = 0;       // largest |theta - theta0| over the samples / max_deflection_rad
  double sampled_worst_case_Nm = 0;        // with the part, over the samples given
  double ideal_sampled_worst_case_Nm = 0;  // the ideal optimum over the same samples
  int candidates = 0, feasible = 0;        // parts tried (the nearest in rate) and those that fit the swing
};

// For a strategy with a torsion spring shared by all six motors: the `nearest` parts by
// |log(rate / ideal rate)|; for each, the neutral angle that minimises the largest motor torque
// over every sample and payload case in `sets` (the torque is affine in the neutral angle, so the
// largest |torque| is convex in it: ternary search), subject to every sample's deflection within
// the part's limit. The other elements stay at their optimum. The best part by that worst case.
TorsionChoice chooseTorsionPart(const Platform& platform, const CompensationModel& model, const CompensationParams& ideal,
                                const std::vector<const WorkspaceSamples*>& sets, const std::vector<TorsionPart>& parts, int nearest = 8);

}  // namespace counterpoise
