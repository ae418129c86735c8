#pragma once
#include <optional>
#include <ostream>
#include <string>

namespace counterpoise {

struct ExportMjcfOptions {
  std::string design_path;
  std::optional<std::string> pose;
  std::optional<std::string> payload;
  std::string out_file;
};

struct VerifyOptions {
  std::string design_path;
  int poses = 20;
  std::optional<long long> seed;
  bool json = false;
  double torque_tolerance = 1e-3;
  double drift_mm = 1.0;
  double drift_deg = 0.5;
  double crank_mass_factor = 1.0;  // fault injection: scales the crank masses in the exported model
  bool quiet = false;
  // Along a motion instead of at poses: a trajectory file, or the default duty cycle.
  std::optional<std::string> trajectory;
  std::optional<std::string> duty_cycle;  // a name from motors.duty_cycles, or "default"
  std::optional<std::string> payload;
  double motion_tolerance = 0.01;  // RMS torque difference over the cycle's torque scale
};

int runExportMjcf(const ExportMjcfOptions& o, std::ostream& out, std::ostream& err);
int runVerify(const VerifyOptions& o, std::ostream& out, std::ostream& err);

}  // namespace counterpoise
