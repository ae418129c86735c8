// `counterpoise home`: a suggested home height (docs/workspace.md, "Finding home").
#include "home_command.hpp"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "counterpoise/cli/cli.hpp"
#include "counterpoise/design/parse.hpp"
#include "counterpoise/workspace/home_height.hpp"

namespace counterpoise {

int runHome(const HomeOptions& o, std::ostream& out, std::ostream& err) {
  if (o.draws < 1 || o.draws > 1'000'000 || o.heights < 2 || o.heights > 1000) {
    err << "error: --draws must be 1 to 1000000 and --heights 2 to 1000\n";
    return kExitUsage;
  }
  const DesignSpec spec = loadDesignFile(o.design_path);
  const Platform platform = buildPlatform(spec);
  printDesignWarnings(spec, platform, err);
  const unsigned seed = static_cast<unsigned>(o.seed ? *o.seed : spec.workspace ? spec.workspace->seed : 1);
  const HomeHeightReport r = suggestHomeHeight(spec, o.draws, o.heights, seed);
  const double L = spec.units.length_m;
  const std::string lu = spec.units.length_name;
  auto len = [&](double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr); };
  if (o.json) {
    nlohmann::ordered_json j;
    j["design"] = platform.name;
    j["design_home_z_m"] = r.design_z_m;
    nlohmann::ordered_json z = nlohmann::ordered_json::array();
    for (double v : r.zero_crank_z_m) z.push_back(len(v));
    j["zero_crank"] = {{"z_per_leg_m", z},
                       {"common", r.zero_crank_common},
                       {"z_m", r.zero_crank_common || r.zero_crank_spread_m > 0 ? len(r.zero_crank_z_mean_m) : nlohmann::ordered_json(nullptr)},
                       {"spread_m", r.zero_crank_spread_m},
                       {"within_crank_limits", r.zero_within_crank_limits}};
    j["reachable_heights_m"] = r.reach_lo_m <= r.reach_hi_m ? nlohmann::ordered_json({r.reach_lo_m, r.reach_hi_m}) : nlohmann::ordered_json(nullptr);
    nlohmann::ordered_json scan = nlohmann::ordered_json::array();
    for (const HomeHeightCandidate& c : r.scan) scan.push_back({{"z_m", c.z_m}, {"reachable_fraction", c.reachable_fraction}});
    j["largest_workspace"] = {{"z_m", r.scan.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(r.best_z_m)},
                              {"reachable_fraction", r.best_fraction},
                              {"design_reachable_fraction", r.design_fraction},
                              {"draws", r.draws},
                              {"seed", r.seed},
                              {"scan", scan}};
    out << j.dump(2) << "\n";
    return kExitOk;
  }
  out << fmt::format("counterpoise home: {} (home now at z = {:.6g} {})\n", platform.name, r.design_z_m / L, lu);
  if (r.zero_crank_common)
    out << fmt::format("every crank at 0 {}: z = {:.6g} {}\n", spec.units.angle_name, r.zero_crank_z_mean_m / L, lu);
  else if (r.zero_crank_spread_m > 0)
    out << fmt::format("no one height puts every crank at 0: the legs need z = {:.6g} to {:.6g} {} (mean {:.6g} {})\n",
                       r.zero_crank_min_m / L, r.zero_crank_max_m / L, lu, r.zero_crank_z_mean_m / L, lu);
  else
    out << "no height puts every crank at 0: a rod is too short to reach the crank tip's vertical at the home x, y\n";
  if (!r.zero_within_crank_limits) out << "  (but 0 is outside the crank angle limits)\n";
  if (r.reach_lo_m <= r.reach_hi_m) {
    out << fmt::format("reachable heights at the home x, y and orientation: {:.6g} to {:.6g} {} (rod reach, crank and joint limits)\n", r.reach_lo_m / L,
                       r.reach_hi_m / L, lu);
    if (r.scan.empty())
      out << "largest workspace: not compared (the design has no workspace section)\n";
    else
      out << fmt::format("largest workspace: z = {:.6g} {}, {:.1f} % of the workspace box reachable (now {:.1f} %; {} draws at each of {} heights, seed {})\n",
                         r.best_z_m / L, lu, 100 * r.best_fraction, 100 * r.design_fraction, r.draws, r.scan.size(), r.seed);
  }
  return kExitOk;
}

}  // namespace counterpoise
