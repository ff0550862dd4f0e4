#include "core/order_selection.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "core/check.h"
#include "core/savitzky_golay.h"

namespace hosmid {

namespace {

// μ_1(n), μ_2(n) for n = 2 … 5, relative to n = 2 (only ratios between orders matter):
// the geometric mean over σ = 1e-7, 1e-6, 1e-5, 1e-4 rad and both channels of measured
// relative RMS error / predicted E_i, on the docs/conventions.md §4 multisine, 10 s at
// 3 kHz (exp_differentiator, noise_sweep_predictions.csv; docs/differentiators.md,
// "Automatic order"). They grow with n because the bound of f^(n+1) estimated from a
// noisy record is that of the content visible above the noise, an underestimate that
// grows with n; μ_i(5) includes order 5's breakdown at 1e-6 rad (4× its neighbours).
constexpr std::array<std::array<double, 2>, kHighestAutomaticOrder - kLowestAutomaticOrder + 1>
    kMu = {{{1.0, 1.0}, {1.2, 1.6}, {1.6, 2.9}, {2.8, 6.0}}};

// The bounds of the choice are evaluated at most at this many points per window
// (DerivativeBoundSampling): the window scan's narrow, noise-dominated windows cost
// 8N each otherwise, and the choice needs four bounds per channel. Windows wider than
// 4N / this (120 samples at 30 000) are evaluated as for the automatic L.
constexpr std::size_t kChoiceBoundPositions = 1000;

}  // namespace

std::array<double, 2> PredictedHosmErrors(int order, double noise_sigma, double lipschitz,
                                          double sample_time_s) {
  HOSMID_CHECK(order >= kLowestAutomaticOrder && order <= kHighestAutomaticOrder);
  const double l = std::max(lipschitz, std::numeric_limits<double>::min());
  const double rho =
      std::max(sample_time_s, std::pow(std::max(noise_sigma, 0.0) / l, 1.0 / (order + 1)));
  const auto& mu = kMu[static_cast<std::size_t>(order - kLowestAutomaticOrder)];
  return {mu[0] * l * std::pow(rho, order), mu[1] * l * std::pow(rho, order - 1)};
}

OrderChoice ChooseHosmOrder(const std::vector<std::span<const double>>& channels,
                            double sample_time_s) {
  if (channels.empty()) throw std::invalid_argument("ChooseHosmOrder needs at least one channel");
  OrderChoice choice;
  // One noise estimate per channel for all orders.
  std::vector<DerivativeBoundSampling> sampling(channels.size());
  for (std::size_t c = 0; c < channels.size(); ++c) {
    if (channels[c].size() < 7) break;  // EstimateDerivativeBound throws, naming the problem
    sampling[c].noise_sigma = EstimateNoiseSigma(channels[c]);
    sampling[c].max_positions = kChoiceBoundPositions;
  }
  for (int n = kLowestAutomaticOrder; n <= kHighestAutomaticOrder; ++n) {
    OrderPrediction p;
    p.order = n;
    for (std::size_t c = 0; c < channels.size(); ++c) {
      const DerivativeBound b =
          EstimateDerivativeBound(channels[c], sample_time_s, n + 1, sampling[c]);
      if (n == kLowestAutomaticOrder) choice.noise_sigma.push_back(b.noise_sigma);
      const std::array<double, 2> e = PredictedHosmErrors(n, b.noise_sigma, b.bound, sample_time_s);
      p.predicted.push_back(e);
      p.at_sampling_floor.push_back(
          std::pow(std::max(b.noise_sigma, 0.0) / std::max(b.bound, std::numeric_limits<double>::min()),
                   1.0 / (n + 1)) <= sample_time_s);
      p.log_cost += std::log(std::max(e[0], std::numeric_limits<double>::min())) +
                    std::log(std::max(e[1], std::numeric_limits<double>::min()));
    }
    choice.predictions.push_back(std::move(p));
  }
  const auto best = std::min_element(
      choice.predictions.begin(), choice.predictions.end(),
      [](const OrderPrediction& a, const OrderPrediction& b) { return a.log_cost < b.log_cost; });
  choice.order = best->order;
  return choice;
}

bool OrderChoice::AtSamplingFloor() const {
  for (const OrderPrediction& p : predictions) {
    if (p.order != order) continue;
    return std::all_of(p.at_sampling_floor.begin(), p.at_sampling_floor.end(),
                       [](bool floor) { return floor; });
  }
  return false;
}

std::string OrderChoice::Describe() const {
  if (predictions.empty()) return fmt::format("order {}", order);
  std::vector<std::string> costs;
  const double best = std::min_element(predictions.begin(), predictions.end(),
                                       [](const OrderPrediction& a, const OrderPrediction& b) {
                                         return a.log_cost < b.log_cost;
                                       })->log_cost;
  for (const OrderPrediction& p : predictions) {
    // The product of the predicted errors relative to the chosen order's.
    costs.push_back(fmt::format("{} {:.2g}", p.order, std::exp(p.log_cost - best)));
  }
  std::vector<std::string> sigmas;
  for (double s : noise_sigma) sigmas.push_back(fmt::format("{:.2g}", s));
  return fmt::format("order {} chosen automatically (noise {} rad; predicted error product "
                     "relative to it, by order: {})",
                     order, fmt::join(sigmas, ", "), fmt::join(costs, ", "));
}

}  // namespace hosmid
