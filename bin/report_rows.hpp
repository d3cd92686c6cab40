// The results-table rows shared by `smactl report` and `smactl demo` (bin/cmd_report.cpp).
#pragma once

#include <smactl/trajectories/report.hpp>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace smactl::cli {

/// Header: `leading` then output, RMS, max, max current, max wire temperature, max heating
/// rate, limits respected.
std::vector<std::string> summary_header(const std::vector<std::string>& leading);
/// One row per output of the run, `leading` cells first.
std::vector<std::vector<std::string>> summary_rows(const trajectories::RunSummary& s,
                                                   const std::vector<std::string>& leading);
nlohmann::ordered_json summary_json(const trajectories::RunSummary& s);

}  // namespace smactl::cli
