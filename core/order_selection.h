#ifndef HOSMID_CORE_ORDER_SELECTION_H_
#define HOSMID_CORE_ORDER_SELECTION_H_

// The automatic HOSM order (DifferentiatorOptions::order = AutomaticOrder; `--order auto`,
// and the default differentiator auto's branch at the sampling floor): the order n whose
// predicted error of the rates and
// accelerations is smallest for the record's noise level ε and derivative bounds L_n
// (docs/differentiators.md, "Automatic order").

#include <array>
#include <span>
#include <string>
#include <vector>

namespace hosmid {

// The order policies of DifferentiatorOptions (core/differentiator_options.h):
// AutomaticOrder is resolved by ChooseHosmOrder before differentiating; BestOrder
// (ChooseHosmByReference, core/differentiate_recording.h; `--order best`) differentiates
// the whole record with every candidate — order, filtering order, the tuned Kalman filter
// — and scores it against the record's tuned RTS-smoothed derivatives: about ten times
// the work of one differentiation, where the automatic order's prediction costs a tenth
// of one.

/// The orders ChooseHosmOrder considers (order 6 and 7 were never measured better on
/// the docs/conventions.md §4 records, docs/differentiators.md).
inline constexpr int kLowestAutomaticOrder = 2;
inline constexpr int kHighestAutomaticOrder = 5;

/// Predicted errors of one candidate order, summed over the channels.
struct OrderPrediction {
  int order = 0;
  // Σ over channels and i = 1, 2 of log(E_i / RMS f^(i) scale-free: only differences
  // between orders matter), E_i the predicted error of z_i (ChooseHosmOrder).
  double log_cost = 0.0;
  // Per channel: predicted |z_1 − f'| (rad/s) and |z_2 − f''| (rad/s²).
  std::vector<std::array<double, 2>> predicted;
  // Per channel: whether the prediction is the sampling floor, ρ = τ (the noise is below
  // what order n resolves at this step: (ε/L_n)^{1/(n+1)} ≤ τ).
  std::vector<bool> at_sampling_floor;
};

struct OrderChoice {
  int order = 5;
  std::vector<double> noise_sigma;  // ε per channel (EstimateDerivativeBound's σ̂), rad
  std::vector<OrderPrediction> predictions;  // kLowestAutomaticOrder … kHighestAutomaticOrder
  /// "order 3 chosen (noise 1.0e-06, 9.9e-07 rad; predicted relative cost by order 2: …)".
  std::string Describe() const;
  /// Whether every channel's prediction at the chosen order is the sampling floor (a
  /// noiseless record, for that order).
  bool AtSamplingFloor() const;
};

/// Levant's accuracy (Levant 2003, Eq. 22; docs/conventions.md §3) for order n:
/// E_i = μ_i(n) L_n ρ^{n+1−i}, ρ = max(τ, (ε/L_n)^{1/(n+1)}), i.e. μ_i ε^{(n+1−i)/(n+1)}
/// L_n^{i/(n+1)} under noise and μ_i τ^{n+1−i} L_n (the sampling floor) without; ε the
/// channel's noise estimate, L_n its estimated sup |f^(n+1)| (EstimateDerivativeBound).
/// μ_i(n) measured (docs/differentiators.md). Cost of an order: Σ_channels Σ_{i=1,2}
/// log E_i (the product of the predicted errors: scale-free, so θ and ψ weigh alike);
/// the smallest wins, ties to the lower order. Deterministic. Each channel needs
/// ≥ 4 (kHighestAutomaticOrder + 5) samples (throws std::invalid_argument otherwise).
OrderChoice ChooseHosmOrder(const std::vector<std::span<const double>>& channels,
                            double sample_time_s);

/// The predicted E_1, E_2 of one channel with noise ε and bound L at order n, step τ.
std::array<double, 2> PredictedHosmErrors(int order, double noise_sigma, double lipschitz,
                                          double sample_time_s);

}  // namespace hosmid

#endif  // HOSMID_CORE_ORDER_SELECTION_H_
