#include <smactl/models/material.hpp>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

#include "default_material_yaml.hpp"  // generated: kDefaultMaterialYaml
#include "yaml_input.hpp"

namespace smactl::models {

const char* const kDefaultMaterialName = "niti-default";

namespace {

constexpr double kMPa = 1e6;

using yaml_input::fmt;
using yaml_input::where;

double read_number(const YAML::Node& node, const std::string& source, const std::string& key) {
  return yaml_input::read_number<MaterialError>(node, source, key);
}

std::array<double, 4> read4(const YAML::Node& root, const std::string& source,
                            const std::string& key) {
  const YAML::Node n = root[key];
  if (!n) throw MaterialError(source + ": missing key '" + key + "' (a list of 4 numbers)");
  if (!n.IsSequence() || n.size() != 4) {
    throw MaterialError(where(source, n) + ": key '" + key + "': expected a list of 4 numbers, got " +
                        (n.IsSequence() ? std::to_string(n.size()) + " entries" : "a non-list"));
  }
  std::array<double, 4> out{};
  for (std::size_t i = 0; i < 4; ++i) out[i] = read_number(n[i], source, key + "[" + std::to_string(i) + "]");
  return out;
}

double read_scalar(const YAML::Node& map, const std::string& source, const std::string& key,
                   const std::string& prefix, std::optional<double> fallback = std::nullopt) {
  return yaml_input::read_scalar<MaterialError>(map, source, key, prefix, fallback);
}

void reject_unknown_keys(const YAML::Node& map, const std::set<std::string>& known,
                         const std::string& source, const std::string& prefix) {
  yaml_input::reject_unknown_keys<MaterialError>(map, known, source, prefix);
}

struct VertexValues {
  double af, ms, mf, as;
};

VertexValues strains_at(const VertexLines& v, double th) {
  return {v.af.e_per_K * th + v.af.e0, v.ms.e_per_K * th + v.ms.e0, v.mf.e_per_K * th + v.mf.e0,
          v.as.e_per_K * th + v.as.e0};
}
VertexValues stresses_at(const VertexLines& v, double th) {
  return {v.af.p_Pa_per_K * th + v.af.p0_Pa, v.ms.p_Pa_per_K * th + v.ms.p0_Pa,
          v.mf.p_Pa_per_K * th + v.mf.p0_Pa, v.as.p_Pa_per_K * th + v.as.p0_Pa};
}

}  // namespace

BilinearCoefficients<double> coefficients_from_vertices(const VertexLines& v) {
  BilinearCoefficients<double> c;
  const auto set = [](const VertexLine& af, const VertexLine& ms, const VertexLine& mf,
                      const VertexLine& as, auto get, std::array<double, 4>& out) {
    out[0] = get(af);
    out[1] = get(ms) - get(af);
    out[2] = get(as) - get(af);
    out[3] = get(mf) + get(af) - get(ms) - get(as);
  };
  set(v.af, v.ms, v.mf, v.as, [](const VertexLine& x) { return x.e_per_K; }, c.e_per_K);
  set(v.af, v.ms, v.mf, v.as, [](const VertexLine& x) { return x.e0; }, c.e);
  set(v.af, v.ms, v.mf, v.as, [](const VertexLine& x) { return x.p_Pa_per_K; }, c.p_Pa_per_K);
  set(v.af, v.ms, v.mf, v.as, [](const VertexLine& x) { return x.p0_Pa; }, c.p_Pa);
  return c;
}

VertexLines vertices_from_coefficients(const BilinearCoefficients<double>& c) {
  const auto line = [&](double m, double xi) {
    VertexLine l;
    l.e_per_K = c.e_per_K[0] + c.e_per_K[1] * xi + c.e_per_K[2] * m + c.e_per_K[3] * xi * m;
    l.e0 = c.e[0] + c.e[1] * xi + c.e[2] * m + c.e[3] * xi * m;
    l.p_Pa_per_K = c.p_Pa_per_K[0] + c.p_Pa_per_K[1] * xi + c.p_Pa_per_K[2] * m +
                   c.p_Pa_per_K[3] * xi * m;
    l.p0_Pa = c.p_Pa[0] + c.p_Pa[1] * xi + c.p_Pa[2] * m + c.p_Pa[3] * xi * m;
    return l;
  };
  return {line(0, 0), line(0, 1), line(1, 1), line(1, 0)};
}

BilinearCoefficients<double> coefficients_from_transformation_terms(const TransformationTerms& t) {
  const double CM = t.slope_M_MPa_per_K * kMPa, CA = t.slope_A_MPa_per_K * kMPa;
  const double EA = t.E_A_GPa * 1e9, EM = t.E_M_GPa * 1e9;
  const double a = t.thermal_expansion_per_K, tr = t.reference_temperature_C;
  // p = C (theta - T0); e = a (theta - tr) [+ eps_L] + p / E
  const auto vertex = [&](double C, double T0, double E, double eps0) {
    VertexLine l;
    l.p_Pa_per_K = C;
    l.p0_Pa = -C * T0;
    l.e_per_K = a + C / E;
    l.e0 = -a * tr + eps0 - C * T0 / E;
    return l;
  };
  VertexLines v;
  v.ms = vertex(CM, t.Ms_C, EA, 0.0);
  v.af = vertex(CA, t.Af_C, EA, 0.0);
  v.mf = vertex(CM, t.Mf_C, EM, t.transformation_strain);
  v.as = vertex(CA, t.As_C, EM, t.transformation_strain);
  return coefficients_from_vertices(v);
}

void validate(const Material& mat, const std::string& source) {
  const auto& c = mat.coeffs;
  for (int k = 0; k < 4; ++k) {
    const std::pair<const char*, double> items[] = {{"e_a_per_K", c.e_per_K[k]},
                                                     {"e_b", c.e[k]},
                                                     {"p_a_MPa_per_K", c.p_Pa_per_K[k] / kMPa},
                                                     {"p_b_MPa", c.p_Pa[k] / kMPa}};
    for (const auto& [key, v] : items) {
      if (!std::isfinite(v)) {
        throw MaterialError(source + ": key '" + key + "[" + std::to_string(k) + "]': value " +
                            fmt(v) + " is not a finite number");
      }
    }
  }
  if (!std::isfinite(mat.theta_min_C) || !std::isfinite(mat.theta_max_C) ||
      !(mat.theta_min_C < mat.theta_max_C)) {
    throw MaterialError(source + ": key 'temperature_range_C': [" + fmt(mat.theta_min_C) + ", " +
                        fmt(mat.theta_max_C) + "] must be two finite numbers, the first smaller");
  }
  const VertexLines v = vertices_from_coefficients(c);
  const char* const coeff_keys_e = "e_a_per_K/e_b";
  const char* const coeff_keys_p = "p_a_MPa_per_K/p_b_MPa";
  // Differences of affine functions are affine: the orderings hold on the whole range iff they
  // hold at both ends.
  for (const double th : {mat.theta_min_C, mat.theta_max_C}) {
    const VertexValues e = strains_at(v, th), p = stresses_at(v, th);
    const auto order = [&](double hi, double lo, const char* hi_name, const char* lo_name,
                           bool stress) {
      if (hi > lo) return;
      const double s = stress ? 1.0 / kMPa : 1.0;
      throw MaterialError(source + ": keys " + (stress ? coeff_keys_p : coeff_keys_e) + ": at " +
                          fmt(th) + " C " + hi_name + " = " + fmt(hi * s) +
                          (stress ? " MPa" : "") + " is not above " + lo_name + " = " +
                          fmt(lo * s) + (stress ? " MPa" : "") + " (rule " + hi_name + " > " +
                          lo_name + ": the loop must be a proper quadrilateral)");
    };
    order(p.ms, p.af, "p_ms", "p_af", true);
    order(p.mf, p.as, "p_mf", "p_as", true);
    order(p.mf, p.ms, "p_mf", "p_ms", true);
    order(p.as, p.af, "p_as", "p_af", true);
    order(e.ms, e.af, "e_ms", "e_af", false);
    order(e.mf, e.as, "e_mf", "e_as", false);
    order(e.mf, e.ms, "e_mf", "e_ms", false);
    order(e.as, e.af, "e_as", "e_af", false);
    const auto modulus = [&](double dp, double de, const char* name) {
      const double E = dp / de;
      if (E > 0 && std::isfinite(E)) return E;
      throw MaterialError(source + ": at " + fmt(th) + " C the " + name + " modulus " +
                          fmt(E / 1e9) + " GPa is not positive (rule: every modulus > 0)");
    };
    modulus(p.ms - p.af, e.ms - e.af, "austenite (af-ms)");
    modulus(p.mf - p.as, e.mf - e.as, "martensite (as-mf)");
    modulus(p.mf - p.ms, e.mf - e.ms, "AM-side (ms-mf)");
    modulus(p.as - p.af, e.as - e.af, "MA-side (af-as)");
  }
  // Convexity: det d(e,p)/d(m,xi) = e_m p_xi - e_xi p_m > 0 at the four vertices. At a vertex it
  // is a quadratic in theta: check the ends and the parabola's extremum.
  const auto det_at = [&](double m, double xi, double th) {
    const Partials<double> d = partials(c, WireState<double>{m, xi, th});
    return d.e_m * d.p_xi - d.e_xi * d.p_m;
  };
  const std::pair<const char*, std::array<double, 2>> corners[] = {
      {"af", {0, 0}}, {"ms", {0, 1}}, {"mf", {1, 1}}, {"as", {1, 0}}};
  for (const auto& [name, mx] : corners) {
    const double t0 = mat.theta_min_C, t1 = mat.theta_max_C, tm = 0.5 * (t0 + t1);
    const double d0 = det_at(mx[0], mx[1], t0), d1 = det_at(mx[0], mx[1], t1),
                 dm = det_at(mx[0], mx[1], tm);
    std::vector<double> ths = {t0, t1};
    const double curv = d0 + d1 - 2 * dm;  // second difference
    if (curv != 0) {
      const double tv = tm - 0.5 * (t1 - t0) * 0.5 * (d1 - d0) / curv;
      if (tv > t0 && tv < t1) ths.push_back(tv);
    }
    for (const double th : ths) {
      if (det_at(mx[0], mx[1], th) <= 0) {
        throw MaterialError(source + ": at " + fmt(th) + " C vertex " + name +
                            ": the transformation slope is not below the elastic slope (rule: "
                            "convex loop, so that (e, p) determines (m, xi))");
      }
    }
  }
}

Material parse_material(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw MaterialError(source + ":" + std::to_string(e.mark.line + 1) + ":" +
                        std::to_string(e.mark.column + 1) + ": not valid YAML: " + input::escape(e.msg, 200));
  }
  if (!root.IsMap()) throw MaterialError(source + ": expected a YAML mapping (format: smactl-material/1)");
  yaml_input::reject_duplicate_keys<MaterialError>(root, source);
  const YAML::Node format = root["format"];
  if (!format || !format.IsScalar() || format.Scalar() != "smactl-material/1") {
    throw MaterialError((format ? where(source, format) : source) + ": key 'format': expected 'smactl-material/1', got '" +
                        (format && format.IsScalar() ? input::escape(format.Scalar()) : std::string("(missing)")) + "'");
  }
  Material mat;
  mat.name = root["name"] && root["name"].IsScalar() ? root["name"].Scalar() : std::string("unnamed");
  const YAML::Node range = root["temperature_range_C"];
  if (!range || !range.IsSequence() || range.size() != 2) {
    throw MaterialError((range ? where(source, range) : source) +
                        ": key 'temperature_range_C': expected [min, max] in deg C");
  }
  mat.theta_min_C = read_number(range[0], source, "temperature_range_C[0]");
  mat.theta_max_C = read_number(range[1], source, "temperature_range_C[1]");

