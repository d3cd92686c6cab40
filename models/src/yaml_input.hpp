// Helpers for reading user-written YAML files (materials, rigs) with errors that name the file,
// line, column, key and value. Internal to smactl_models. `Error` is the exception type thrown.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <iomanip>
#include <optional>
#include <set>
#include <sstream>
#include <string>

namespace smactl::models::yaml_input {

inline std::string fmt(double v) {
  std::ostringstream os;
  os << std::setprecision(10) << v;
  return os.str();
}

/// "file:line:col" of a node (1-based), or just the file when the node has no position.
inline std::string where(const std::string& source, const YAML::Node& node) {
  const YAML::Mark mk = node.Mark();
  if (mk.line < 0) return source;
  return source + ":" + std::to_string(mk.line + 1) + ":" + std::to_string(mk.column + 1);
}

template <class Error>
double read_number(const YAML::Node& node, const std::string& source, const std::string& key) {
  if (!node.IsScalar()) throw Error(where(source, node) + ": key '" + key + "': expected a number");
  double v = 0;
  try {
    v = node.as<double>();
  } catch (const YAML::Exception&) {
    throw Error(where(source, node) + ": key '" + key + "': value '" + node.Scalar() +
                "' is not a number");
  }
  if (!std::isfinite(v)) {
    throw Error(where(source, node) + ": key '" + key + "': value " + node.Scalar() +
                " is not a finite number");
  }
  return v;
}

/// map[key] as a number; `prefix` is prepended to the key in messages ("wire.").
template <class Error>
double read_scalar(const YAML::Node& map, const std::string& source, const std::string& key,
                   const std::string& prefix, std::optional<double> fallback = std::nullopt) {
  const YAML::Node n = map[key];
  if (!n) {
    if (fallback) return *fallback;
    throw Error(where(source, map) + ": missing key '" + prefix + key + "'");
  }
  return read_number<Error>(n, source, prefix + key);
}

template <class Error>
void reject_unknown_keys(const YAML::Node& map, const std::set<std::string>& known,
                         const std::string& source, const std::string& prefix) {
  for (const auto& kv : map) {
    const std::string k = kv.first.as<std::string>();
    if (!known.count(k)) {
      std::string list;
      for (const auto& s : known) list += (list.empty() ? "" : ", ") + s;
      throw Error(where(source, kv.first) + ": unknown key '" + prefix + k +
                  "' (expected one of: " + list + ")");
    }
  }
}

}  // namespace smactl::models::yaml_input
