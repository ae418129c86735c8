// The batched kinematics and statics against the scalar path: the same verdicts, the same
// torques to 1e-12, and the singularity screen's decision equal to the exact SVD decision.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "counterpoise/kinematics/batch.hpp"
#include "counterpoise/statics/batch_statics.hpp"
#include "test_support.hpp"

namespace counterpoise {
namespace {

using test::loadPlatform;

// Poses scattered well beyond the reachable set, so every rejection reason occurs.
std::vector<Pose> scatteredPoses(const Platform& m, int n, unsigned seed, double offset_m, double angle_rad) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Pose> out;
  for (int k = 0; k < n; ++k)
    out.push_back(poseFromOffset(m, Vec3(u(rng), u(rng), u(rng)) * offset_m, Vec3(u(rng), u(rng), u(rng)) * angle_rad));
  return out;
}

struct Named {
  const char* file;
  double offset_m, angle_rad;
};
const Named kDesigns[] = {{"designs/seed-6rss.json", 0.06, 0.4},
                          {"designs/motion-sim-rotary.json", 0.25, 0.3},
                          {"designs/camera-positioner.json", 0.03, 0.6},
                          {"tests/data/asymmetric.json", 0.05, 0.4},
                          {"tests/data/camera-ball-links.json", 0.03, 0.6},
                          {"tests/data/seed-thick-rods.json", 0.03, 0.2}};

TEST(Batch, VerdictsAndTorquesEqualTheScalarPath) {
  for (const Named& nd : kDesigns) {
    const Platform m = loadPlatform(nd.file);
    const std::vector<Pose> poses = scatteredPoses(m, 20000, 5, nd.offset_m, nd.angle_rad);
    PoseBatch b;
    BatchData d;
    std::array<Lanes, 6> tau;
    int reachable = 0, compared = 0;
    std::array<int, kRejectionKinds> seen{};
    for (std::size_t k0 = 0; k0 < poses.size(); k0 += kLanes) {
      b.count = static_cast<int>(std::min<std::size_t>(kLanes, poses.size() - k0));
      for (int k = 0; k < b.count; ++k) b.set(k, poses[k0 + static_cast<std::size_t>(k)]);
      b.fill();
      classifyBatch(m, b, d);
      for (int load = 0; load < static_cast<int>(m.loads.size()); ++load) {
        exactGravityTorquesBatch(m, b, d, load, tau.data());
        for (int k = 0; k < b.count; ++k) {
          const Pose& x = poses[k0 + static_cast<std::size_t>(k)];
          PoseData pd;
          const PoseVerdict v = classifyPose(m, x, pd);
          ASSERT_EQ(v.reachable, d.verdict(k) < 0) << nd.file << " pose " << k0 + static_cast<std::size_t>(k);
          if (!v.reachable) {
            ASSERT_EQ(static_cast<int>(v.reason), d.verdict(k));
            ASSERT_EQ(v.leg, d.leg(k));
            if (load == 0) ++seen[static_cast<std::size_t>(v.reason)];
            continue;
          }
          if (load == 0) ++reachable;
          const Vec6 scalar = exactGravityTorques(m, pd, x, load);
          const double scale = scalar.cwiseAbs().maxCoeff();
          for (int i = 0; i < 6; ++i) EXPECT_NEAR(tau[static_cast<std::size_t>(i)](k), scalar(i), 1e-12 * scale) << nd.file;
          ++compared;
          if (load == 0) {
            const Vec6 th = crankAngles(d, k), ts = crankAngles(pd);
            for (int i = 0; i < 6; ++i) EXPECT_NEAR(th(i), ts(i), 1e-12);
          }
        }
      }
    }
    EXPECT_GT(reachable, 1000) << nd.file;
    EXPECT_GT(compared, 1000) << nd.file;
    EXPECT_GT(seen[static_cast<std::size_t>(Rejection::RodCannotReach)] + seen[static_cast<std::size_t>(Rejection::CrankLimit)], 100)
        << nd.file;
    if (std::string(nd.file).find("thick-rods") != std::string::npos) {
      EXPECT_GT(seen[static_cast<std::size_t>(Rejection::Collision)], 100);
    }
    if (std::string(nd.file).find("ball-links") != std::string::npos) {
      EXPECT_GT(seen[static_cast<std::size_t>(Rejection::CrankJointCone)], 100);
    }
  }
}

TEST(Batch, AnyWrenchGivesTheScalarTorques) {
  const Platform m = loadPlatform("designs/seed-6rss.json");
  const std::vector<Pose> poses = test::randomReachablePoses(m, 64, 9, 0.03, 0.2);
  PoseBatch b;
  BatchData d;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (std::size_t k0 = 0; k0 < poses.size(); k0 += kLanes) {
    b.count = kLanes;
    for (int k = 0; k < kLanes; ++k) b.set(k, poses[k0 + static_cast<std::size_t>(k)]);
    classifyBatch(m, b, d);
    Lanes W[6], tau[6];
    std::vector<Vec6> w(kLanes);
    for (int k = 0; k < kLanes; ++k) {
      w[static_cast<std::size_t>(k)] << u(rng), u(rng), u(rng), 0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng);
      for (int c = 0; c < 6; ++c) W[c](k) = w[static_cast<std::size_t>(k)](c);
    }
    exactTorquesFromWrenchBatch(m, d, W, tau);
    for (int k = 0; k < kLanes; ++k) {
      PoseData pd;
      ASSERT_TRUE(classifyPose(m, poses[k0 + static_cast<std::size_t>(k)], pd).reachable);
      Vec6 scalar;
      exactTorquesFromWrench(m, pd, w[static_cast<std::size_t>(k)], scalar);
      for (int i = 0; i < 6; ++i) EXPECT_NEAR(tau[i](k), scalar(i), 1e-12 * scalar.cwiseAbs().maxCoeff());
    }
  }
}

