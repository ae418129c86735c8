// Batched kinematics kernels (batch.hpp), compiled twice: for the baseline x86-64 (SSE2) and,
// where the compiler can, for x86-64-v3 (AVX2 and FMA), chosen at run time (batch.cpp). This file
// is included inside namespace counterpoise::simd_sse2 or ::simd_avx2. Every Eigen call is inlined (flatten),
// so the two copies share no out-of-line definition (tests/simd_objects_share_nothing.sh checks).
namespace {

using Mask = Eigen::Array<bool, kLanes, 1>;

// Eigen's expression templates must inline into these kernels to vectorise; GCC's size limits
// otherwise leave each lane-array statement as an out-of-line call (measured: 5x slower).
#if defined(__GNUC__)
#define CP_FLATTEN __attribute__((flatten))
#define CP_NOINLINE __attribute__((noinline))
#else
#define CP_FLATTEN
#define CP_NOINLINE
#endif

// The exact measure for one lane, as the scalar path computes it.
CP_NOINLINE bool exactWithinMargin(const Platform& m, const Pose& x) {
  PoseData pd;
  inverseKinematicsUnchecked(m, x, pd);
  return withinSingularityMarginExact(m, pd);
}

// Leg failure codes in the scalar path's order of checks: reach, crank limit, crank cone, platform cone.
enum LegCode : int { kOk = 0, kReach = 1, kCrank = 2, kConeCrank = 3, kConePlatform = 4 };

// r . axis >= cos(limit) |r|, compared in squares (as the scalar path does).
inline Mask outsideCone(const Lanes& dot, double cos_lim, const Lanes& r2) {
  const Lanes lim2 = cos_lim * cos_lim * r2;
  if (cos_lim >= 0) return (dot < 0) || (dot * dot < lim2);
  return (dot < 0) && (dot * dot > lim2);
}

// Cholesky of B - theta I succeeds (strictly positive pivots) on which lanes.
CP_FLATTEN Mask positiveDefiniteShifted(const Lanes B[6][6], const Lanes& theta) {
  Lanes L[6][6];
  Mask ok = Mask::Constant(true);
  for (int j = 0; j < 6; ++j) {
    Lanes dj = B[j][j] - theta;
    for (int k = 0; k < j; ++k) dj -= L[j][k] * L[j][k];
    ok = ok && (dj > 0);
    L[j][j] = dj.max(1e-300).sqrt();
    for (int i = j + 1; i < 6; ++i) {
      Lanes v = B[i][j];
      for (int k = 0; k < j; ++k) v -= L[i][k] * L[j][k];
      L[i][j] = v / L[j][j];
    }
  }
  return ok;
}

}  // namespace

