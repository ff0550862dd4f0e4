#ifndef HOSMID_CORE_MODEL_STRUCTURE_H_
#define HOSMID_CORE_MODEL_STRUCTURE_H_

// Which real-hardware extensions of the nominal model are on (docs/model.md, "Model
// extensions"). Four groups, each with its parameters (core/parameters.h):
//   offsets  theta_offset, psi_offset   measured angle = true angle + offset, rad
//   bias     tau1_bias, tau2_bias       constant torque added to τ1, τ2, N·m
//   friction coulomb1, coulomb2         −c·tanh(rate / v_s) on each gimbal, N·m
//   lag      actuator_lag               T_a dτa/dt = τ_cmd − τa, s
// The nominal model is the structure with no group on.

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "core/parameters.h"

namespace hosmid {

// ModelExtension and kAllModelExtensions are declared with the parameter table
// (core/parameters.h), whose rows name each group's parameters.

/// "offsets" | "bias" | "friction" | "lag".
std::string_view ToString(ModelExtension extension);
/// The inverse of ToString; throws std::invalid_argument listing the known groups.
ModelExtension ModelExtensionFromString(std::string_view name);
/// The group's parameter names (the table's rows of the group, kAllParameterNames order).
std::vector<std::string_view> ExtensionParameterNames(ModelExtension extension);

/// A set of extension groups.
struct ModelStructure {
  std::array<bool, 4> on{};  // indexed by ModelExtension

  bool Has(ModelExtension e) const { return on[static_cast<std::size_t>(e)]; }
  void Set(ModelExtension e, bool value = true) { on[static_cast<std::size_t>(e)] = value; }
  bool IsNominal() const { return !(on[0] || on[1] || on[2] || on[3]); }
  /// The groups that are on, in kAllModelExtensions order.
  std::vector<ModelExtension> Extensions() const;
  /// Their names, e.g. {"offsets", "friction"}; empty for the nominal model.
  std::vector<std::string> Names() const;
  /// "nominal" or the names joined by '+', e.g. "friction+lag".
  std::string ToString() const;
  /// The extension parameter names of the groups that are on, in group order.
  std::vector<std::string_view> ParameterNames() const;
  /// Number of extension parameters (no allocation: SensitivityLayout asks it often).
  int size() const;

  bool operator==(const ModelStructure& other) const { return on == other.on; }

  static ModelStructure Nominal() { return {}; }
  /// "nominal" (or "") or a comma-separated list of group names, e.g. "offsets,friction".
  /// Throws std::invalid_argument on an unknown or repeated group.
  static ModelStructure Parse(std::string_view list);
};

/// The groups of which `p` holds at least one parameter.
ModelStructure StructureOf(const Parameters& p);

/// `p` with the parameters of every group of `structure` set (missing ones set to 0,
/// or for actuator_lag to `default_lag_s`) and those of every other group cleared.
Parameters WithStructure(const Parameters& p, const ModelStructure& structure,
                         double default_lag_s = 0.0);

}  // namespace hosmid

#endif  // HOSMID_CORE_MODEL_STRUCTURE_H_
