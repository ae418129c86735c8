#pragma once
// Writing a design back out with its compensation installed, in the file's own units.
#include <nlohmann/json.hpp>
#include <string>

#include "counterpoise/optimisation/optimise.hpp"
#include "counterpoise/report/parts.hpp"

namespace counterpoise {

// The input design (key order kept) with compensation.installed filled from `result`; a buildable
// result names its catalogue parts in the provenance.
nlohmann::ordered_json designWithInstalled(const std::string& design_text, const DesignSpec& spec,
                                           const CompensationModel& model, const OptimiseResult& result,
                                           const std::vector<ChosenPart>* catalogue_parts = nullptr);

}  // namespace counterpoise