CP_FLATTEN void inverseKinematicsBatch(const Platform& m, const PoseBatch& b, BatchData& d) {
  const double l = m.crank_length_m;
  const double sigma = m.branch_sign;
  LaneInts code[kLegs];
  for (int i = 0; i < kLegs; ++i) {
    const LegModel& L = m.legs[static_cast<std::size_t>(i)];
    LegLanes& g = d.legs[static_cast<std::size_t>(i)];
    Lanes dd[3];
    for (int r = 0; r < 3; ++r) {
      g.q[r] = b.R[3 * r] * L.p_PS_P(0) + b.R[3 * r + 1] * L.p_PS_P(1) + b.R[3 * r + 2] * L.p_PS_P(2);
      dd[r] = b.p[r] + g.q[r] - L.p_BO_B(r);
    }
    const Lanes A = dd[0] * L.u_B(0) + dd[1] * L.u_B(1) + dd[2] * L.u_B(2);
    const Lanes B = dd[0] * L.w_B(0) + dd[1] * L.w_B(1) + dd[2] * L.w_B(2);
    const Lanes rho2 = A * A + B * B;
    const Lanes K = (dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2] + l * l - L.rod_length_sq) / (2 * l);
    const Lanes disc = rho2 - K * K;
    const Mask reach_fail = !(disc >= 0) || !(rho2 > 0);
    const Lanes root = disc.max(0.0).sqrt();
    const Lanes inv_rho2 = 1.0 / rho2;
    g.c = (A * K + sigma * B * root) * inv_rho2;
    g.s = (B * K - sigma * A * root) * inv_rho2;
    for (int r = 0; r < 3; ++r) {
      g.e[r] = g.c * L.u_B(r) + g.s * L.w_B(r);
      g.de[r] = g.c * L.w_B(r) - g.s * L.u_B(r);
      g.r[r] = b.p[r] + g.q[r] - (L.p_BO_B(r) + l * g.e[r]);
    }
    // theta in [min, max] <=> cos(theta - mid) >= cos(half-range).
    const Mask crank_fail = (g.c * m.theta_mid_cos + g.s * m.theta_mid_sin) < m.theta_half_range_cos;
    const Lanes r2 = g.r[0] * g.r[0] + g.r[1] * g.r[1] + g.r[2] * g.r[2];
    Mask cone_c = Mask::Constant(false), cone_p = Mask::Constant(false);
    if (m.cone_cos_crank > -1.5) {
      const Vec3& ca = L.cone_axis_crank;
      Lanes dot = Lanes::Zero();
      for (int r = 0; r < 3; ++r) dot += g.r[r] * (ca(0) * g.e[r] + ca(1) * g.de[r] + ca(2) * L.a_B(r));
      cone_c = outsideCone(dot, m.cone_cos_crank, r2);
      if (m.cone_pin_crank) cone_c = cone_c || outsideCone(-dot, m.cone_cos_crank, r2);
    }
    if (m.cone_cos_platform > -1.5) {
      const Vec3& cp = L.cone_axis_P;
      Lanes dot = Lanes::Zero();
      for (int r = 0; r < 3; ++r) dot += g.r[r] * (b.R[3 * r] * cp(0) + b.R[3 * r + 1] * cp(1) + b.R[3 * r + 2] * cp(2));
      cone_p = outsideCone(dot, m.cone_cos_platform, r2);
      if (m.cone_pin_platform) cone_p = cone_p || outsideCone(-dot, m.cone_cos_platform, r2);
    }
    code[i] = reach_fail.select(LaneInts::Constant(kReach),
                                crank_fail.select(LaneInts::Constant(kCrank),
                                                  cone_c.select(LaneInts::Constant(kConeCrank),
                                                                cone_p.select(LaneInts::Constant(kConePlatform), LaneInts::Zero()))));
  }
  d.verdict.setConstant(-1);
  d.leg.setConstant(-1);
  for (int i = kLegs - 1; i >= 0; --i) {
    const Eigen::Array<bool, kLanes, 1> fail = code[i] != 0;
    d.verdict = fail.select(code[i] - 1, d.verdict);  // LegCode - 1 == Rejection
    d.leg = fail.select(LaneInts::Constant(i), d.leg);
  }
  // The collision rule, lane by lane on the solved legs (the scalar path's order: after the legs,
  // before the singularity margin).
  if (m.check_rod_rod || m.check_rod_crank)
    for (int lane = 0; lane < b.count; ++lane) {
      if (d.verdict(lane) >= 0) continue;
      std::array<Vec3, kLegs> O, C, S;
      for (int i = 0; i < kLegs; ++i) {
        const LegLanes& g = d.legs[static_cast<std::size_t>(i)];
        const LegModel& L = m.legs[static_cast<std::size_t>(i)];
        O[static_cast<std::size_t>(i)] = L.p_BO_B;
        for (int r = 0; r < 3; ++r) {
          C[static_cast<std::size_t>(i)](r) = L.p_BO_B(r) + m.crank_length_m * g.e[r](lane);
          S[static_cast<std::size_t>(i)](r) = b.p[r](lane) + g.q[r](lane);
        }
      }
      const CollisionHit h = findCollision(m, O, C, S);
      if (h.hit) {
        d.verdict(lane) = static_cast<int>(Rejection::Collision);
        d.leg(lane) = h.leg;
      }
    }

  // The dimensionless inverse Jacobian M, row i = [rhat / t, (q x rhat) / (t L_c)], t = rhat . de,
  // i.e. [r, (q x r) / L_c] / (r . de): no square root needed.
  Lanes W[6][6];
  const double inv_lc = 1.0 / m.characteristic_length_m;
  Mask finite = Mask::Constant(true);
  for (int i = 0; i < kLegs; ++i) {
    const LegLanes& g = d.legs[static_cast<std::size_t>(i)];
    const Lanes inv_t = 1.0 / (g.r[0] * g.de[0] + g.r[1] * g.de[1] + g.r[2] * g.de[2]);
    for (int r = 0; r < 3; ++r) W[i][r] = g.r[r] * inv_t;
    const Lanes sc = inv_t * inv_lc;
    W[i][3] = (g.q[1] * g.r[2] - g.q[2] * g.r[1]) * sc;
    W[i][4] = (g.q[2] * g.r[0] - g.q[0] * g.r[2]) * sc;
    W[i][5] = (g.q[0] * g.r[1] - g.q[1] * g.r[0]) * sc;
    for (int c = 0; c < 6; ++c) finite = finite && W[i][c].isFinite();
  }
  // Householder QR, M = H_0 ... H_5 R.
  for (int k = 0; k < 6; ++k) {
    Lanes n2 = Lanes::Zero();
    for (int r = k; r < 6; ++r) n2 += W[r][k] * W[r][k];
    const Lanes nrm = n2.sqrt();
    const Lanes alpha = (W[k][k] >= 0).select(-nrm, nrm);
    d.v[k][k] = W[k][k] - alpha;
    for (int r = k + 1; r < 6; ++r) d.v[k][r] = W[r][k];
    const Lanes vtv = n2 - W[k][k] * W[k][k] + d.v[k][k] * d.v[k][k];
    d.beta[k] = (vtv > 0).select(2.0 / vtv, Lanes::Zero());
    d.Rq[k][k] = alpha;
    d.inv_diag[k] = 1.0 / alpha;
    for (int j = k + 1; j < 6; ++j) {
      Lanes s = Lanes::Zero();
      for (int r = k; r < 6; ++r) s += d.v[k][r] * W[r][j];
      const Lanes f = d.beta[k] * s;
      for (int r = k; r < 6; ++r) W[r][j] -= f * d.v[k][r];
      d.Rq[k][j] = W[k][j];
    }
  }

  d.finite = finite;
}