// The screen decides most poses from bounds and hands the rest to the SVD; over a million poses
// its decision is the exact one every time, for a tight and a loose margin and a singular-value limit.
TEST(Batch, SingularityScreenDecidesExactlyAsTheSvdOnAMillionPoses) {
  DesignSpec spec = loadDesignFile(test::repoPath("designs/seed-6rss.json"));
  spec.cones = {};
  spec.crank.min_angle_rad = -M_PI;
  spec.crank.max_angle_rad = M_PI;
  struct Margin {
    std::optional<double> kmax, smin;
  };
  const Margin margins[] = {{12.0, {}}, {30.0, {}}, {{}, 0.6}};
  long decided_by_bounds = 0, total = 0;
  for (const Margin& mg : margins) {
    spec.workspace->max_condition_number = mg.kmax;
    spec.workspace->min_singular_value = mg.smin;
    const Platform m = buildPlatform(spec);
    const std::vector<Pose> poses = scatteredPoses(m, 480000, 17, 0.035, 0.3);
    PoseBatch b;
    BatchData d;
    for (std::size_t k0 = 0; k0 < poses.size(); k0 += kLanes) {
      b.count = static_cast<int>(std::min<std::size_t>(kLanes, poses.size() - k0));
      for (int k = 0; k < b.count; ++k) b.set(k, poses[k0 + static_cast<std::size_t>(k)]);
      b.fill();
      classifyBatch(m, b, d);
      for (int k = 0; k < b.count; ++k) {
        PoseData pd;
        if (!inverseKinematics(m, poses[k0 + static_cast<std::size_t>(k)], pd).ok()) continue;
        ++total;
        const bool exact = withinSingularityMargin(m, pd);
        ASSERT_EQ(exact, d.verdict(k) < 0) << "pose " << k0 + static_cast<std::size_t>(k);
      }
      decided_by_bounds -= d.undecided;
    }
  }
  decided_by_bounds += total;
  EXPECT_GE(total, 1000000);
  std::printf("screen decided %ld of %ld poses without the SVD\n", decided_by_bounds, total);
  // Most poses never need the SVD.
  EXPECT_GT(static_cast<double>(decided_by_bounds) / static_cast<double>(total), 0.95);
}

}  // namespace
}  // namespace counterpoise
