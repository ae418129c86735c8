#pragma once
#include <optional>
#include <ostream>
#include <string>

namespace counterpoise {

struct OptimiseCliOptions {
  std::string design_path;
  std::string strategy;
  std::optional<std::string> out_file;
  bool json = false;
  std::optional<int> samples;
  std::optional<long long> seed;
  int threads = 0;
  bool quiet = false;
  bool strict = false;  // refuse when too little of the workspace is reachable
  std::string search = "full";  // full or none
  std::string parts = "catalogue";  // catalogue (also a buildable design from the part catalogues) or ideal
  bool verbose = false;         // print the summary's per-round history
};

int runOptimise(const OptimiseCliOptions& o, std::ostream& out, std::ostream& err);

}  // namespace counterpoise
