#ifndef HOSMID_CORE_PARAMETERS_H_
#define HOSMID_CORE_PARAMETERS_H_

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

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
  //   delay:    the command of row k acts from t_k + input_delay, s (negative: it leads
  //             its row, as on loggers that stamp the angle after the command went out);
  std::optional<double> input_delay = std::nullopt;
  //   gain:     applied torque = gain × command (torque constants known to ~10 %; only
  //             gain/h is identifiable: h or one gain must be fixed), dimensionless (> 0);
  std::optional<double> tau1_gain = std::nullopt;
  std::optional<double> tau2_gain = std::nullopt;
  //   saturation: the command is clipped at ±limit before the gain, N·m (> 0).
  std::optional<double> tau1_limit = std::nullopt;
  std::optional<double> tau2_limit = std::nullopt;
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

/// The real-hardware extension groups of the model (docs/model.md, "Model extensions";
/// core/model_structure.h names them and holds a set of them).
enum class ModelExtension { kOffsets, kBias, kFriction, kLag, kDelay, kGain, kSaturation };

inline constexpr std::array<ModelExtension, 7> kAllModelExtensions = {
    ModelExtension::kOffsets, ModelExtension::kBias,  ModelExtension::kFriction,  ModelExtension::kLag,
    ModelExtension::kDelay,   ModelExtension::kGain,  ModelExtension::kSaturation};

/// What part of the model a parameter belongs to.
enum class ParameterKind {
  kCore,                // the seven, always estimated: [h, Jy, Jz, k1, k2, k3, k4]
  kInertiaDifference,   // D, estimated when asked (else D = Jy)
  kExtension,           // a parameter of an extension group (ParameterInfo::extension)
};

/// How the output-error fit treats a parameter (solvers/fit_coordinates.h): the coordinate
/// z it fits and its bound.
enum class ParameterScale {
  kLogarithmic,        // positive: z = log q (h, Jy, Jz, D, T_a)
  kSpring,             // ≥ 0, z = q / its start value (k1..k4)
  kAngle,              // z = q / the motion amplitude (offsets)
  kTorque,             // z = q / (k̄ × motion amplitude) (biases)
  kNonnegativeTorque,  // the same, ≥ 0 (Coulomb torques)
  kDelay,              // z = q / the sample time (the input delay; either sign)
};

/// The values a parameter may take (Parameters::IsValid).
enum class ParameterSign {
  kAny,          // offsets, biases, the delay
  kNonnegative,  // k1..k4, Coulomb torques, the lag (0 = no lag)
  kPositive,     // h, Jy, Jz, D (checked with their own messages), gains, limits
};

/// One row of THE parameter table: every representation of the parameter set — the
/// vector order, JSON keys, Python's order, --fix/--bound lookups, reports, the fit's
/// coordinates — is read from kParameterTable.
struct ParameterInfo {
  std::string_view name;         // key in JSON, --fix/--bound, Python, reports
  std::string_view unit;         // SI
  ParameterKind kind;
  ModelExtension extension;      // its group (kind kExtension only)
  ParameterScale scale;
  ParameterSign sign;
  // Its slot in Parameters: `core` for the seven, `optional` for D and the extensions.
  double Parameters::*core;
  std::optional<double> Parameters::*optional;
  std::string_view description;  // one line

};

