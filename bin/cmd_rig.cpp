// `smactl rig check FILE`: validates a rig file (as `material check` does a material file) and
// says what it implies: the rest state, the stress its load puts in each wire at rest against the
// plausible maximum, and the reach of each output (models/reachability.hpp).
#include "commands.hpp"

#include <smactl/models/reachability.hpp>
#include <smactl/models/rig.hpp>

#include <nlohmann/json.hpp>

#include <iostream>
#include <memory>

namespace smactl::cli {

namespace md = smactl::models;

void add_rig_commands(CLI::App& app) {
  auto* rig = app.add_subcommand("rig", "Check rig files");
  rig->require_subcommand(1);
  auto file = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto* check = rig->add_subcommand("check",
                                    "Validate a rig file (exit 1 with file, line, key, value and "
                                    "rule if broken): rest state, wire "
                                    "stress at rest, reach of each output");
  check->add_option("file", *file, "Rig file (or a built-in rig's name)")->required();
  check->add_flag("--json", *json, "Print a one-object JSON summary");
  check->callback([file, json] {
    const md::Rig r = md::resolve_rig(*file);
    const md::RigReach reach = md::rig_reach(r);
    nlohmann::ordered_json j;
    j["file"] = *file;
    j["name"] = r.name;
    j["type"] = md::to_string(r.type);
    j["channels"] = r.channel_names();
    for (const auto& [wire, sigma] : md::rest_wire_stresses_MPa(r))
      j["rest_stress_MPa"][wire] = sigma;
    j["max_plausible_stress_MPa"] = md::kMaxPlausibleWireStress_MPa;
    for (const md::OutputReach& o : reach.outputs) {
      j["outputs"][o.column] = {{"rest", o.rest}};
      if (reach.computed) j["outputs"][o.column]["range"] = {o.lo, o.hi};
    }
    if (!reach.note.empty()) j["note"] = reach.note;
    if (*json) {
      std::cout << j.dump() << "\n";
      return;
    }
    std::cout << *file << ": valid rig '" << r.name << "' (" << md::to_string(r.type) << ")\n";
    for (const md::OutputReach& o : reach.outputs) {
      std::cout << "  " << o.column << ": rest " << o.rest;
      if (reach.computed) {
        std::cout << ", reachable [" << o.lo << ", " << o.hi << "]"
                  << (o.hot_state.empty() ? "" : ", far end: " + o.hot_state);
      }
      std::cout << "\n";
    }
    for (const auto& [wire, sigma] : md::rest_wire_stresses_MPa(r)) {
      std::cout << "  wire " << wire << ": " << sigma << " MPa at rest (at most "
                << md::kMaxPlausibleWireStress_MPa << " MPa)\n";
    }
    if (!reach.note.empty()) std::cout << "  note: " << reach.note << "\n";
  });
}

}  // namespace smactl::cli
