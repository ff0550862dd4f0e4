#ifndef HOSMID_CORE_PARAMETERS_H_
#define HOSMID_CORE_PARAMETERS_H_

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>

namespace hosmid {

/// Physical parameters of the yaw-pitch gimbaled gyroscope (docs/conventions.md §1), SI units.
struct Parameters {
  double h = 0.0;   // spin angular momentum of the rotor, N·m·s
  double Jy = 0.0;  // total moment of inertia, pitch channel, kg·m²
  double Jz = 0.0;  // total moment of inertia, yaw channel, kg·m²
  double k1 = 0.0;  // pitch spring constant, N·m/rad
  double k2 = 0.0;  // pitch viscous friction constant, N·m·s/rad
  double k3 = 0.0;  // yaw spring constant, N·m/rad
  double k4 = 0.0;  // yaw viscous friction constant, N·m·s/rad
  // Inertia difference in the large-angle terms, kg·m²; D = Jy when not given.
  std::optional<double> D;

  // Real-hardware extensions (docs/model.md, "Model extensions"), each group off unless
  // its keys are given (core/model_structure.h names the groups):
  //   offsets:  measured angle = true angle + offset, rad;
  std::optional<double> theta_offset = std::nullopt;
  std::optional<double> psi_offset = std::nullopt;
  //   bias:     constant torque added to τ1, τ2 (spring equilibrium off the gimbal zero), N·m;
  std::optional<double> tau1_bias = std::nullopt;
  std::optional<double> tau2_bias = std::nullopt;
  //   friction: Coulomb torque −c·tanh(rate / friction_velocity) on each gimbal, N·m (≥ 0);
  std::optional<double> coulomb1 = std::nullopt;
  std::optional<double> coulomb2 = std::nullopt;
  //   lag:      applied torque τa follows the held command, T_a dτa/dt = τ_cmd − τa,
  //             τa(t_0) = the first command; T_a in s (≥ 0, 0 = no lag).
  std::optional<double> actuator_lag = std::nullopt;
  // v_s of the friction law, rad/s: a model option, never estimated (> 0).
  double friction_velocity = kDefaultFrictionVelocity;
  static constexpr double kDefaultFrictionVelocity = 1e-3;

  /// D if given, else Jy (docs/conventions.md §1).
  double inertia_difference() const { return D.value_or(Jy); }

  /// The paper's gyroscope (Eq. 35, Table 1).
  static Parameters Paper();

  /// Positive, finite h, Jy, Jz; finite k1..k4; finite D with Jz − D > 0 if given;
  /// finite extensions, coulomb1, coulomb2, actuator_lag ≥ 0, friction_velocity > 0.
  bool IsValid(std::string* why) const;
  /// Throws std::invalid_argument with the reason if !IsValid.
  void Validate() const;
};

/// Names of the seven identified parameters, in the canonical order
/// [h, Jy, Jz, k1, k2, k3, k4] used by every vector form.
inline constexpr std::array<std::string_view, 7> kParameterNames = {"h",  "Jy", "Jz", "k1",
                                                                    "k2", "k3", "k4"};
using ParameterVector = Eigen::Matrix<double, 7, 1>;

/// [h, Jy, Jz, k1, k2, k3, k4]; D is not part of the vector.
ParameterVector ToVector(const Parameters& p);
/// Inverse of ToVector; D is left unset (D = Jy).
Parameters FromVector(const ParameterVector& v);
/// The parameter by name (one of kParameterNames, or "D"); throws on an unknown name.
double ParameterByName(const Parameters& p, std::string_view name);

/// Every name a parameters JSON may hold besides friction_velocity: the seven, D, then
/// the extension parameters in group order (offsets, bias, friction, lag).
inline constexpr std::array<std::string_view, 15> kAllParameterNames = {
    "h",        "Jy",        "Jz",        "k1",       "k2",       "k3",
    "k4",       "D",         "theta_offset", "psi_offset", "tau1_bias", "tau2_bias",
    "coulomb1", "coulomb2",  "actuator_lag"};
/// The slot of a named parameter (kAllParameterNames): the seven are always set, D and
/// the extensions may be unset (nullopt). Throws std::invalid_argument on an unknown name.
std::optional<double> FindParameter(const Parameters& p, std::string_view name);
/// Sets a named parameter (kAllParameterNames); throws on an unknown name.
void SetParameter(Parameters* p, std::string_view name, double value);
/// Unsets D or an extension parameter; throws on an unknown name or one of the seven.
void ClearParameter(Parameters* p, std::string_view name);

/// Parses a JSON object with keys h, Jy, Jz, k1..k4 and optionally D, at top level or
/// under "parameters" (so an identify result can be fed back, e.g. `simulate --params
/// result.json`; the whole result, standard errors included, is read by
/// estimators/result_json.h, which uses this parser for its "parameters"). Unknown keys
/// inside the parameter object are rejected. Throws std::invalid_argument naming the
/// problem.
Parameters ParametersFromJson(std::string_view json_text);
Parameters ReadParametersJson(const std::filesystem::path& path);
/// {"h": …, …, "D": … (only if set)} with round-trip precision.
std::string ParametersToJson(const Parameters& p);

}  // namespace hosmid

#endif  // HOSMID_CORE_PARAMETERS_H_
