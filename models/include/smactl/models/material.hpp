// SMA material: the 16 bilinear coefficients (eq. 2.22-2.26) with their validity range, loading
// and validation of material files (format smactl-material/1, docs/formats.md), conversion from
// datasheet transformation terms, and the built-in default material `niti-default`.
#pragma once

#include <smactl/models/constitutive.hpp>

#include <stdexcept>
#include <string>

namespace smactl::models {

/// A user-facing error in a material file or definition; what() names the source, the key,
/// the value and the rule it breaks.
class MaterialError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Material {
  std::string name;
  double theta_min_C = 20.0;  ///< coefficients valid and checked on [theta_min_C, theta_max_C]
  double theta_max_C = 100.0;
  BilinearCoefficients<double> coeffs;  ///< SI: stresses in Pa, temperatures in deg C

  TemperatureDriverOptions temperature_driver_options() const {
    TemperatureDriverOptions o;
    o.theta_min_C = theta_min_C;
    o.theta_max_C = theta_max_C;
    return o;
  }
};

/// Each loop vertex (af, ms, mf, as) as an affine function of temperature:
/// strain = e_per_K * theta + e0, stress = p_Pa_per_K * theta + p0_Pa.
struct VertexLine {
  double e_per_K = 0, e0 = 0, p_Pa_per_K = 0, p0_Pa = 0;
};
struct VertexLines {
  VertexLine af, ms, mf, as;
};

/// Bilinear coefficients from the vertices (the definitions below 2.22-2.25):
/// e1 = e_af, e2 = e_ms - e_af, e3 = e_as - e_af, e4 = e_mf + e_af - e_ms - e_as (same for p).
BilinearCoefficients<double> coefficients_from_vertices(const VertexLines& v);
VertexLines vertices_from_coefficients(const BilinearCoefficients<double>& c);

/// Datasheet form. Transformation stresses follow Clausius-Clapeyron lines that vanish at the
/// transformation temperatures: p_ms = C_M (theta - Ms), p_mf = C_M (theta - Mf),
/// p_as = C_A (theta - As), p_af = C_A (theta - Af). Strains: austenite vertices
/// e = eps_th + p/E_A, martensite vertices e = eps_th + eps_L + p/E_M, with
/// eps_th = alpha (theta - theta_ref). With alpha = 0 the elastic lines of the pure phases do not
/// move with temperature (pi_theta = 0 at m = 0 and 1): the temperature driver then reports
/// `degenerate` there.
struct TransformationTerms {
  double Ms_C = 0, Mf_C = 0, As_C = 0, Af_C = 0;
  double slope_M_MPa_per_K = 0;  ///< C_M, stress slope of the AM side
  double slope_A_MPa_per_K = 0;  ///< C_A, stress slope of the MA side
  double E_A_GPa = 0, E_M_GPa = 0;
  double transformation_strain = 0;  ///< eps_L
  double thermal_expansion_per_K = 0;
  double reference_temperature_C = 22.0;
};

BilinearCoefficients<double> coefficients_from_transformation_terms(const TransformationTerms& t);

/// Checks a material over its whole temperature range; throws MaterialError naming `source`,
/// the offending key(s), the value and the rule. Rules: finite coefficients and range
/// (theta_min < theta_max); at every temperature of the range the loop is a proper
/// quadrilateral (p_ms > p_af, p_mf > p_as, p_mf > p_ms, p_as > p_af, and the same order for
/// strains), every modulus (austenite, martensite, AM side, MA side) is positive, and the loop
/// is convex (elastic slope above transformation slope at every vertex) so that the bilinear map
/// is invertible.
void validate(const Material& material, const std::string& source);

/// Parses a material file's text (YAML); `source` names it in errors.
Material parse_material(const std::string& yaml_text, const std::string& source);
Material load_material_file(const std::string& path);
/// "niti-default" (built in) or a path to a material file.
Material resolve_material(const std::string& name_or_path);
/// Writes the coefficient form of the file format.
std::string to_yaml(const Material& material);

/// The built-in default (examples/materials/niti-default.yaml, compiled in).
const Material& default_material();
extern const char* const kDefaultMaterialName;

}  // namespace smactl::models
