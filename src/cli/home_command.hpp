#pragma once
#include <optional>
#include <ostream>
#include <string>

namespace counterpoise {

struct HomeOptions {
  std::string design_path;
  int draws = 4000;      // poses per candidate height
  int heights = 41;      // candidate heights over the reachable band
  std::optional<long long> seed;  // default: the design's workspace seed
  bool json = false;
};

int runHome(const HomeOptions& o, std::ostream& out, std::ostream& err);

}  // namespace counterpoise
