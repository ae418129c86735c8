#pragma once
#include <string>
#include <vector>

#include "counterpoise/design/parse.hpp"
#include "counterpoise/kinematics/kinematics.hpp"
#include "counterpoise/statics/statics.hpp"

namespace counterpoise::test {

// Absolute path of a file in the repository.
std::string repoPath(const std::string& relative);

Platform loadPlatform(const std::string& relative);

// Seeded random poses around home, inside the crank limits and cones, with a condition number
// below `max_condition`: the same seed always gives the same poses.
std::vector<Pose> randomReachablePoses(const Platform& m, int count, unsigned seed, double max_offset_m,
                                       double max_angle_rad, double max_condition = 60.0);

// Total gravitational potential energy (J) of cranks, rods, platform and payload case `load`,
// computed from the spec's masses at their own positions (independent of the model and statics code).
double potentialEnergy(const DesignSpec& spec, int load, const Vec6& theta, const Pose& pose);

// Perturbs a pose by a twist (v, w) in B: p += v, R = exp(w) R.
Pose applyTwist(const Pose& x, const Vec6& twist);

// The fields of one CSV line; a quoted field may hold commas (its quotes are dropped).
std::vector<std::string> csvFields(const std::string& line);

}  // namespace counterpoise::test