/// The canonical order: the seven, D, then the extension parameters in group order.
inline constexpr std::array<ParameterInfo, 20> kParameterTable = {{
    {"h", "N·m·s", ParameterKind::kCore, {}, ParameterScale::kLogarithmic, ParameterSign::kPositive, &Parameters::h,
     nullptr, "spin angular momentum of the rotor"},
    {"Jy", "kg·m²", ParameterKind::kCore, {}, ParameterScale::kLogarithmic, ParameterSign::kPositive, &Parameters::Jy,
     nullptr, "total moment of inertia, pitch channel"},
    {"Jz", "kg·m²", ParameterKind::kCore, {}, ParameterScale::kLogarithmic, ParameterSign::kPositive, &Parameters::Jz,
     nullptr, "total moment of inertia, yaw channel"},
    {"k1", "N·m/rad", ParameterKind::kCore, {}, ParameterScale::kSpring, ParameterSign::kNonnegative, &Parameters::k1,
     nullptr, "pitch spring constant"},
    {"k2", "N·m·s/rad", ParameterKind::kCore, {}, ParameterScale::kSpring, ParameterSign::kNonnegative,
     &Parameters::k2, nullptr, "pitch viscous friction constant"},
    {"k3", "N·m/rad", ParameterKind::kCore, {}, ParameterScale::kSpring, ParameterSign::kNonnegative, &Parameters::k3,
     nullptr, "yaw spring constant"},
    {"k4", "N·m·s/rad", ParameterKind::kCore, {}, ParameterScale::kSpring, ParameterSign::kNonnegative,
     &Parameters::k4, nullptr, "yaw viscous friction constant"},
    {"D", "kg·m²", ParameterKind::kInertiaDifference, {}, ParameterScale::kLogarithmic, ParameterSign::kPositive,
     nullptr, &Parameters::D, "inertia difference in the large-angle terms (D = Jy unless estimated)"},
    {"theta_offset", "rad", ParameterKind::kExtension, ModelExtension::kOffsets, ParameterScale::kAngle,
     ParameterSign::kAny, nullptr, &Parameters::theta_offset, "measured θ − true θ"},
    {"psi_offset", "rad", ParameterKind::kExtension, ModelExtension::kOffsets, ParameterScale::kAngle,
     ParameterSign::kAny, nullptr, &Parameters::psi_offset, "measured ψ − true ψ"},
    {"tau1_bias", "N·m", ParameterKind::kExtension, ModelExtension::kBias, ParameterScale::kTorque, ParameterSign::kAny,
     nullptr, &Parameters::tau1_bias, "constant torque added to τ1"},
    {"tau2_bias", "N·m", ParameterKind::kExtension, ModelExtension::kBias, ParameterScale::kTorque, ParameterSign::kAny,
     nullptr, &Parameters::tau2_bias, "constant torque added to τ2"},
    {"coulomb1", "N·m", ParameterKind::kExtension, ModelExtension::kFriction, ParameterScale::kNonnegativeTorque,
     ParameterSign::kNonnegative, nullptr, &Parameters::coulomb1, "Coulomb friction torque, pitch: −c·tanh(θ̇ / v_s)"},
    {"coulomb2", "N·m", ParameterKind::kExtension, ModelExtension::kFriction, ParameterScale::kNonnegativeTorque,
     ParameterSign::kNonnegative, nullptr, &Parameters::coulomb2, "Coulomb friction torque, yaw: −c·tanh(ψ̇ / v_s)"},
    {"actuator_lag", "s", ParameterKind::kExtension, ModelExtension::kLag, ParameterScale::kLogarithmic,
     ParameterSign::kNonnegative, nullptr, &Parameters::actuator_lag,
     "actuator time constant T_a: T_a dτa/dt = τ_cmd − τa"},
    {"input_delay", "s", ParameterKind::kExtension, ModelExtension::kDelay, ParameterScale::kDelay, ParameterSign::kAny,
     nullptr, &Parameters::input_delay, "the command of row k acts from t_k + input_delay (negative: leads its row)"},
    {"tau1_gain", "1", ParameterKind::kExtension, ModelExtension::kGain, ParameterScale::kLogarithmic,
     ParameterSign::kPositive, nullptr, &Parameters::tau1_gain, "applied τ1 = gain × command"},
    {"tau2_gain", "1", ParameterKind::kExtension, ModelExtension::kGain, ParameterScale::kLogarithmic,
     ParameterSign::kPositive, nullptr, &Parameters::tau2_gain, "applied τ2 = gain × command"},
    {"tau1_limit", "N·m", ParameterKind::kExtension, ModelExtension::kSaturation, ParameterScale::kLogarithmic,
     ParameterSign::kPositive, nullptr, &Parameters::tau1_limit, "the τ1 command clipped at ±limit before the gain"},
    {"tau2_limit", "N·m", ParameterKind::kExtension, ModelExtension::kSaturation, ParameterScale::kLogarithmic,
     ParameterSign::kPositive, nullptr, &Parameters::tau2_limit, "the τ2 command clipped at ±limit before the gain"},
}};

/// The number of the seven (the rows of kind kCore, first in the table).
inline constexpr std::size_t kCoreParameterCount = 7;

namespace internal {
template <std::size_t N>
constexpr std::array<std::string_view, N> TableNames() {
  std::array<std::string_view, N> names{};
  for (std::size_t i = 0; i < N; ++i) names[i] = kParameterTable[i].name;
  return names;
}
}  // namespace internal

/// Names of the seven identified parameters, in the canonical order
/// [h, Jy, Jz, k1, k2, k3, k4] used by every vector form (the table's first rows).
inline constexpr std::array<std::string_view, kCoreParameterCount> kParameterNames =
    internal::TableNames<kCoreParameterCount>();
using ParameterVector = Eigen::Matrix<double, 7, 1>;

/// Every name a parameters JSON may hold besides friction_velocity, in table order: the
/// seven, D, then the extension parameters in group order (offsets, bias, friction, lag,
/// delay, gain, saturation).
inline constexpr std::array<std::string_view, kParameterTable.size()> kAllParameterNames =
    internal::TableNames<kParameterTable.size()>();

/// The table's row of a name; null if it is not a parameter.
const ParameterInfo* FindParameterInfo(std::string_view name);
/// The table's row of a name; throws std::invalid_argument listing the known names.
const ParameterInfo& ParameterInfoOf(std::string_view name);
/// Whether `name` is one of the seven.
bool IsCoreParameter(std::string_view name);
/// The rows of an extension group, in table order.
std::vector<const ParameterInfo*> ExtensionParameters(ModelExtension extension);

/// [h, Jy, Jz, k1, k2, k3, k4]; D is not part of the vector.
ParameterVector ToVector(const Parameters& p);
/// Inverse of ToVector; D is left unset (D = Jy).
Parameters FromVector(const ParameterVector& v);
/// The parameter by name (one of kParameterNames, or "D"); throws on an unknown name.
double ParameterByName(const Parameters& p, std::string_view name);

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
