#include "counterpoise/dynamics/trajectory.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "counterpoise/design/errors.hpp"
#include "counterpoise/design/parse.hpp"
#include "counterpoise/kinematics/reachability.hpp"

namespace counterpoise {

namespace {

const char* kColumns[7] = {"t_s", "x", "y", "z", "roll", "pitch", "yaw"};

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) {
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? std::string() : cell.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

}  // namespace

TrajectoryTable readTrajectoryCsv(const std::string& path, const Units& units) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open the trajectory file");
  TrajectoryTable t;
  t.source = path;
  std::string line;
  int n = 0;
  bool header = false;
  const std::string want = "t_s,x,y,z,roll,pitch,yaw";
  std::string previous_t;
  while (std::getline(in, line)) {
    ++n;
    // A UTF-8 byte-order mark, as spreadsheet programs write it, is not part of the header.
    if (n == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    const std::string where = "line " + std::to_string(n);
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    const std::vector<std::string> cells = splitCsv(line);
    if (!header) {
      bool same = cells.size() == 7;
      for (std::size_t k = 0; same && k < 7; ++k) same = cells[k] == kColumns[k];
      if (!same) throw InputError(path, where, "expected the header \"" + want + "\" (offsets from home in the design's units: " + units.length_name + " and " + units.angle_name + ")");
      header = true;
      continue;
    }
    if (cells.size() != 7)
      throw InputError(path, where, "expected 7 values (" + want + "), got " + std::to_string(cells.size()));
    double v[7];
    for (int k = 0; k < 7; ++k) {
      const std::string& c = cells[static_cast<std::size_t>(k)];
      char* end = nullptr;
      errno = 0;
      // Decimal only: strtod would also read hexadecimal ("0x10" as 16), surely a typo here.
      const bool decimal = !c.empty() && c.find_first_not_of("0123456789+-.eE") == std::string::npos;
      v[k] = decimal ? std::strtod(c.c_str(), &end) : std::nan("");
      if (!decimal || end != c.c_str() + c.size() || !std::isfinite(v[k]) || errno == ERANGE)
        throw InputError(path, where, std::string("column ") + kColumns[k] + ": expected a finite decimal number, got \"" + c + "\"");
    }
    if (!t.t_s.empty() && !(v[0] > t.t_s.back()))
      throw InputError(path, where, "t_s must increase strictly: " + cells[0] + " s after " + previous_t + " s");
    previous_t = cells[0];  // as written, so that the message quotes both rows alike
    t.t_s.push_back(v[0]);
    for (int k = 0; k < 3; ++k) t.q[static_cast<std::size_t>(k)].push_back(v[k + 1] * units.length_m);
    for (int k = 3; k < 6; ++k) t.q[static_cast<std::size_t>(k)].push_back(v[k + 1] * units.angle_rad);
  }
  if (!header) throw InputError(path, "", "the trajectory file is empty (expected the header \"" + want + "\" and at least 4 rows)");
  if (t.t_s.size() < 4)
    throw InputError(path, "line " + std::to_string(n), "expected at least 4 rows of data for the cubic spline, got " + std::to_string(t.t_s.size()));
  return t;
}

NaturalCubicSpline::NaturalCubicSpline(std::vector<double> t, std::vector<double> y) : t_(std::move(t)), y_(std::move(y)) {
  const std::size_t n = t_.size();
  m_.assign(n, 0.0);
  if (n < 3) return;
  // h_{k-1} m_{k-1} + 2 (h_{k-1} + h_k) m_k + h_k m_{k+1} = 6 (dy_k / h_k - dy_{k-1} / h_{k-1}), m_0 = m_{n-1} = 0.
  std::vector<double> c(n, 0.0), d(n, 0.0);
  for (std::size_t k = 1; k + 1 < n; ++k) {
    const double h0 = t_[k] - t_[k - 1], h1 = t_[k + 1] - t_[k];
    const double a = h0, b = 2 * (h0 + h1), cc = h1;
    const double r = 6 * ((y_[k + 1] - y_[k]) / h1 - (y_[k] - y_[k - 1]) / h0);
    const double denom = b - a * c[k - 1];
    c[k] = cc / denom;
    d[k] = (r - a * d[k - 1]) / denom;
  }
  for (std::size_t k = n - 2; k >= 1; --k) {
    m_[k] = d[k] - c[k] * m_[k + 1];
    if (k == 1) break;
  }
}

void NaturalCubicSpline::evaluate(double t, double& y, double& dy, double& ddy) const {
  const std::size_t n = t_.size();
  t = std::min(std::max(t, t_.front()), t_.back());
  std::size_t k = static_cast<std::size_t>(std::upper_bound(t_.begin(), t_.end(), t) - t_.begin());
  k = std::min(std::max<std::size_t>(k, 1), n - 1) - 1;  // interval [t_k, t_{k+1}]
  const double h = t_[k + 1] - t_[k];
  const double A = (t_[k + 1] - t) / h, B = (t - t_[k]) / h;
  y = A * y_[k] + B * y_[k + 1] + ((A * A * A - A) * m_[k] + (B * B * B - B) * m_[k + 1]) * h * h / 6;
  dy = (y_[k + 1] - y_[k]) / h - (3 * A * A - 1) / 6 * h * m_[k] + (3 * B * B - 1) / 6 * h * m_[k + 1];
  ddy = A * m_[k] + B * m_[k + 1];
}

SplineMotion::SplineMotion(const TrajectoryTable& table) : t0_(table.t_s.front()), t1_(table.t_s.back()), name_(table.source) {
  for (std::size_t k = 0; k < 6; ++k) s_[k] = NaturalCubicSpline(table.t_s, table.q[k]);
}

MotionState SplineMotion::at(double t_s) const {
  MotionState m;
  for (int k = 0; k < 6; ++k) s_[static_cast<std::size_t>(k)].evaluate(t0_ + t_s, m.q(k), m.qd(k), m.qdd(k));
  return m;
}

namespace {

// Whether the offset with only coordinate k at value v is reachable.
bool axisReachable(const Platform& p, int k, double v) {
  Vec6 q = Vec6::Zero();
  q(k) = v;
  PoseData d;
  return classifyPose(p, poseFromOffset(p, q.head<3>(), q.tail<3>()), d).reachable;
}

// The largest fraction of `limit` (from home along coordinate k) that is reachable all the way.
double reachableExtent(const Platform& p, int k, double limit) {
  if (limit == 0) return 0;
  auto ok_to = [&](double v) {
    for (int s = 1; s <= 64; ++s)
      if (!axisReachable(p, k, v * s / 64)) return false;
    return true;
  };
  if (ok_to(limit)) return limit;
  double lo = 0, hi = 1;
  for (int it = 0; it < 40; ++it) {
    const double mid = 0.5 * (lo + hi);
    (ok_to(mid * limit) ? lo : hi) = mid;
  }
  return lo * 0.999 * limit;  // a hair inside the boundary
}

const char* kCoordinate[6] = {"x", "y", "z", "roll", "pitch", "yaw"};

}  // namespace

DefaultDutyCycle::DefaultDutyCycle(const Platform& platform, const DesignSpec& spec) {
  const double w_req = spec.motors ? spec.motors->crank_speed_rad_s : 0, a_req = spec.motors ? spec.motors->crank_acceleration_rad_s2 : 0;
  if (!(w_req > 0) || !(a_req > 0))
    throw InputError(spec.source_file, "/motors", "the default duty cycle needs required_crank_speed and required_crank_acceleration (> 0); give them, or a --trajectory");
  if (!spec.workspace) throw InputError(spec.source_file, "/workspace", "the default duty cycle needs the workspace limits; give them, or a --trajectory");
  const WorkspaceSpec& ws = *spec.workspace;
  std::array<Range, 6> box;
  for (int k = 0; k < 3; ++k) box[static_cast<std::size_t>(k)] = ws.position_m[static_cast<std::size_t>(k)];
  if (ws.orientation_kind == OrientationLimitKind::RpyBox) {
    for (int k = 0; k < 3; ++k) box[static_cast<std::size_t>(k + 3)] = ws.rpy_rad[static_cast<std::size_t>(k)];
  } else {
    box[3] = box[4] = Range{-ws.max_tilt_rad, ws.max_tilt_rad};
    box[5] = ws.yaw_rad;
  }
  for (int k = 0; k < 6; ++k) {
    const Range& r = box[static_cast<std::size_t>(k)];
    hi_[static_cast<std::size_t>(k)] = reachableExtent(platform, k, std::max(0.0, r.hi));
    lo_[static_cast<std::size_t>(k)] = reachableExtent(platform, k, std::min(0.0, r.lo));
    if (hi_[static_cast<std::size_t>(k)] != std::max(0.0, r.hi) || lo_[static_cast<std::size_t>(k)] != std::min(0.0, r.lo)) {
      // How far it goes, in the design's units, against the limits.
      const double u = k < 3 ? spec.units.length_m : spec.units.angle_rad;
      const std::string& un = k < 3 ? spec.units.length_name : spec.units.angle_name;
      notes_.push_back(fmt::format("the default cycle's {} move stops short of the workspace limit, where a pose along that axis is unreachable: it "
                                   "runs from {:.4g} to {:.4g} {} of the limits' {:.4g} to {:.4g} {}",
                                   kCoordinate[k], lo_[static_cast<std::size_t>(k)] / u, hi_[static_cast<std::size_t>(k)] / u, un,
                                   std::min(0.0, r.lo) / u, std::max(0.0, r.hi) / u, un));
    }
  }
  // Peak crank speed and acceleration at T = 1 s per half move, then time scaling.
  for (int k = 0; k < 6; ++k) {
    double w1 = 0, a1 = 0;
    DynamicsData d;
    for (int j = 0; j <= 2000; ++j) {
      MotionState s;
      const double tau = 2.0 * j / 2000;  // two halves
      const double A = tau < 1 ? hi_[static_cast<std::size_t>(k)] : lo_[static_cast<std::size_t>(k)];
      const double ph = 2 * M_PI * (tau < 1 ? tau : tau - 1);
      s.q(k) = A * (1 - std::cos(ph)) / 2;
      s.qd(k) = A * M_PI * std::sin(ph);
      s.qdd(k) = A * 2 * M_PI * M_PI * std::cos(ph);
      if (!crankMotion(platform, s, d)) continue;
      w1 = std::max(w1, d.omega_rad_s.cwiseAbs().maxCoeff());
      a1 = std::max(a1, d.alpha_rad_s2.cwiseAbs().maxCoeff());
    }
    T_[static_cast<std::size_t>(k)] = std::max({w1 / w_req, std::sqrt(a1 / a_req), 1e-3});
    if (hi_[static_cast<std::size_t>(k)] == 0 && lo_[static_cast<std::size_t>(k)] == 0) T_[static_cast<std::size_t>(k)] = 0;
    total_ += 2 * T_[static_cast<std::size_t>(k)];
  }
}

MotionState DefaultDutyCycle::at(double t_s) const {
  MotionState s;
  double t0 = 0;
  for (int k = 0; k < 6; ++k) {
    const double T = T_[static_cast<std::size_t>(k)];
    if (T > 0 && t_s >= t0 && t_s <= t0 + 2 * T) {
      const double tau = (t_s - t0) / T;
      const bool first = tau < 1;
      const double A = first ? hi_[static_cast<std::size_t>(k)] : lo_[static_cast<std::size_t>(k)];
      const double w = 2 * M_PI / T, ph = w * (first ? t_s - t0 : t_s - t0 - T);
      s.q(k) = A * (1 - std::cos(ph)) / 2;
      s.qd(k) = A * w * std::sin(ph) / 2;
      s.qdd(k) = A * w * w * std::cos(ph) / 2;
      return s;
    }
    t0 += 2 * T;
  }
  return s;
}

}  // namespace counterpoise

