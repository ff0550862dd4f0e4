#ifndef HOSMID_SOLVERS_EXTENSION_SCORES_H_
#define HOSMID_SOLVERS_EXTENSION_SCORES_H_

// What adding a model extension group to a fitted structure would gain, without fitting
// it: the score (Lagrange multiplier) test of docs/output_error.md, "Model structure".
// At the fit's estimate q̂ (residuals r = y(q̂) − ỹ, RSS = ‖r‖²) with the group's parameters
// β at their neutral values (0; the gains 1), one Gauss–Newton step in the joint
// coordinates [q, β] lowers the RSS by
//
//   ΔRSS_g = ‖P J_β (J_βᵀ P J_β)⁻¹ J_βᵀ P r‖²,   P = I − J_q (J_qᵀ J_q)⁻¹ J_qᵀ,
//
// J_q the sensitivities of the structure's unknowns (the free parameters and the initial
// state of each shooting segment), J_β the group's. One sensitivity pass over the union of the candidates gives every group's
// ΔRSS from one triangular factor of [J_q | J_β… | r] (solvers/row_block_qr.h). A
// nonnegative parameter (a Coulomb torque, the lag) whose step would be negative is held
// at 0 (the group's step is then taken on its other parameters). Special neutral points:
//   - the lag at 0 is a delay of the same size to first order: its ΔRSS is that of the
//     delay's column with a nonnegative step (0 when the structure has the delay);
//   - the limits at "clips nothing" have no sensitivity: the saturation's ΔRSS is the
//     best RSS decrease of a scan of each limit over fractions of the largest command
//     (the other parameters held: a lower bound of what its fit gains).
// The predicted ΔRSS is local: model selection orders and prunes its candidate fits with
// it and decides on the fits (estimators/model_selection.cc).

#include <array>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/dynamics.h"
#include "core/model_structure.h"
#include "core/parameters.h"
#include "solvers/output_error_fit.h"

namespace hosmid {

/// Fractions of the largest command |τ_i| a saturation limit is scanned over (1: clips
/// nothing), by the fit's start and by ScoreExtensions.
inline constexpr std::array<double, 8> kLimitScanFractions = {1.0, 0.85, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2};
// A free limit that a fit left clipping nothing (at or above its channel's largest command,
// where no residual depends on it) is refitted from this fraction of that command.
inline constexpr double kLimitStartCeiling = 0.98;

struct ExtensionScores {
  // Σ r² over the included samples at the estimate, rad².
  double rss = 0.0;
  // Residuals that enter the fit (2 per included sample).
  std::size_t residual_count = 0;
  // The predicted RSS decrease of each candidate group, rad² (≥ 0).
  std::map<ModelExtension, double> rss_decrease;
};

/// The scores of `candidates` (groups not in `structure`) at the estimate p of an
/// output-error fit of `structure` on `data`: x(t_0) = x0, and the states of the shooting
/// segments after the first (solvers/fit_segments.h; empty: single shooting), each piece's
/// state an unknown of its own; `substeps` RK4 substeps (0: AccurateSubsteps, single
/// shooting only); `fixed`: parameter names held (their columns are not unknowns);
/// with_inertia_difference: D is an unknown. nullopt if the model diverges at p or no
/// sample is included.
std::optional<ExtensionScores> ScoreExtensions(const OutputErrorData& data, const Parameters& p,
                                               const State4d& x0, std::span<const SegmentStart> segments,
                                               int substeps, const ModelStructure& structure,
                                               std::span<const ModelExtension> candidates,
                                               std::span<const std::string> fixed, bool with_inertia_difference);

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_EXTENSION_SCORES_H_
