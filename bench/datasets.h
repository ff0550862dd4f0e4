#ifndef HOSMID_BENCH_DATASETS_H_
#define HOSMID_BENCH_DATASETS_H_

// Differentiated reference datasets and estimator helpers shared by
// bench_estimators.cc and bench_accuracy.cc (header-only, see bench/support.h).

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <tuple>

#include "bench/support.h"
#include "core/differentiate_recording.h"
#include "core/differentiated_dataset.h"
#include "core/differentiator.h"
#include "estimators/estimator.h"
#include "estimators/registry.h"

namespace hosmid::bench {

/// The differentiator options of the reference pipeline: the registry's defaults
/// (levant, order 5, Taylor, causal, automatic L) with the docs/conventions.md §4 skip of 2.5 s.
inline DifferentiatorOptions ReferenceDifferentiatorOptions(
    int order = FixedOrder().order, Discretization discretization = HosmOptions().discretization) {
  DifferentiatorOptions options;
  options.order = FixedOrder{order};
  options.hosm.discretization = discretization;
  options.skip_s = kSkipS;
  return options;
}

/// DifferentiateRecording of ReferenceSimulation(kDurationS, sigma_rad, seed) with
/// ReferenceDifferentiatorOptions(order, discretization), cached per process.
inline const DifferentiatedDataset& ReferenceDataset(double sigma_rad, int order,
                                                     Discretization discretization,
                                                     std::uint64_t seed = 1) {
  using Key = std::tuple<double, int, Discretization, std::uint64_t>;
  static std::map<Key, std::unique_ptr<DifferentiatedDataset>> cache;
  const Key key{sigma_rad, order, discretization, seed};
  auto it = cache.find(key);
  if (it == cache.end()) {
    const Recording& recording = ReferenceSimulation(kDurationS, sigma_rad, seed).recording;
    auto dataset = std::make_unique<DifferentiatedDataset>(
        DifferentiateRecording(recording, ReferenceDifferentiatorOptions(order, discretization)));
    it = cache.emplace(key, std::move(dataset)).first;
  }
  return *it->second;
}

/// The estimator that output-error starts from in these benchmarks (docs/conventions.md §4: "started
/// from an equation-error estimate").
inline constexpr std::string_view kStartEstimator = "separated";

/// True if `name` is in KnownEstimatorNames().
inline bool IsRegistered(std::string_view name) {
  for (const std::string& known : KnownEstimatorNames()) {
    if (known == name) return true;
  }
  return false;
}

/// `kStartEstimator` on `data`, or nothing if it is not registered or not usable.
inline std::optional<Estimate> StartEstimate(const DifferentiatedDataset& data) {
  if (!IsRegistered(kStartEstimator)) return std::nullopt;
  const Summary summary = MakeEstimator(kStartEstimator)->Estimate(data);
  if (!summary.IsUsable()) return std::nullopt;
  return summary.estimate;
}

/// Counters common to every estimator run: converged (1/0), usable (1/0), iterations.
inline void SetSummaryCounters(benchmark::State& state, const Summary& summary) {
  state.counters["converged"] = summary.converged() ? 1.0 : 0.0;
  state.counters["usable"] = summary.IsUsable() ? 1.0 : 0.0;
  state.counters["iterations"] = summary.iterations;
  state.counters["samples_used"] = static_cast<double>(summary.samples_used);
}

}  // namespace hosmid::bench

#endif  // HOSMID_BENCH_DATASETS_H_
