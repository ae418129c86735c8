#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "counterpoise/kinematics/reachability.hpp"
#include "test_support.hpp"

namespace counterpoise {
namespace {

using test::loadPlatform;
using test::randomReachablePoses;

class Designs : public ::testing::TestWithParam<const char*> {};

TEST_P(Designs, InverseThenForwardRoundTripClosesToANanometre) {
  const Platform m = loadPlatform(GetParam());
  const auto poses = randomReachablePoses(m, 60, 11, 0.02, 0.15);
  ASSERT_EQ(poses.size(), 60u);
  PoseData d;
  for (const Pose& x : poses) {
    ASSERT_TRUE(inverseKinematics(m, x, d).ok());
    // Start from a guess a few mm and degrees away, as a user would.
    Vec6 t;
    t << 0.003, -0.002, 0.004, 0.03, -0.02, 0.04;
    const FkResult fk = forwardKinematics(m, crankAngles(d), test::applyTwist(x, t));
    ASSERT_TRUE(fk.ok()) << toString(fk.status);
    EXPECT_LT((fk.pose.p_BP_B - x.p_BP_B).norm(), 1e-9);
    EXPECT_LT((fk.pose.R_BP - x.R_BP).norm(), 1e-9);
  }
}

TEST_P(Designs, JacobiansAgreeWithFiniteDifferences) {
  const Platform m = loadPlatform(GetParam());
  const auto poses = randomReachablePoses(m, 20, 5, 0.02, 0.15);
  PoseData d, dp, dm;
  const double h = 1e-6;  // central differences: error ~ h^2
  for (const Pose& x : poses) {
    ASSERT_TRUE(inverseKinematics(m, x, d).ok());
    const Mat6 Jinv = inverseJacobian(d);
    Mat6 fd;
    for (int k = 0; k < 6; ++k) {
      Vec6 t = Vec6::Zero();
      t(k) = h;
      ASSERT_TRUE(inverseKinematicsUnchecked(m, test::applyTwist(x, t), dp).ok());
      ASSERT_TRUE(inverseKinematicsUnchecked(m, test::applyTwist(x, -t), dm).ok());
      fd.col(k) = (crankAngles(dp) - crankAngles(dm)) / (2 * h);
    }
    EXPECT_LT((Jinv - fd).norm(), 1e-6 * Jinv.norm());
    // Forward Jacobian: twist per unit crank rate, through forward kinematics.
    const Mat6 J = forwardJacobian(d);
    EXPECT_LT((J * Jinv - Mat6::Identity()).norm(), 1e-9);
    for (int k = 0; k < 6; ++k) {
      Vec6 th = crankAngles(d);
      th(k) += h;
      const FkResult a = forwardKinematics(m, th, x);
      th(k) -= 2 * h;
      const FkResult b = forwardKinematics(m, th, x);
      ASSERT_TRUE(a.ok() && b.ok());
      Vec6 twist;
      twist.head<3>() = (a.pose.p_BP_B - b.pose.p_BP_B) / (2 * h);
      const Eigen::AngleAxisd aa(a.pose.R_BP * b.pose.R_BP.transpose());
      twist.tail<3>() = aa.angle() * aa.axis() / (2 * h);
      EXPECT_LT((twist - J.col(k)).norm(), 1e-6 * J.col(k).norm() + 1e-9);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(SeedAndAsymmetric, Designs,
                         ::testing::Values("designs/seed-6rss.json", "tests/data/asymmetric.json"));

TEST(Kinematics, AsymmetricHomeReproducesTheCrankAnglesItWasBuiltFrom) {
  // make_asymmetric_design.py chose these angles and derived the rod lengths from them.
  const Platform m = loadPlatform("tests/data/asymmetric.json");
  PoseData d;
  ASSERT_TRUE(inverseKinematics(m, m.home, d).ok());
  const double deg[6] = {4.0, -7.0, 11.0, -2.5, 15.0, 1.0};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(d.legs[i].theta_rad() * 180 / M_PI, deg[i], 1e-6) << "leg " << i + 1;
}

TEST(Kinematics, SeedHomeIsSymmetric) {
  const Platform m = loadPlatform("designs/seed-6rss.json");
  PoseData d;
  ASSERT_TRUE(inverseKinematics(m, m.home, d).ok());
  for (int i = 1; i < 6; ++i) EXPECT_NEAR(d.legs[i].theta_rad(), d.legs[0].theta_rad(), 1e-12);
  // Reconstruction: cranks horizontal at home to within a fraction of a degree.
  EXPECT_LT(std::abs(d.legs[0].theta_rad()), 0.01);
}

TEST(Kinematics, UnreachablePosesSayWhy) {
  const Platform m = loadPlatform("designs/seed-6rss.json");
  PoseData d;
  // Far above home: no rod reaches.
  IkStatus st = inverseKinematics(m, poseFromOffset(m, Vec3(0, 0, 0.08), Vec3::Zero()), d);
  EXPECT_EQ(st.reason, LegFailure::RodCannotReach);
  EXPECT_GT(st.value, 0);
  EXPECT_NE(st.message(m).find("too short"), std::string::npos);
  // Down until the cranks pass their lower limit (-70 deg), but the rods still reach.
  bool saw_limit = false;
  for (double z = 0; z > -0.2 && !saw_limit; z -= 0.001) {
    st = inverseKinematics(m, poseFromOffset(m, Vec3(0, 0, z), Vec3::Zero()), d);
    if (st.reason == LegFailure::CrankLimit) saw_limit = true;
  }
  EXPECT_TRUE(saw_limit);
  EXPECT_NE(st.message(m).find("outside its limit -70 deg"), std::string::npos) << st.message(m);
}

TEST(Kinematics, CrankLimitClassifiesJustInsideAndJustOutside) {
  DesignSpec spec = loadDesignFile(test::repoPath("designs/seed-6rss.json"));
  spec.cones = {};  // so that only the crank limit can stop the descent
  const Platform m = buildPlatform(spec);
  PoseData d;
  // Lowering the platform lowers every crank; bisect on z for theta = lower limit (-70 deg).
  auto theta_at = [&](double z) {
    EXPECT_TRUE(inverseKinematicsUnchecked(m, poseFromOffset(m, Vec3(0, 0, z), Vec3::Zero()), d).ok());
    return d.legs[0].theta_rad();
  };
  double inside = 0.0, outside = -0.037;
  ASSERT_LT(theta_at(outside), m.theta_min_rad);
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (inside + outside);
    (theta_at(mid) > m.theta_min_rad ? inside : outside) = mid;
  }
  ASSERT_NEAR(theta_at(inside), m.theta_min_rad, 1e-9);
  EXPECT_TRUE(inverseKinematics(m, poseFromOffset(m, Vec3(0, 0, inside + 1e-7), Vec3::Zero()), d).ok());
  const IkStatus out = inverseKinematics(m, poseFromOffset(m, Vec3(0, 0, outside - 1e-7), Vec3::Zero()), d);
  EXPECT_EQ(out.reason, LegFailure::CrankLimit);
  EXPECT_DOUBLE_EQ(out.limit, m.theta_min_rad);
  EXPECT_LT(out.value, m.theta_min_rad);
}

TEST(Kinematics, JointConeLimitIsEnforced) {
  DesignSpec spec = loadDesignFile(test::repoPath("designs/seed-6rss.json"));
  spec.cones.platform_joint_rad = 5.0 * M_PI / 180;  // tight cone
  spec.cones.crank_joint_rad.reset();
  const Platform m = buildPlatform(spec);
  PoseData d;
  EXPECT_TRUE(inverseKinematics(m, m.home, d).ok());
  const IkStatus st = inverseKinematics(m, poseFromOffset(m, Vec3::Zero(), Vec3(0.2, 0, 0)), d);
  EXPECT_EQ(st.reason, LegFailure::PlatformJointCone);
  EXPECT_NEAR(st.limit, 5.0 * M_PI / 180, 1e-12);
  EXPECT_GT(st.value, st.limit);
  spec.cones.platform_joint_rad.reset();
  spec.cones.crank_joint_rad = 5.0 * M_PI / 180;
  const Platform m2 = buildPlatform(spec);
  EXPECT_EQ(inverseKinematics(m2, poseFromOffset(m2, Vec3::Zero(), Vec3(0.2, 0, 0)), d).reason,
            LegFailure::CrankJointCone);
}

TEST(Kinematics, ForwardKinematicsFromAnyReachableGuessReturnsTheConnectedConfiguration) {
  // Guesses far across the workspace are configurations themselves; continuation must bring the
  // answer back to the pose the crank angles came from, not to another assembly mode.
  const Platform m = loadPlatform("designs/seed-6rss.json");
  const auto poses = randomReachablePoses(m, 10, 3, 0.02, 0.15);
  const auto guesses = randomReachablePoses(m, 10, 4, 0.03, 0.3, 1e3);
  PoseData d;
  for (const Pose& x : poses) {
    ASSERT_TRUE(inverseKinematics(m, x, d).ok());
    for (const Pose& g : guesses) {
      const FkResult fk = forwardKinematics(m, crankAngles(d), g);
      ASSERT_TRUE(fk.ok()) << toString(fk.status);
      EXPECT_LT((fk.pose.p_BP_B - x.p_BP_B).norm(), 1e-9);
      EXPECT_LT((fk.pose.R_BP - x.R_BP).norm(), 1e-9);
    }
  }
}

TEST(Kinematics, ForwardKinematicsFromAnUnreachableGuessIsAValidConfigurationOrAFailure) {
  const Platform m = loadPlatform("designs/seed-6rss.json");
  const auto poses = randomReachablePoses(m, 10, 3, 0.02, 0.15);
  PoseData d, back;
  int failures = 0;
  for (const Pose& x : poses) {
    ASSERT_TRUE(inverseKinematics(m, x, d).ok());
    const Vec6 theta = crankAngles(d);
    for (double dz : {-0.30, -0.20, 0.15, 0.30}) {
      for (double roll : {0.0, 2.5}) {
        const Pose guess = poseFromOffset(m, Vec3(0, 0, dz), Vec3(roll, 0, 0));
        if (inverseKinematicsUnchecked(m, guess, back).ok()) continue;  // covered by the test above
        const FkResult fk = forwardKinematics(m, theta, guess);
        if (!fk.ok()) {
          ++failures;
          continue;
        }
        // Whatever it returns is a configuration of these crank angles on the design's branch.
        ASSERT_TRUE(inverseKinematicsUnchecked(m, fk.pose, back).ok());
        EXPECT_LT((crankAngles(back) - theta).cwiseAbs().maxCoeff(), 1e-9);
      }
    }
  }
  EXPECT_GT(failures, 0);  // hopeless starts are reported, not papered over
}

TEST(Kinematics, ForwardKinematicsReportsAnImpossibleTarget) {
  const Platform m = loadPlatform("designs/seed-6rss.json");
  Vec6 theta = Vec6::Constant(1.5);  // every crank near vertical: no platform pose closes the loops
  theta(0) = -1.5;
  const FkResult fk = forwardKinematics(m, theta, m.home);
  EXPECT_FALSE(fk.ok());
}

TEST(Kinematics, ConditionNumberGrowsTowardsASingularity) {
  const Platform m = loadPlatform("designs/seed-6rss.json");
  PoseData d;
  ASSERT_TRUE(inverseKinematics(m, m.home, d).ok());
  const double at_home = jacobianConditioning(m, d).condition_number;
  EXPECT_GT(at_home, 1.0);
  EXPECT_LT(at_home, 20.0);
  // Slide sideways until one rod lines up with its crank (a type-I singularity at the edge of
  // reach): bisect on x for the edge, then look just inside it.
  auto reach = [&](double x) {
    return inverseKinematicsUnchecked(m, poseFromOffset(m, Vec3(x, 0, 0.02), Vec3::Zero()), d).ok();
  };
  double in = 0, out = 0.2;
  ASSERT_FALSE(reach(out));
  for (int it = 0; it < 100; ++it) {
    const double mid = 0.5 * (in + out);
    (reach(mid) ? in : out) = mid;
  }
  ASSERT_TRUE(reach(in));
  EXPECT_GT(jacobianConditioning(m, d).condition_number, 1e4 * at_home);
}

// Joint limits about other axes (issue 15, item 5), against an independent geometric rule: the rod
// vector from the crank tip (pivot + l (cos t u + sin t w), t from the unlimited model) to the
// platform joint (p + R s_P, from the spec), its tilt from the plane normal to the motor axis
// asin(|r . a| / |r|) for the crank's pin joint, its angle to the platform normal R z for the
// platform's socket.
TEST(Kinematics, PinAndSocketJointsAboutChosenAxesMatchADirectGeometricCheck) {
  const DesignSpec spec = loadDesignFile(test::repoPath("tests/data/camera-ball-links.json"));
  ASSERT_TRUE(spec.cones.crank_joint.pin);
  ASSERT_EQ(spec.cones.crank_joint.axis, ConeAxisKind::CrankAxis);
  ASSERT_EQ(spec.cones.platform_joint.axis, ConeAxisKind::PlatformNormal);
  const double pin_deg = 25, socket_deg = 55;
  DesignSpec free_spec = spec;
  free_spec.cones = {};
  const Platform m = buildPlatform(spec), f = buildPlatform(free_spec);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  int compared = 0, pin_rejected = 0, socket_rejected = 0;
  for (int k = 0; k < 20000; ++k) {
    const Pose pose = poseFromOffset(m, Vec3(u(rng), u(rng), u(rng)) * 0.01, Vec3(u(rng), u(rng), u(rng)) * 0.5);
    PoseData df, dm;
    if (!inverseKinematics(f, pose, df).ok()) continue;  // reach and crank limits: not the point here
    bool pin_ok = true, socket_ok = true;
    for (int i = 0; i < kLegs; ++i) {
      const BaseLegSpec& b = spec.base[static_cast<std::size_t>(i)];
      const double t = df.legs[static_cast<std::size_t>(i)].theta_rad();
      const Vec3 w = b.axis_B.cross(b.crank_zero_B);
      const Vec3 tip = b.p_BO_B + spec.crank.length_m * (std::cos(t) * b.crank_zero_B + std::sin(t) * w);
      const Vec3 r = (pose.p_BP_B + pose.R_BP * spec.platform.p_PS_P[static_cast<std::size_t>(i)] - tip).normalized();
      pin_ok = pin_ok && std::asin(std::abs(r.dot(b.axis_B))) * 180 / M_PI <= pin_deg;
      socket_ok = socket_ok && std::acos(r.dot(pose.R_BP * Vec3::UnitZ())) * 180 / M_PI <= socket_deg;
    }
    const IkStatus st = inverseKinematics(m, pose, dm);
    ASSERT_EQ(st.ok(), pin_ok && socket_ok) << "pose " << k << ": " << st.message(m);
    if (!pin_ok) {
      ++pin_rejected;
      EXPECT_TRUE(st.reason == LegFailure::CrankJointCone || st.reason == LegFailure::PlatformJointCone);
    } else if (!socket_ok) {
      ++socket_rejected;
      EXPECT_EQ(st.reason, LegFailure::PlatformJointCone);
    }
    ++compared;
  }
  EXPECT_GT(compared, 10000);
  EXPECT_GT(pin_rejected, 500);
  EXPECT_GT(socket_rejected, 50);
  // The message says what a pin joint's limit is.
  const IkStatus st = inverseKinematics(m, poseFromOffset(m, Vec3(0.008, 0, -0.008), Vec3(0, 0, 30 * M_PI / 180)), *std::make_unique<PoseData>());
  EXPECT_NE(st.message(m).find("crank-end pin joint tilts"), std::string::npos) << st.message(m);
  EXPECT_NE(st.message(m).find("beyond its misalignment 25 deg"), std::string::npos) << st.message(m);
}

// A vector axis is used as given, and a socket axis that leaves the home rod outside its cone is
// an input error naming the limit.
TEST(Kinematics, AJointAxisThatExcludesHomeIsAnInputError) {
  DesignSpec spec = loadDesignFile(test::repoPath("tests/data/camera-ball-links.json"));
  spec.cones.platform_joint.axis = ConeAxisKind::Vector;
  spec.cones.platform_joint.vector = Vec3(1, 0, 0);  // along x_P: far from every home rod
  try {
    buildPlatform(spec);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.json_path(), "/joint_cone_limits/platform_joint_half_angle");
    EXPECT_NE(std::string(e.what()).find("the home pose is outside a joint's limit: leg"), std::string::npos) << e.what();
  }
  spec.cones.platform_joint.vector = Vec3(0, 0, 1);  // the platform normal, given as a vector
  const Platform a = buildPlatform(spec);
  spec.cones.platform_joint.axis = ConeAxisKind::PlatformNormal;
  const Platform b = buildPlatform(spec);
  for (int i = 0; i < kLegs; ++i) EXPECT_EQ(a.legs[static_cast<std::size_t>(i)].cone_axis_P, b.legs[static_cast<std::size_t>(i)].cone_axis_P);
}

}  // namespace
}  // namespace counterpoise

namespace counterpoise {
namespace {

// The screened singularity-margin decision equals the SVD's on 200 000 poses, with thresholds
// that put many of them near the boundary (condition-number limits 3 to 1000, a minimum
// singular value), and the screen leaves only a small fraction to the SVD.
TEST(Kinematics, ScreenedSingularityMarginDecidesExactlyAsTheSvd) {
  Platform m = test::loadPlatform("designs/seed-6rss.json");
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(-1, 1);
  long compared = 0, passes = 0, fails = 0;
  const double limits[] = {3, 5, 8, 12, 20, 50, 1000};
  for (int n = 0; n < 200000; ++n) {
    const Vec3 dp(0.03 * u(rng), 0.03 * u(rng), 0.02 * u(rng));
    const Vec3 rpy(0.5 * u(rng), 0.5 * u(rng), 0.6 * u(rng));
    PoseData d;
    if (!inverseKinematicsUnchecked(m, poseFromOffset(m, dp, rpy), d).ok()) continue;
    m.margin.max_condition_number = limits[n % 7];
    m.margin.min_singular_value.reset();
    if (n % 5 == 0) m.margin.min_singular_value = 0.2 + 0.1 * (n % 3);
    const bool exact = withinSingularityMarginExact(m, d);
    ASSERT_EQ(withinSingularityMargin(m, d), exact) << "pose " << n;
    ++compared;
    (exact ? passes : fails) += 1;
  }
  EXPECT_GT(compared, 100000);
  EXPECT_GT(passes, compared / 10);  // both outcomes well represented
  EXPECT_GT(fails, compared / 10);
}

// The segment distance against brute force: the minimum over a 1001 x 1001 grid of parameters is
// above the exact minimum by at most the grid's spacing times the segments' lengths; and
// closed-form cases (crossing, parallel, end to end) to rounding.
TEST(Collision, SegmentDistanceMatchesBruteForceAndClosedForms) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 30; ++k) {
    const Vec3 p0(u(rng), u(rng), u(rng)), p1(u(rng), u(rng), u(rng)), q0(u(rng), u(rng), u(rng)), q1(u(rng), u(rng), u(rng));
    const double exact = segmentDistance(p0, p1, q0, q1);
    double grid = 1e300;
    for (int i = 0; i <= 1000; ++i)
      for (int j = 0; j <= 1000; ++j) grid = std::min(grid, (p0 + (p1 - p0) * (i / 1000.0) - q0 - (q1 - q0) * (j / 1000.0)).norm());
    const double h = ((p1 - p0).norm() + (q1 - q0).norm()) / 1000.0;
    EXPECT_LE(exact, grid + 1e-15) << k;
    EXPECT_GE(exact, grid - h) << k;
  }
  EXPECT_NEAR(segmentDistance(Vec3(-1, 0, 0), Vec3(1, 0, 0), Vec3(0, -1, 0.3), Vec3(0, 1, 0.3)), 0.3, 1e-15);  // crossing at height 0.3
  EXPECT_NEAR(segmentDistance(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, 2, 0), Vec3(3, 2, 0)), 2.0, 1e-15);       // parallel, overlapping
  EXPECT_NEAR(segmentDistance(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(4, 0, 0), Vec3(5, 0, 0)), 3.0, 1e-15);         // collinear, apart
  EXPECT_NEAR(segmentDistance(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 1, 0), Vec3(2, 3, 0)), std::sqrt(2.0), 1e-15);  // end to end
  EXPECT_NEAR(segmentDistance(Vec3(1, 1, 1), Vec3(1, 1, 1), Vec3(0, 0, 0), Vec3(2, 0, 0)), std::sqrt(2.0), 1e-15);  // a point
}