namespace counterpoise {

NamedDutyCycle::NamedDutyCycle(const DutyCycleSpec& spec) : spec_(spec) {
  double t = 0;
  for (const MoveSpec& m : spec_.moves) {
    move_start_s_.push_back(t);
    t += m.duration_s + m.dwell_s;
  }
}

MotionState NamedDutyCycle::at(double t_s) const {
  MotionState s;
  const double t = std::clamp(t_s, 0.0, spec_.duration_s);
  for (const SinusoidSpec& w : spec_.sinusoids) {
    const double om = 2 * M_PI * w.frequency_Hz, ph = om * t + w.phase_rad;
    s.q(w.coordinate) += w.amplitude * std::sin(ph);
    s.qd(w.coordinate) += w.amplitude * om * std::cos(ph);
    s.qdd(w.coordinate) -= w.amplitude * om * om * std::sin(ph);
  }
  if (spec_.moves.empty()) return s;
  // The move that contains t (the last one whose start is at or before it).
  const std::size_t j = static_cast<std::size_t>(std::upper_bound(move_start_s_.begin(), move_start_s_.end(), t) - move_start_s_.begin()) - 1;
  const MoveSpec& m = spec_.moves[j];
  const std::array<double, 6> zero{};
  const std::array<double, 6>& from = j == 0 ? zero : spec_.moves[j - 1].to;
  const double T = m.duration_s, tau = t - move_start_s_[j];
  for (int k = 0; k < 6; ++k) {
    const double d = m.to[static_cast<std::size_t>(k)] - from[static_cast<std::size_t>(k)];
    if (tau >= T) {
      s.q(k) = m.to[static_cast<std::size_t>(k)];
      continue;
    }
    const double u = tau / T;
    s.q(k) = from[static_cast<std::size_t>(k)] + d * u * u * (3 - 2 * u);
    s.qd(k) = d * 6 * u * (1 - u) / T;
    s.qdd(k) = d * (6 - 12 * u) / (T * T);
  }
  return s;
}

std::unique_ptr<Motion> makeDutyCycle(const Platform& platform, const DesignSpec& spec, const std::string& name,
                                      std::vector<std::string>& notes) {
  const std::vector<DutyCycleSpec> none;
  const std::vector<DutyCycleSpec>& named = spec.motors ? spec.motors->duty_cycles : none;
  if (name.empty() || name == "default") {
    auto c = std::make_unique<DefaultDutyCycle>(platform, spec);
    for (const std::string& n : c->notes()) notes.push_back(n);
    return c;
  }
  for (const DutyCycleSpec& d : named)
    if (d.name == name) return std::make_unique<NamedDutyCycle>(d);
  std::vector<std::string> names = {"default"};
  std::string known = "\"default\"";
  for (const DutyCycleSpec& d : named) {
    names.push_back(d.name);
    known += ", \"" + d.name + "\"";
  }
  const std::string near = closestMatch(name, names);
  throw InputError(spec.source_file, "/motors/duty_cycles",
                   "expected the name of a duty cycle: \"" + name + "\" is not one" + (near.empty() ? std::string() : "; did you mean \"" + near + "\"?") +
                       " (the design has " + known + ")");
}

long long motionStepCount(double duration_s, double rate_Hz) {
  // Within a millionth of a step counts as on it (a duration that is a whole number of steps in
  // decimal is not one in binary), for the last whole step and for the end alike.
  const double steps = duration_s * rate_Hz;
  const long long n = static_cast<long long>(std::floor(steps + 1e-6)) + 1;
  return steps - static_cast<double>(n - 1) > 1e-6 ? n + 1 : n;
}

double motionStepTime(long long k, double duration_s, double rate_Hz) { return std::min(duration_s, static_cast<double>(k) / rate_Hz); }

std::string dutyCycleLabel(const std::string& name) { return name == "default" ? std::string("default duty cycle") : "duty cycle " + name; }

std::vector<std::string> sizingDutyCycleNames(const DesignSpec& spec) {
  std::vector<std::string> names;
  if (spec.motors)
    for (const DutyCycleSpec& d : spec.motors->duty_cycles) names.push_back(d.name);
  if (names.empty()) names.push_back("default");
  return names;
}

}  // namespace counterpoise