  const bool has_tt = static_cast<bool>(root["transformation"]);
  const bool has_coeffs = root["e_a_per_K"] || root["e_b"] || root["p_a_MPa_per_K"] || root["p_b_MPa"];
  if (has_tt && has_coeffs) {
    throw MaterialError(source + ": give either the coefficients (e_a_per_K, e_b, p_a_MPa_per_K, "
                        "p_b_MPa) or 'transformation', not both");
  }
  if (has_tt) {
    reject_unknown_keys(root, {"format", "name", "temperature_range_C", "transformation", "notes"},
                        source, "");
    const YAML::Node t = root["transformation"];
    if (!t.IsMap()) throw MaterialError(where(source, t) + ": key 'transformation': expected a mapping");
    const std::string pre = "transformation.";
    reject_unknown_keys(t,
                        {"Ms_C", "Mf_C", "As_C", "Af_C", "slope_M_MPa_per_K", "slope_A_MPa_per_K",
                         "E_A_GPa", "E_M_GPa", "transformation_strain", "thermal_expansion_per_K",
                         "reference_temperature_C"},
                        source, pre);
    TransformationTerms tt;
    tt.Ms_C = read_scalar(t, source, "Ms_C", pre);
    tt.Mf_C = read_scalar(t, source, "Mf_C", pre);
    tt.As_C = read_scalar(t, source, "As_C", pre);
    tt.Af_C = read_scalar(t, source, "Af_C", pre);
    tt.slope_M_MPa_per_K = read_scalar(t, source, "slope_M_MPa_per_K", pre);
    tt.slope_A_MPa_per_K = read_scalar(t, source, "slope_A_MPa_per_K", pre);
    tt.E_A_GPa = read_scalar(t, source, "E_A_GPa", pre);
    tt.E_M_GPa = read_scalar(t, source, "E_M_GPa", pre);
    tt.transformation_strain = read_scalar(t, source, "transformation_strain", pre);
    tt.thermal_expansion_per_K = read_scalar(t, source, "thermal_expansion_per_K", pre, 0.0);
    tt.reference_temperature_C = read_scalar(t, source, "reference_temperature_C", pre, 22.0);
    const auto positive = [&](double v, const char* key) {
      if (v <= 0) {
        throw MaterialError(where(source, t[key]) + ": key '" + pre + key + "': value " + fmt(v) +
                            " must be positive");
      }
    };
    positive(tt.slope_M_MPa_per_K, "slope_M_MPa_per_K");
    positive(tt.slope_A_MPa_per_K, "slope_A_MPa_per_K");
    positive(tt.E_A_GPa, "E_A_GPa");
    positive(tt.E_M_GPa, "E_M_GPa");
    positive(tt.transformation_strain, "transformation_strain");
    mat.coeffs = coefficients_from_transformation_terms(tt);
  } else {
    reject_unknown_keys(root,
                        {"format", "name", "temperature_range_C", "e_a_per_K", "e_b",
                         "p_a_MPa_per_K", "p_b_MPa", "notes"},
                        source, "");
    mat.coeffs.e_per_K = read4(root, source, "e_a_per_K");
    mat.coeffs.e = read4(root, source, "e_b");
    const auto pa = read4(root, source, "p_a_MPa_per_K");
    const auto pb = read4(root, source, "p_b_MPa");
    for (int k = 0; k < 4; ++k) {
      mat.coeffs.p_Pa_per_K[k] = pa[k] * kMPa;
      mat.coeffs.p_Pa[k] = pb[k] * kMPa;
    }
  }
  validate(mat, source);
  return mat;
}