// The collision rule on poses against a brute-force distance between sampled points of the rods
// and cranks (positions from the spec and the solved crank angles): where the sampled minimum is
// clearly below the limit the pose is rejected for collision, clearly above it is not.
TEST(Collision, TheRuleAgreesWithBruteForceDistancesOnPoses) {
  const DesignSpec spec = loadDesignFile(test::repoPath("tests/data/seed-thick-rods.json"));
  DesignSpec free_spec = spec;
  free_spec.rod.diameter_m.reset();
  free_spec.crank.width_m.reset();
  const Platform m = buildPlatform(spec), f = buildPlatform(free_spec);
  const double rod_d = *spec.rod.diameter_m, lim_rc = 0.5 * (*spec.rod.diameter_m + *spec.crank.width_m);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  int collide = 0, clear = 0;
  for (int k = 0; k < 3000; ++k) {
    const Pose pose = poseFromOffset(m, Vec3(u(rng), u(rng), u(rng)) * 0.04, Vec3(u(rng), u(rng), u(rng)) * 0.25);
    PoseData d;
    if (!inverseKinematics(f, pose, d).ok()) continue;
    std::array<std::vector<Vec3>, kLegs> rod, crank;
    for (int i = 0; i < kLegs; ++i) {
      const BaseLegSpec& b = spec.base[static_cast<std::size_t>(i)];
      const double t = d.legs[static_cast<std::size_t>(i)].theta_rad();
      const Vec3 tip = b.p_BO_B + spec.crank.length_m * (std::cos(t) * b.crank_zero_B + std::sin(t) * b.axis_B.cross(b.crank_zero_B));
      const Vec3 S = pose.p_BP_B + pose.R_BP * spec.platform.p_PS_P[static_cast<std::size_t>(i)];
      for (int s = 0; s <= 200; ++s) {
        rod[static_cast<std::size_t>(i)].push_back(tip + (S - tip) * (s / 200.0));
        crank[static_cast<std::size_t>(i)].push_back(b.p_BO_B + (tip - b.p_BO_B) * (s / 200.0));
      }
    }
    // Sampled minimum over-reads the exact one by at most half a sample spacing of each segment.
    double margin = 0, worst = 1e300;  // worst: the smallest (distance - limit)
    for (int i = 0; i < kLegs; ++i)
      for (int j = 0; j < kLegs; ++j) {
        if (i == j) continue;
        auto minDist = [](const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
          double best = 1e300;
          for (const Vec3& x : a)
            for (const Vec3& y : b) best = std::min(best, (x - y).norm());
          return best;
        };
        if (j > i) worst = std::min(worst, minDist(rod[static_cast<std::size_t>(i)], rod[static_cast<std::size_t>(j)]) - rod_d);
        worst = std::min(worst, minDist(rod[static_cast<std::size_t>(i)], crank[static_cast<std::size_t>(j)]) - lim_rc);
        margin = std::max(margin, 0.5 * ((rod[static_cast<std::size_t>(i)].back() - rod[static_cast<std::size_t>(i)].front()).norm() +
                                         (rod[static_cast<std::size_t>(j)].back() - rod[static_cast<std::size_t>(j)].front()).norm()) / 200.0);
      }
    PoseData dm;
    const PoseVerdict v = classifyPose(m, pose, dm);
    const bool rejected_for_collision = !v.reachable && v.reason == Rejection::Collision;
    if (worst < -margin) {
      EXPECT_TRUE(rejected_for_collision) << "pose " << k << " sampled clearance " << worst;
      ++collide;
    } else if (worst > 0) {
      EXPECT_FALSE(rejected_for_collision) << "pose " << k << " sampled clearance " << worst;
      ++clear;
    }
    if (k > 600 && collide > 20 && clear > 20) break;  // enough of both (the brute force is slow)
  }
  EXPECT_GT(collide, 20);
  EXPECT_GT(clear, 20);
}

}  // namespace
}  // namespace counterpoise
