// Helpers for reading user-written YAML files (materials, rigs) with errors that name the file,
// line, column, key and value. Internal to smactl_models. `Error` is the exception type thrown.
#pragma once

#include <smactl/common/input.hpp>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <iomanip>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>

namespace smactl::models::yaml_input {

namespace input = smactl::input;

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
  // the one strict parser: yaml-cpp's as<double> takes '.inf' and ".nan" and calls 1e-400 "not a number"
  const input::Number v = input::parse_number(node.Scalar());
  if (!v) throw Error(where(source, node) + ": key '" + key + "': value " + input::number_problem(node.Scalar(), v.error));
  return v.value;
}

/// Refuses a mapping key given twice anywhere in the document (yaml-cpp keeps both, and map[key]
/// finds the first: `max_current_A: 1.0` then `max_current_A: 0.3` would run at 1.0 A), and keys
/// that are not plain texts. Also bounds the tree (nesting depth, node count with aliases
/// expanded) so that a hostile file cannot make the walk deep or long.
template <class Error>
void reject_duplicate_keys(const YAML::Node& root, const std::string& source) {
  constexpr int kMaxDepth = 64;
  constexpr long kMaxNodes = 200000;
  long visited = 0;
  const auto walk = [&](const auto& self, const YAML::Node& n, int depth) -> void {
    if (++visited > kMaxNodes) throw Error(where(source, n) + ": more than " + std::to_string(kMaxNodes) + " YAML nodes");
    if (depth > kMaxDepth) throw Error(where(source, n) + ": nested deeper than " + std::to_string(kMaxDepth) + " levels");
    if (n.IsSequence()) {
      for (const auto& x : n) self(self, x, depth + 1);
    } else if (n.IsMap()) {
      std::map<std::string, YAML::Mark> seen;
      for (const auto& kv : n) {
        if (!kv.first.IsScalar()) throw Error(where(source, kv.first) + ": a mapping key must be a plain text");
        const std::string k = kv.first.Scalar();
        const auto [it, fresh] = seen.emplace(k, kv.first.Mark());
        if (!fresh) {
          throw Error(where(source, kv.first) + ": duplicate key '" + input::escape(k) + "' (first at line " +
                      std::to_string(it->second.line + 1) + "; a key may appear once per mapping)");
        }
        self(self, kv.second, depth + 1);
      }
    }
  };
  walk(walk, root, 0);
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
    const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
    if (!known.count(k)) {
      std::string list;
      for (const auto& s : known) list += (list.empty() ? "" : ", ") + s;
      throw Error(where(source, kv.first) + ": unknown key '" + prefix + input::escape(k) +
                  "' (expected one of: " + list + ")");
    }
  }
}

}  // namespace smactl::models::yaml_input
