#include "counterpoise/optimisation/peak_search.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <unsupported/Eigen/AutoDiff>
#include <algorithm>
#include <cmath>
#include <limits>

namespace counterpoise {

namespace {

using AD = Eigen::AutoDiffScalar<Vec6>;
using Vec3A = Vec3T<AD>;
using Mat3A = Mat3T<AD>;

AD var(double v, int i) { return AD(v, 6, i); }

// The margin every constraint keeps inside its limit (rad, or relative): far below anything that
// matters for a torque, far above the round-off of writing a pose out and reading it back.
constexpr double kMargin = 1e-10;
Vec6 grad(const AD& a) { return a.derivatives().size() == 6 ? Vec6(a.derivatives()) : Vec6::Zero(); }

// ---- A small dense QP: min g.d + d.H.d / 2 s.t. a_j . d >= b_j, by the primal active-set method
// from d = 0 (feasible: every b_j <= 0), the working set's null space by QR.
constexpr int kMaxRows = 64;

struct QpResult {
  Vec6 d = Vec6::Zero();
  std::array<double, kMaxRows> lambda{};  // multipliers of the rows in the final working set
  std::array<bool, kMaxRows> active{};
};

// Householder QR of A's first k columns (the others zero) in plain loops (Golub and Van Loan,
// Matrix Computations, 4th ed., Algorithms 5.1.1 and 5.2.1): Q orthogonal, its first k columns
// spanning those of A, and R upper triangular in its first k rows and columns, zero elsewhere.
// Eigen's HouseholderQR gives the same factors; at this size its block expressions cost more
// than the arithmetic.
void householderQr(const Mat6& A, int k, Mat6& Q, Mat6& R) {
  double M[6][6], v[6][6], tau[6];
  for (int c = 0; c < 6; ++c)
    for (int i = 0; i < 6; ++i) M[c][i] = c < k ? A(i, c) : 0.0;  // M[column][row]
  for (int j = 0; j < k; ++j) {
    double sigma = 0;
    for (int i = j + 1; i < 6; ++i) sigma += M[j][i] * M[j][i];
    const double c0 = M[j][j];
    for (int i = 0; i < 6; ++i) v[j][i] = 0;
    v[j][j] = 1;
    if (sigma <= std::numeric_limits<double>::min()) {
      tau[j] = 0;
    } else {
      const double beta = -std::copysign(std::sqrt(c0 * c0 + sigma), c0);
      for (int i = j + 1; i < 6; ++i) v[j][i] = M[j][i] / (c0 - beta);
      tau[j] = (beta - c0) / beta;
      M[j][j] = beta;
      for (int i = j + 1; i < 6; ++i) M[j][i] = 0;
    }
    for (int c = j + 1; c < k; ++c) {
      double w = 0;
      for (int i = j; i < 6; ++i) w += v[j][i] * M[c][i];
      w *= tau[j];
      for (int i = j; i < 6; ++i) M[c][i] -= w * v[j][i];
    }
  }
  Q.setIdentity();
  for (int j = k - 1; j >= 0; --j)
    for (int c = 0; c < 6; ++c) {
      double w = 0;
      for (int i = j; i < 6; ++i) w += v[j][i] * Q(i, c);
      w *= tau[j];
      for (int i = j; i < 6; ++i) Q(i, c) -= w * v[j][i];
    }
  for (int c = 0; c < 6; ++c)
    for (int i = 0; i < 6; ++i) R(i, c) = c < k && i <= c ? M[c][i] : 0.0;
}

// Fixed-size throughout: the working set's k rows are the first k columns of a 6 x 6 matrix whose
// other columns are zero, and the reduced systems are padded with identity rows, so no step
// allocates or sizes a matrix at run time.
// `reach` bounds every coordinate of every step (the trust region, held by rows of the QP): a row
// with b_j < -2 reach |a_j|_1 holds with room to spare at every point the iterates can reach, so it
// can never block a step nor enter the working set, and is not looked at.
QpResult solveQp(const Mat6& H, const Vec6& g, int m, const std::array<Vec6, kMaxRows>& a, const std::array<double, kMaxRows>& b,
                 double reach) {
  QpResult out;
  std::array<int, 6> W{};
  std::array<bool, kMaxRows> held{};
  std::array<int, kMaxRows> live;
  int n_live = 0;
  for (int j = 0; j < m; ++j)
    if (!(b[static_cast<std::size_t>(j)] < -2 * reach * a[static_cast<std::size_t>(j)].lpNorm<1>())) live[static_cast<std::size_t>(n_live++)] = j;
  int k = 0;
  Vec6& d = out.d;
  // The working set's factors, kept while it does not change (a step that no row blocks leaves it
  // as it was): the same numbers as factorising again.
  Mat6 At, Q, Rw, Z;
  Eigen::LDLT<Mat6> fact;
  int factored_k = -1;
  std::array<int, 6> factored_W{};
  for (int it = 0; it < 200; ++it) {
    if (k != factored_k || !std::equal(W.begin(), W.begin() + k, factored_W.begin())) {
      At.setZero();
      for (int j = 0; j < k; ++j) At.col(j) = a[static_cast<std::size_t>(W[static_cast<std::size_t>(j)])];
      householderQr(At, k, Q, Rw);
      if (k == 0) {
        fact.compute(H);
      } else if (k < 6) {
        // Null-space step: Z = Q's last 6 - k columns; the first k coordinates are padding.
        Z = Q;
        Z.leftCols(k).setZero();
        Mat6 Hz = Z.transpose() * H * Z;
        for (int j = 0; j < k; ++j) Hz(j, j) = 1;
        fact.compute(Hz);
      }
      factored_k = k;
      factored_W = W;
    }
    const Vec6 gd = g + H * d;
    Vec6 p = Vec6::Zero();
    // With no row held, Q is the identity: the step is the plain Newton one.
    if (k == 0)
      p = -fact.solve(gd);
    else if (k < 6)
      p = -Z * fact.solve(Z.transpose() * gd);
    if (p.norm() <= 1e-13 * (1 + d.norm())) {
      // Multipliers: A_W^T lambda = gd (least squares through the QR, R padded with identity).
      Vec6 lam = Vec6::Zero();
      if (k > 0) {
        Mat6 R = Rw;
        Vec6 qtg = Q.transpose() * gd;
        for (int j = k; j < 6; ++j) {
          R.row(j).setZero();
          R.col(j).setZero();
          R(j, j) = 1;
          qtg(j) = 0;
        }
        lam = R.triangularView<Eigen::Upper>().solve(qtg);
      }
      int worst = -1;
      double wl = -1e-12;
      for (int j = 0; j < k; ++j)
        if (lam(j) < wl) {
          wl = lam(j);
          worst = j;
        }
      if (worst < 0) {
        for (int j = 0; j < k; ++j) {
          out.lambda[static_cast<std::size_t>(W[static_cast<std::size_t>(j)])] = lam(j);
          out.active[static_cast<std::size_t>(W[static_cast<std::size_t>(j)])] = true;
        }
        return out;
      }
      held[static_cast<std::size_t>(W[static_cast<std::size_t>(worst)])] = false;
      for (int j = worst; j + 1 < k; ++j) W[static_cast<std::size_t>(j)] = W[static_cast<std::size_t>(j + 1)];
      --k;
      continue;
    }
    double alpha = 1.0;
    int block = -1;
    for (int q = 0; q < n_live; ++q) {
      const int j = live[static_cast<std::size_t>(q)];
      if (held[static_cast<std::size_t>(j)]) continue;
      const double ap = a[static_cast<std::size_t>(j)].dot(p);
      if (ap < -1e-15) {
        const double aj = (b[static_cast<std::size_t>(j)] - a[static_cast<std::size_t>(j)].dot(d)) / ap;
        if (aj < alpha) {
          alpha = std::max(0.0, aj);
          block = j;
        }
      }
    }
    d += alpha * p;
    if (block >= 0) {
      // Keep the working set independent (a dependent row is implied by the others): the new row
      // counts when its part outside the held rows' span (Q's last 6 - k columns) is above
      // round-off, the threshold a full-pivoting QR's rank would apply (6 eps of the largest column).
      bool independent = false;
      if (k < 6) {
        const Vec6& ab = a[static_cast<std::size_t>(block)];
        double largest = ab.norm();
        for (int j = 0; j < k; ++j) largest = std::max(largest, At.col(j).norm());
        independent = (Q.transpose() * ab).tail(6 - k).norm() > 6 * std::numeric_limits<double>::epsilon() * largest;
      }
      if (independent) {
        W[static_cast<std::size_t>(k++)] = block;
        held[static_cast<std::size_t>(block)] = true;
      }
      else if (alpha == 0.0)
        break;  // degenerate: stop at a feasible point
    }
  }
  return out;
}

}  // namespace

PeakSearch::PeakSearch(const Platform& platform, const WorkspaceSpec& ws, const CompensationModel* model,
                       const CompensationParams* params)
    : m_(platform), ws_(ws), model_(model), params_(params) {
  for (int k = 0; k < 3; ++k) {
    lo_(k) = ws.position_m[static_cast<std::size_t>(k)].lo;
    hi_(k) = ws.position_m[static_cast<std::size_t>(k)].hi;
  }
  if (ws.orientation_kind == OrientationLimitKind::RpyBox) {
    for (int k = 0; k < 3; ++k) {
      lo_(3 + k) = ws.rpy_rad[static_cast<std::size_t>(k)].lo;
      hi_(3 + k) = ws.rpy_rad[static_cast<std::size_t>(k)].hi;
    }
  } else {
    lo_(3) = lo_(4) = -ws.max_tilt_rad;
    hi_(3) = hi_(4) = ws.max_tilt_rad;
    lo_(5) = ws.yaw_rad.lo;
    hi_(5) = ws.yaw_rad.hi;
  }
  for (int k = 0; k < 6; ++k) scale_(k) = std::max(hi_(k) - lo_(k), k < 3 ? 1e-6 * m_.crank_length_m : 1e-6);
  // The box's faces, a hair inside (see kMargin).
  for (int k = 0; k < 6; ++k) {
    const double in = std::min(kMargin * scale_(k), 0.25 * (hi_(k) - lo_(k)));
    lo_(k) += in;
    hi_(k) -= in;
  }
}

SearchEvaluation PeakSearch::evaluate(const SearchTarget& target, const Vec6& c) const {
  SearchEvaluation ev;
  AD ca[6];
  for (int k = 0; k < 6; ++k) ca[k] = var(c(k), k);
  Vec3A p;
  Mat3A R;
  poseFromWorkspaceCoordinatesT<AD>(m_, ws_, ca, p, R);
  auto addConstraint = [&](const AD& v) {
    ev.g[static_cast<std::size_t>(ev.constraints)] = v.value();
    ev.dg[static_cast<std::size_t>(ev.constraints)] = grad(v);
    ++ev.constraints;
  };
  // Rod reach, for every leg, normalised by l^2.
  const double l = m_.crank_length_m;
  std::array<LegDataT<AD>, kLegs> legs;
  bool reach = true;
  for (int i = 0; i < kLegs; ++i) {
    const LegQuadraticT<AD> z = legQuadratic(m_, i, p, R);
    addConstraint(z.disc / (l * l));
    reach = reach && solveLegT<AD>(m_, i, p, R, legs[static_cast<std::size_t>(i)]);
  }
  if (!reach) return ev;
  ev.reachable = true;
  // Crank limits, cones. Each constraint keeps a hair's margin (kMargin) inside its limit, so that
  // a pose the search returns stays reachable when written out as text and read back.
  std::array<AD, kLegs> theta;
  for (int i = 0; i < kLegs; ++i) {
    const LegDataT<AD>& L = legs[static_cast<std::size_t>(i)];
    theta[static_cast<std::size_t>(i)] = L.theta_rad();
    addConstraint(theta[static_cast<std::size_t>(i)] - m_.theta_min_rad - kMargin);
    addConstraint(m_.theta_max_rad - kMargin - theta[static_cast<std::size_t>(i)]);
    const AD rn = sqrt(L.r_B.squaredNorm());
    if (m_.cone_cos_crank > -1.5) {
      const Vec3& ca3 = m_.legs[static_cast<std::size_t>(i)].cone_axis_crank;
      const Vec3A ax = ca3(0) * L.e_B + ca3(1) * L.de_B + ca3(2) * m_.legs[static_cast<std::size_t>(i)].a_B.cast<AD>();
      addConstraint(L.r_B.dot(ax) / rn - m_.cone_cos_crank - kMargin);
      if (m_.cone_pin_crank) addConstraint(-L.r_B.dot(ax) / rn - m_.cone_cos_crank - kMargin);
    }
    if (m_.cone_cos_platform > -1.5) {
      const Vec3A ax = R * m_.legs[static_cast<std::size_t>(i)].cone_axis_P.cast<AD>();
      addConstraint(L.r_B.dot(ax) / rn - m_.cone_cos_platform - kMargin);
      if (m_.cone_pin_platform) addConstraint(-L.r_B.dot(ax) / rn - m_.cone_cos_platform - kMargin);
    }
  }
  // The dimensionless inverse Jacobian M and its singular values' derivatives, u^T dM v.
  Eigen::Matrix<AD, 6, 6> M;
  Mat6 M0;
  for (int i = 0; i < kLegs; ++i) {
    const LegDataT<AD>& L = legs[static_cast<std::size_t>(i)];
    const AD inv_t = 1.0 / L.r_B.dot(L.de_B);
    const Vec3A qr = L.q_B.cross(L.r_B);
    for (int k = 0; k < 3; ++k) {
      M(i, k) = L.r_B(k) * inv_t;
      M(i, 3 + k) = qr(k) * inv_t / m_.characteristic_length_m;
    }
  }
  for (int r = 0; r < 6; ++r)
    for (int k = 0; k < 6; ++k) M0(r, k) = M(r, k).value();
  const bool kmax_finite = std::isfinite(m_.margin.max_condition_number);
  if (kmax_finite || m_.margin.min_singular_value) {
    // Far from the margin (kappa below half its limit, sigma_min above twice its limit, proved by
    // a Cholesky factorisation of B - c I with B = M^T M and sigma_max^2 <= ||B^2||_F^(1/2), as in
    // the batched screen) the constraints are inactive: their lower bounds 1/2 and 1 stand in,
    // without the SVD. Near it, the exact singular values and their derivatives u^T dM v.
    const Mat6 B = M0.transpose() * M0;
    const double upper2 = std::sqrt((B * B).norm());
    double c = 0;
    if (kmax_finite) c = std::max(c, 4 * upper2 / (m_.margin.max_condition_number * m_.margin.max_condition_number));
    if (m_.margin.min_singular_value) c = std::max(c, 4 * *m_.margin.min_singular_value * *m_.margin.min_singular_value);
    const Eigen::LLT<Mat6> far((B - (c * (1 + 1e-9) + 1e-12 * upper2) * Mat6::Identity()).eval());
    if (M0.allFinite() && far.info() == Eigen::Success) {
      if (kmax_finite) addConstraint(AD(0.5 - kMargin, Vec6::Zero()));
      if (m_.margin.min_singular_value) addConstraint(AD(1.0 - kMargin, Vec6::Zero()));
    } else {
      const Eigen::JacobiSVD<Mat6> svd(M0, Eigen::ComputeFullU | Eigen::ComputeFullV);
      const Vec6 sv = svd.singularValues();
      Vec6 ds_max, ds_min;
      for (int d = 0; d < 6; ++d) {
        Mat6 dM;
        for (int r = 0; r < 6; ++r)
          for (int k = 0; k < 6; ++k) dM(r, k) = M(r, k).derivatives()(d);
        ds_max(d) = svd.matrixU().col(0).dot(dM * svd.matrixV().col(0));
        ds_min(d) = svd.matrixU().col(5).dot(dM * svd.matrixV().col(5));
      }
      if (kmax_finite) {
        // 1 - kappa / kmax, kappa = s_max / s_min.
        const double kappa = sv(0) / sv(5);
        addConstraint(AD(1.0 - kMargin - kappa / m_.margin.max_condition_number,
                         Vec6(-(ds_max * sv(5) - sv(0) * ds_min) / (sv(5) * sv(5)) / m_.margin.max_condition_number)));
      }
      if (m_.margin.min_singular_value)
        addConstraint(AD(sv(5) / *m_.margin.min_singular_value - 1.0 - kMargin, Vec6(ds_min / *m_.margin.min_singular_value)));
    }
  }
  if (ws_.orientation_kind == OrientationLimitKind::TiltCone && ws_.max_tilt_rad > 0)
    addConstraint(1.0 - kMargin - (ca[3] * ca[3] + ca[4] * ca[4]) / (ws_.max_tilt_rad * ws_.max_tilt_rad));

  // The objective.
  AD f(0.0);
  switch (target.kind) {
    case SearchObjective::CrankAngle: f = theta[static_cast<std::size_t>(target.leg)]; break;
    case SearchObjective::CentralLength: {
      const CentralParams& cp = *params_->central;
      const CentralParamsT<AD> q = castParams<AD, CentralParamsT>(cp);
      f = centralState<AD>(q, *model_->central(), p, R, m_.home).length_m;
      break;
    }
    case SearchObjective::MotorTorque: {
      // tau_i = -m_tip l g . de_i - J_theta_i lambda_i + tau_c(theta_i), J_x^T lambda = W, with
      // d lambda = J_x^-T (dW - dJ_x^T lambda) from one factorisation.
      const LoadCase& lc = m_.loads[static_cast<std::size_t>(target.load)];
      const Vec3 F = lc.body_mass_kg * m_.g_B;
      Eigen::Matrix<AD, 6, 1> W;
      const Vec3A arm = R * lc.body_com_P.cast<AD>();
      const Vec3A mom = arm.cross(F.cast<AD>());
      for (int k = 0; k < 3; ++k) {
        W(k) = AD(F(k), Vec6::Zero());
        W(3 + k) = mom(k);
      }
      if (model_ && params_ && model_->hasCentral()) {
        const CentralParams& cp = *params_->central;
        const CentralParamsT<AD> q = castParams<AD, CentralParamsT>(cp);
        W += centralState<AD>(q, *model_->central(), p, R, m_.home).wrench;
      }
      Eigen::Matrix<AD, 6, 6> Jx;
      for (int i = 0; i < kLegs; ++i) {
        const LegDataT<AD>& L = legs[static_cast<std::size_t>(i)];
        const Vec3A qr = L.q_B.cross(L.r_B);
        for (int k = 0; k < 3; ++k) {
          Jx(i, k) = L.r_B(k);
          Jx(i, 3 + k) = qr(k);
        }
      }
      Mat6 A0;
      Vec6 W0;
      for (int r = 0; r < 6; ++r) {
        W0(r) = W(r).value();
        for (int k = 0; k < 6; ++k) A0(r, k) = Jx(k, r).value();  // J_x^T
      }
      const Eigen::PartialPivLU<Mat6> lu(A0);
      const Vec6 lam0 = lu.solve(W0);
      const int i = target.leg;
      const LegDataT<AD>& L = legs[static_cast<std::size_t>(i)];
      // Adjoint: d lambda_i = v . (dW - dJ_x^T lambda0) with J_x v = e_i, one solve for all six
      // directions (plain loops: AD arithmetic here was slower than the six solves it replaces).
      const Vec6 v = lu.transpose().solve(Vec6::Unit(i));
      double dl[6] = {0, 0, 0, 0, 0, 0};
      for (int r = 0; r < 6; ++r) {
        const double vr = v(r);
        if (W(r).derivatives().size() == 6) {
          const double* dw = W(r).derivatives().data();
          for (int d = 0; d < 6; ++d) dl[d] += vr * dw[d];
        }
        for (int k = 0; k < 6; ++k) {
          if (Jx(k, r).derivatives().size() != 6) continue;
          const double w_rk = vr * lam0(k);
          const double* dj = Jx(k, r).derivatives().data();
          for (int d = 0; d < 6; ++d) dl[d] -= w_rk * dj[d];
        }
      }
      const Vec6 dlam_i = Eigen::Map<const Vec6>(dl);
      const AD lam_i(lam0(i), dlam_i);
      const AD Jt = l * L.r_B.dot(L.de_B);
      f = -m_.tip_lump_kg * l * L.de_B.dot(m_.g_B.cast<AD>()) - Jt * lam_i;
      if (model_ && params_ && model_->hasCrankElements()) f += model_->crankTorqueT<AD>(i, theta[static_cast<std::size_t>(i)], *params_);
      break;
    }
  }
  ev.value = target.sign * f.value();
  ev.gradient = target.sign * grad(f);
  return ev;
}

SearchResult PeakSearch::maximise(const SearchTarget& target, const Vec6& start) const {
  SearchResult res;
  res.target = target;
  res.coords = start;
  const double feas_tol = 1e-12;
  auto feasible = [&](const SearchEvaluation& e, const Vec6& c) {
    if (!e.reachable) return false;
    for (int j = 0; j < e.constraints; ++j)
      if (!(e.g[static_cast<std::size_t>(j)] >= -feas_tol)) return false;
    for (int k = 0; k < 6; ++k)
      if (c(k) < lo_(k) - 1e-15 * scale_(k) || c(k) > hi_(k) + 1e-15 * scale_(k)) return false;
    return true;
  };
  SearchEvaluation E = evaluate(target, start);
  ++res.evaluations;
  if (!E.reachable) return res;
  res.ok = true;
  res.value = res.start_value = E.value;
  res.pose = poseFromWorkspaceCoordinates(m_, ws_, start);
  Vec6 c = start;
  // Scaled coordinates z = c / scale: minimise phi = -f.
  const Vec6 s = scale_;
  Vec6 gphi = -(E.gradient.cwiseProduct(s));
  double delta = 0.05;
  Mat6 B = Mat6::Identity() * std::max(1e-12, gphi.norm() / 0.05);
  std::vector<Vec6> accepted{c};
  bool rescaled = false;
  for (int it = 0; it < 100; ++it) {
    ++res.iterations;
    // The QP: linearised constraints, the limits and the trust region as rows.
    std::array<Vec6, kMaxRows> a{};
    std::array<double, kMaxRows> b{};
    int m = 0;
    for (int j = 0; j < E.constraints && m < kMaxRows - 12; ++j) {
      a[static_cast<std::size_t>(m)] = E.dg[static_cast<std::size_t>(j)].cwiseProduct(s);
      b[static_cast<std::size_t>(m)] = std::min(0.0, -E.g[static_cast<std::size_t>(j)]);
      ++m;
    }
    const int nonlinear = m;
    for (int k = 0; k < 6; ++k) {
      const double up = std::min(delta, (hi_(k) - c(k)) / s(k)), dn = std::max(-delta, (lo_(k) - c(k)) / s(k));
      a[static_cast<std::size_t>(m)] = Vec6::Unit(k);
      b[static_cast<std::size_t>(m++)] = std::min(0.0, dn);
      a[static_cast<std::size_t>(m)] = -Vec6::Unit(k);
      b[static_cast<std::size_t>(m++)] = std::min(0.0, -up);
    }
    const QpResult qp = solveQp(B, gphi, m, a, b, delta);
    const Vec6 d = qp.d;
    const double pred = -(gphi.dot(d) + 0.5 * d.dot(B * d));
    const double dn = d.cwiseAbs().maxCoeff();
    if (dn < 1e-11 || pred <= 1e-15 * (std::abs(E.value) + 1e-300)) {
      res.converged = true;
      break;
    }
    Vec6 ct = c + d.cwiseProduct(s);
    SearchEvaluation Et = evaluate(target, ct);
    ++res.evaluations;
    if (!feasible(Et, ct)) {
      // Second-order correction: least-norm steps back onto the constraints active in the QP or
      // violated at the trial point (at most three projections).
      bool fixed = false;
      Vec6 cs = ct;
      SearchEvaluation Es = Et;
      for (int pass = 0; pass < 3 && Es.reachable && !fixed; ++pass) {
        std::array<std::pair<double, int>, kMaxRows> cand;
        std::size_t nc = 0;
        for (int j = 0; j < Es.constraints; ++j)
          if ((j < nonlinear && qp.active[static_cast<std::size_t>(j)]) || Es.g[static_cast<std::size_t>(j)] < 0)
            cand[nc++] = {Es.g[static_cast<std::size_t>(j)], j};
        if (nc == 0) break;
        // The six most violated (pairs order ties by index, so the choice is a full sort's).
        const std::size_t nrows = std::min<std::size_t>(nc, 6);
        std::partial_sort(cand.begin(), cand.begin() + static_cast<std::ptrdiff_t>(nrows), cand.begin() + static_cast<std::ptrdiff_t>(nc));
        // Coordinates on a face of the limit box stay there: the correction moves only the others
        // (a least-norm step through a face would leave the box).
        Vec6 free = Vec6::Ones();
        for (int k = 0; k < 6; ++k)
          if (cs(k) <= lo_(k) + 1e-12 * s(k) || cs(k) >= hi_(k) - 1e-12 * s(k)) free(k) = 0;
        // Rows beyond the chosen ones are zero: the least-norm solution leaves them out.
        Mat6 Aa = Mat6::Zero();
        Vec6 r = Vec6::Zero();
        for (std::size_t q = 0; q < nrows; ++q) {
          const std::size_t j = static_cast<std::size_t>(cand[q].second);
          Aa.row(static_cast<int>(q)) = Es.dg[j].cwiseProduct(s).cwiseProduct(free).transpose();
          // Active rows return to zero; violated inactive ones too (the least correction).
          r(static_cast<int>(q)) = Es.g[j];
        }
        const Mat6 AAt = Aa * Aa.transpose();
        const Vec6 dsoc = -Aa.transpose() * AAt.completeOrthogonalDecomposition().solve(r);
        cs = (cs + dsoc.cwiseProduct(s)).cwiseMax(lo_).cwiseMin(hi_);
        Es = evaluate(target, cs);
        ++res.evaluations;
        if (feasible(Es, cs) && -Es.value <= -E.value - 1e-4 * pred) fixed = true;
      }
      if (fixed) {
        ct = cs;
        Et = Es;
      }
      if (!fixed) {
        delta = 0.25 * dn;
        if (delta < 1e-12) break;
        continue;
      }
    }
    const double ared = Et.value - E.value;  // decrease of phi
    if (ared < 1e-4 * pred) {
      delta = 0.25 * dn;
      if (delta < 1e-12) break;
      continue;
    }
    // Damped BFGS on the Lagrangian (Powell): y = grad L(c+) - grad L(c), scaled coordinates.
    Vec6 gl_new = -(Et.gradient.cwiseProduct(s)), gl_old = gphi;
    for (int j = 0; j < nonlinear; ++j)
      if (qp.active[static_cast<std::size_t>(j)]) {
        gl_new -= qp.lambda[static_cast<std::size_t>(j)] * Et.dg[static_cast<std::size_t>(j)].cwiseProduct(s);
        gl_old -= qp.lambda[static_cast<std::size_t>(j)] * E.dg[static_cast<std::size_t>(j)].cwiseProduct(s);
      }
    const Vec6 step = (ct - c).cwiseQuotient(s);
    Vec6 y = gl_new - gl_old;
    if (!rescaled) {
      // Before the first update, B0 = (y.y / s.y) I (Shanno and Phua; Nocedal and Wright eq. 6.20).
      // Only with clear positive curvature: a tiny s.y would make B huge and stall the steps.
      const double sy0 = step.dot(y);
      if (sy0 > 1e-8 * step.norm() * y.norm()) B = Mat6::Identity() * (y.squaredNorm() / sy0);
      rescaled = true;
    }
    const Vec6 Bs = B * step;
    const double sBs = step.dot(Bs), sy = step.dot(y);
    if (sBs > 0) {
      if (sy < 0.2 * sBs) {
        const double th = 0.8 * sBs / (sBs - sy);
        y = th * y + (1 - th) * Bs;
      }
      const double sy2 = step.dot(y);
      if (sy2 > 1e-300) B += y * y.transpose() / sy2 - Bs * Bs.transpose() / sBs;
    }
    if (ared > 0.75 * pred && dn >= 0.9 * delta) delta = std::min(2 * delta, 1.0);
    c = ct;
    E = Et;
    gphi = -(E.gradient.cwiseProduct(s));
    accepted.push_back(c);
  }
  // The result must pass the reachability rule exactly, as every command applies it; walk back
  // along the accepted iterates if rounding left the last one a hair outside.
  PoseData pd;
  for (auto it = accepted.rbegin(); it != accepted.rend(); ++it) {
    const Pose x = poseFromWorkspaceCoordinates(m_, ws_, *it);
    if (withinWorkspaceLimits(ws_, *it) && classifyPose(m_, x, pd).reachable) {
      const SearchEvaluation Ef = evaluate(target, *it);
      res.coords = *it;
      res.pose = x;
      res.value = Ef.value;
      return res;
    }
  }
  return res;
}

std::vector<Pose> boundaryStarts(const Platform& m, const WorkspaceSpec& ws) {
  const PeakSearch box(m, ws, nullptr, nullptr);
  const Vec6 lo = box.lower(), hi = box.upper();
  std::vector<Vec6> targets;
  // Corners (2^6) and edge midpoints (6 x 2^5) of the coordinate box; for a tilt cone the tilt
  // vector goes to the cone's rim in the corner's direction.
  for (int mask = 0; mask < 64; ++mask) {
    Vec6 c;
    for (int k = 0; k < 6; ++k) c(k) = (mask >> k) & 1 ? hi(k) : lo(k);
    targets.push_back(c);
    for (int free = 0; free < 6; ++free) {
      if ((mask >> free) & 1) continue;  // each edge once: its free coordinate's bit clear
      Vec6 e = c;
      e(free) = 0.5 * (lo(free) + hi(free));
      targets.push_back(e);
    }
  }
  std::vector<Pose> out;
  PoseData d;
  for (Vec6 c : targets) {
    if (ws.orientation_kind == OrientationLimitKind::TiltCone) {
      const double t = std::hypot(c(3), c(4));
      if (t > ws.max_tilt_rad && t > 0) c.segment<2>(3) *= ws.max_tilt_rad / t;
    }
    // Pull back towards home (coordinates 0) until reachable: the largest reachable fraction.
    auto ok = [&](double s) {
      const Vec6 q = s * c;
      return withinWorkspaceLimits(ws, q) && classifyPose(m, poseFromWorkspaceCoordinates(m, ws, q), d).reachable;
    };
    if (!ok(0.0)) continue;
    double in = 0, outv = 1;
    if (ok(1.0)) {
      in = 1;
    } else {
      for (int it = 0; it < 40; ++it) {
        const double mid = 0.5 * (in + outv);
        (ok(mid) ? in : outv) = mid;
      }
    }
    out.push_back(poseFromWorkspaceCoordinates(m, ws, in * c));
  }
  return out;
}

}  // namespace counterpoise