Material load_material_file(const std::string& path) {
  return parse_material(input::read_file<MaterialError>(path, input::kMaxYamlBytes, "material file"), path);
}

const Material& default_material() {
  static const Material m = parse_material(kDefaultMaterialYaml, std::string("built-in ") + kDefaultMaterialName);
  return m;
}

Material resolve_material(const std::string& name_or_path) {
  if (name_or_path == kDefaultMaterialName) return default_material();
  return load_material_file(name_or_path);
}

std::string to_yaml(const Material& m) {
  std::ostringstream os;
  os << std::setprecision(12);
  const auto list = [&](const std::array<double, 4>& a, double scale) {
    os << "[";
    for (int k = 0; k < 4; ++k) os << (k ? ", " : "") << a[k] * scale;
    os << "]\n";
  };
  os << "format: smactl-material/1\n";
  os << "name: " << m.name << "\n";
  os << "temperature_range_C: [" << m.theta_min_C << ", " << m.theta_max_C << "]\n";
  os << "e_a_per_K: ";
  list(m.coeffs.e_per_K, 1.0);
  os << "e_b: ";
  list(m.coeffs.e, 1.0);
  os << "p_a_MPa_per_K: ";
  list(m.coeffs.p_Pa_per_K, 1.0 / kMPa);
  os << "p_b_MPa: ";
  list(m.coeffs.p_Pa, 1.0 / kMPa);
  return os.str();
}

}  // namespace smactl::models
