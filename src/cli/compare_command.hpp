#pragma once
#include <optional>
#include <ostream>
#include <string>

namespace counterpoise {

struct CompareOptions {
  std::string design_path;
  bool json = false;
  bool markdown = false;
  std::optional<int> samples;
  std::optional<long long> seed;
  std::optional<std::string> catalogue;  // motors.json-format file; default: the built-in catalogue
  std::optional<std::string> out_dir;    // report only
  int threads = 0;
  bool quiet = false;
  bool strict = false;  // refuse when too little of the workspace is reachable
  std::string search = "full";
  std::string parts = "catalogue";  // catalogue (buildable designs from the part catalogues) or ideal
};

int runCompare(const CompareOptions& o, std::ostream& out, std::ostream& err);
int runReport(const CompareOptions& o, std::ostream& out, std::ostream& err);

}  // namespace counterpoise
