#pragma once
// Rendering: optimise/compare JSON, the self-contained HTML report (inline SVG charts), markdown
// and CSV. Everything returns text; the CLI writes it atomically.
#include <string>

#include "counterpoise/report/compare.hpp"
#include "counterpoise/workspace/hull.hpp"

namespace counterpoise {

// The `optimise --json` object for one result (report.json embeds the same objects), with its
// buildable design when parts were chosen (`parts`: "catalogue" or "ideal").
std::string optimiseResultJson(const OptimiseResult& r, const Platform& platform, const DesignSpec& spec, int indent = 2,
                               const BuildableChoice* buildable = nullptr, bool catalogue_parts = false);
// "x,y,z,roll,pitch,yaw" offset of a pose from home in the design's units (for --pose).
std::string poseOffsetString(const Platform& platform, const Pose& pose);

struct ReportInputs {
  const Platform* platform;
  const DesignSpec* spec;
  const WorkspaceSamples* samples;
  const Comparison* comparison;
  const HullResult* hull;
  std::string design_file;  // as named on the command line
};

std::string compareJson(const ReportInputs& in);        // also report.json
std::string compareMarkdown(const ReportInputs& in);    // also report.md
std::string compareText(const ReportInputs& in);        // the human summary of `compare`
std::string reportHtml(const ReportInputs& in);         // index.html, no external resources
std::string torquesCsv(const ReportInputs& in);         // per sample: pose, gravity and best-strategy motor torques

}  // namespace counterpoise