CP_FLATTEN void singularityMarginBatch(const Platform& m, const PoseBatch& b, BatchData& d) {
  // The singularity margin (header comment): B = R^T R, sigma_max from ||B^2||_F.
  const Mask finite = d.finite;
  Lanes Bm[6][6];
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) {
      Lanes s = Lanes::Zero();
      for (int k = 0; k <= i; ++k) s += d.Rq[k][i] * d.Rq[k][j];
      Bm[i][j] = s;
      Bm[j][i] = s;
    }
  Lanes f2 = Lanes::Zero();
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) {
      Lanes s = Lanes::Zero();
      for (int k = 0; k < 6; ++k) s += Bm[i][k] * Bm[k][j];
      f2 += (i == j ? 1.0 : 2.0) * s * s;
    }
  const Lanes frob = f2.sqrt();                           // ||B^2||_F
  const Lanes upper2 = frob.sqrt();                       // >= sigma_max^2
  const Lanes lower2 = (frob / std::sqrt(6.0)).sqrt();    // <= sigma_max^2
  const double kmax = m.margin.max_condition_number;
  const double inv_k2 = std::isfinite(kmax) ? 1.0 / (kmax * kmax) : 0.0;
  const double smin2 = m.margin.min_singular_value ? *m.margin.min_singular_value * *m.margin.min_singular_value : 0.0;
  const Lanes tol = 1e-11 * upper2;  // rounding of B and of the Cholesky factorisation, with room to spare
  const Lanes accept_at = (upper2 * inv_k2).max(smin2) + tol;
  const Lanes reject_at = (lower2 * inv_k2).max(smin2) - tol;
  const Mask accept = finite && positiveDefiniteShifted(Bm, accept_at);
  const Mask reject = !finite || ((reject_at > 0) && !positiveDefiniteShifted(Bm, reject_at.max(0.0)));
  d.undecided = 0;
  for (int lane = 0; lane < kLanes; ++lane) {
    if (d.verdict(lane) >= 0 || lane >= b.count) continue;
    if (accept(lane)) continue;
    if (reject(lane)) {
      d.verdict(lane) = static_cast<int>(Rejection::NearSingular);
      continue;
    }
    // Between the bounds: the exact measure, as the scalar path computes it.
    ++d.undecided;
    if (!exactWithinMargin(m, b.pose(lane))) d.verdict(lane) = static_cast<int>(Rejection::NearSingular);
  }
}

CP_FLATTEN void solveTransposed(const BatchData& d, const Lanes rhs[6], Lanes mu[6]) {
  // M^T = R^T Q^T: y = R^-T rhs (forward substitution), mu = Q y = H_0 (H_1 (... H_5 y)).
  Lanes y[6];
  for (int k = 0; k < 6; ++k) {
    Lanes s = rhs[k];
    for (int j = 0; j < k; ++j) s -= d.Rq[j][k] * y[j];
    y[k] = s * d.inv_diag[k];
  }
  for (int k = 5; k >= 0; --k) {
    Lanes s = Lanes::Zero();
    for (int r = k; r < 6; ++r) s += d.v[k][r] * y[r];
    const Lanes f = d.beta[k] * s;
    for (int r = k; r < 6; ++r) y[r] -= f * d.v[k][r];
  }
  for (int k = 0; k < 6; ++k) mu[k] = y[k];
}

