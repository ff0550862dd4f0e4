#ifndef HOSMID_CORE_MODEL_STRUCTURE_H_
#define HOSMID_CORE_MODEL_STRUCTURE_H_

// Which real-hardware extensions of the nominal model are on (docs/model.md, "Model
// extensions"), each group with its parameters (core/parameters.h, the parameter table):
//   offsets    theta_offset, psi_offset   measured angle = true angle + offset, rad
//   bias       tau1_bias, tau2_bias       constant torque added to τ1, τ2, N·m
//   friction   coulomb1, coulomb2         −c·tanh(rate / v_s) on each gimbal, N·m
//   lag        actuator_lag               T_a dτa/dt = τ_cmd − τa, s
//   delay      input_delay                the command of row k acts from t_k + delay, s
//   gain       tau1_gain, tau2_gain       applied torque = gain × command (gain/h only
//                                         identifiable: h or one gain fixed)
//   saturation tau1_limit, tau2_limit     the command clipped at ±limit before the gain, N·m
// and the springs, k1 and k3: part of the nominal model, a group that can be removed
// ("no-springs": k1 = k3 = 0, as on most CMG rigs). The nominal model is the structure
// with no extension group on and its springs.

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "core/parameters.h"

namespace hosmid {

// ModelExtension and kAllModelExtensions are declared with the parameter table
// (core/parameters.h), whose rows name each group's parameters.

/// "offsets" | "bias" | "friction" | "lag" | "delay" | "gain" | "saturation".
std::string_view ToString(ModelExtension extension);
/// The inverse of ToString; throws std::invalid_argument listing the known groups.
ModelExtension ModelExtensionFromString(std::string_view name);
/// The group's parameter names (the table's rows of the group, kAllParameterNames order).
std::vector<std::string_view> ExtensionParameterNames(ModelExtension extension);

/// The token of the springs' removal in a structure's list: "no-springs".
inline constexpr std::string_view kNoSprings = "no-springs";

/// A set of extension groups, and whether the nominal model keeps its springs.
struct ModelStructure {
  std::array<bool, kAllModelExtensions.size()> on{};  // indexed by ModelExtension
  // The springs k1, k3 of the nominal model; false: removed (k1 = k3 = 0, not fitted).
  bool springs = true;

  bool Has(ModelExtension e) const { return on[static_cast<std::size_t>(e)]; }
  void Set(ModelExtension e, bool value = true) { on[static_cast<std::size_t>(e)] = value; }
  /// No extension group on (the springs may be removed).
  bool IsNominal() const {
    for (bool b : on) {
      if (b) return false;
    }
    return true;
  }
  /// The groups of the nominal model that are removed: {"springs"} or {}.
  std::vector<std::string> Removed() const;
  /// The groups that are on, in kAllModelExtensions order.
  std::vector<ModelExtension> Extensions() const;
  /// Their names, e.g. {"offsets", "friction"}; empty for the nominal model.
  std::vector<std::string> Names() const;
  /// "nominal" or the names joined by '+', e.g. "friction+lag", with "no-springs" when
  /// the springs are removed ("no-springs", "offsets+no-springs").
  std::string ToString() const;
  /// The extension parameter names of the groups that are on, in group order.
  std::vector<std::string_view> ParameterNames() const;
  /// Number of extension parameters (no allocation: SensitivityLayout asks it often).
  int size() const;

  bool operator==(const ModelStructure& other) const { return on == other.on && springs == other.springs; }

  static ModelStructure Nominal() { return {}; }
  /// "nominal" (or "") or a comma-separated list of group names, e.g. "offsets,friction",
  /// where "no-springs" removes the springs ("no-springs,gain"). Throws
  /// std::invalid_argument on an unknown or repeated group.
  static ModelStructure Parse(std::string_view list);
};

/// The groups of which `p` holds at least one parameter.
ModelStructure StructureOf(const Parameters& p);

/// The values WithStructure gives the parameters a start does not have.
struct StructureDefaults {
  double actuator_lag_s = 0.0;  // s
  // The saturation limits, N·m (> 0 where the group is on: no neutral value clips nothing
  // and still moves the fit; the fit scans for them, estimators/output_error.cc).
  double tau1_limit = 0.0, tau2_limit = 0.0;
};

/// `p` with the parameters of every group of `structure` set (missing ones to the
/// table's neutral value — 0, the gains 1 — or to `defaults` for the lag and the limits)
/// and those of every other group cleared; without springs k1 = k3 = 0.
Parameters WithStructure(const Parameters& p, const ModelStructure& structure,
                         const StructureDefaults& defaults = {});

}  // namespace hosmid

#endif  // HOSMID_CORE_MODEL_STRUCTURE_H_
