// Accuracy against noise level and differentiator order — the framework's question.
// The docs/conventions.md §4 reference problem (paper gyroscope, multisine, 10 s at 3 kHz) with
// Gaussian noise of 1σ = sigma on θ and ψ (seed 1, the same realization for every
// estimator and order), differentiated by levant of order n (automatic L, 2.5 s
// skipped), then every registered estimator:
//
//   BM_Accuracy/<estimator>/sigma:<σ>/order:<n>/<taylor|euler>
//   BM_Accuracy/<estimator>/sigma:<σ>/true-derivatives   the simulator's states and
//                                       accelerations instead of a differentiator
//   BM_DifferentiatorAccuracy/sigma:<σ>/order:<n>/<taylor|euler>   the dataset itself:
//                                       rel_rms_rate, rel_rms_acceleration (relative RMS
//                                       error of θ̇, ψ̇ and θ̈, ψ̈ over the valid window,
//                                       worse channel), valid_samples; the time shown
//                                       is DifferentiateRecording's (first run only)
//
// Each runs once (Iterations(1): the result is deterministic; the time shown is the
// estimator's alone). Counters, all dimensionless:
//   err_h, err_Jy, err_Jz, err_k1 … err_k4   |p̂ − p| / |p| (1e-2 = 1 %)
//   err_max                                   the largest of them
//   crlb_ratio_max (σ > 0)                    max over the parameters of
//                                             |p̂ − p| / CRLB σ_p: how far from an
//                                             efficient estimator (≈ 1–3 is efficient,
//                                             a single realization)
//   converged, usable                         the Summary's status
// output-error refines the separated estimate of the same dataset (as identify does).
// The paper's Table 1 (noiseless) and Table 2 (σ = 1e-6, explicit Euler) are the
// baseline: err_k3 = 9.5 there. Smoke mode (bench/support.h): σ = 1e-6, order 5, Taylor.

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include "bench/datasets.h"
#include "bench/support.h"
#include "core/excitation.h"
#include "core/parameters.h"
#include "estimators/registry.h"
#include "solvers/cramer_rao_bound.h"
#include "solvers/simulator.h"

namespace hosmid::bench {
namespace {

struct Case {
  std::string estimator;
  double sigma_rad = 0.0;
  int order = 5;
  Discretization discretization = Discretization::kTaylor;
  // The simulator's true states and accelerations instead of a differentiator (the
  // measured angles stay noisy): separates the estimator's own error from the
  // differentiator's.
  bool true_derivatives = false;
};

// The reference record of noise sigma_rad with the true derivatives, 2.5 s skipped.
const DifferentiatedDataset& TrueDerivativeDataset(double sigma_rad) {
  static std::map<double, std::unique_ptr<DifferentiatedDataset>> cache;
  auto it = cache.find(sigma_rad);
  if (it == cache.end()) {
    const SimulationResult& sim = ReferenceSimulation(kDurationS, sigma_rad);
    it = cache
             .emplace(sigma_rad, std::make_unique<DifferentiatedDataset>(DatasetFromStates(
                                     sim.recording, sim.states, sim.accelerations, kSkipS)))
             .first;
  }
  return *it->second;
}

// Relative CRLB standard deviations per rad of σ (they are linear in σ), computed once
// for the reference record with x(t_0) unknown, as the output-error fit has it.
const ParameterVector& RelativeCrlbPerSigma() {
  static const ParameterVector bound = [] {
    const std::vector<double> t = UniformTimeGrid(kDurationS, kRateHz);
    const CramerRaoBoundResult r =
        CramerRaoBound(Parameters::Paper(), MultisineExcitation(t), State4d::Zero(), 1.0);
    return ParameterVector(r.relative_standard_deviations);
  }();
  return bound;
}

void BM_Accuracy(benchmark::State& state, const Case& c) {
  const DifferentiatedDataset& data =
      c.true_derivatives ? TrueDerivativeDataset(c.sigma_rad)
                         : ReferenceDataset(c.sigma_rad, c.order, c.discretization);
  const std::unique_ptr<Estimator> estimator = MakeEstimator(c.estimator);
  std::optional<Estimate> start;
  if (EstimatorTraitsOf(c.estimator).refines_start) start = StartEstimate(data);
  Summary summary;
  for (auto _ : state) {
    summary = estimator->Estimate(data, start ? &*start : nullptr);
    KeepAlive(summary);
  }
  SetSummaryCounters(state, summary);
  const Parameters truth = Parameters::Paper();
  SetRelativeErrorCounters(state, summary.estimate.parameters, truth);
  if (c.sigma_rad > 0.0) {
    double worst = 0.0;
    for (int i = 0; i < 7; ++i) {
      const double error = state.counters["err_" + std::string(kParameterNames[i])];
      worst = std::max(worst, error / (RelativeCrlbPerSigma()[i] * c.sigma_rad));
    }
    state.counters["crlb_ratio_max"] = worst;
  }
  state.SetLabel(std::string(ToString(summary.status)));
}

// The differentiator alone: relative RMS error of the rates [θ̇, ψ̇] and accelerations
// [θ̈, ψ̈] against the simulator's, over the dataset's valid window (‖error‖ / ‖truth‖
// per channel, the larger of the two channels reported).
void BM_DifferentiatorAccuracy(benchmark::State& state, const Case& c) {
  const SimulationResult& sim = ReferenceSimulation(kDurationS, c.sigma_rad);
  const DifferentiatedDataset* data = nullptr;
  for (auto _ : state) {
    data = &ReferenceDataset(c.sigma_rad, c.order, c.discretization);
    KeepAlive(data);
  }
  double rate_error[2] = {0, 0}, rate_norm[2] = {0, 0};
  double acc_error[2] = {0, 0}, acc_norm[2] = {0, 0};
  for (std::size_t k = data->valid_begin; k < data->valid_end; ++k) {
    for (int channel = 0; channel < 2; ++channel) {
      const double rate = sim.states[k][2 * channel + 1];
      rate_error[channel] += std::pow(data->x[k][2 * channel + 1] - rate, 2);
      rate_norm[channel] += rate * rate;
      const double acc = sim.accelerations[k][channel];
      acc_error[channel] += std::pow(data->acceleration[k][channel] - acc, 2);
      acc_norm[channel] += acc * acc;
    }
  }
  auto worst = [](const double* e, const double* n) {
    return std::max(std::sqrt(e[0] / n[0]), std::sqrt(e[1] / n[1]));
  };
  state.counters["rel_rms_rate"] = worst(rate_error, rate_norm);
  state.counters["rel_rms_acceleration"] = worst(acc_error, acc_norm);
  state.counters["valid_samples"] = static_cast<double>(data->valid_size());
  state.SetLabel(data->differentiator);
}

void RegisterAll(const BenchConfig& config) {
  std::vector<double> sigmas = {0.0, 1e-7, 1e-6, 1e-5};
  std::vector<int> orders = {2, 3, 4, 5, 6, 7};
  // The paper's explicit Euler at the orders worth comparing.
  std::vector<int> euler_orders = {3, 5};
  if (config.smoke) {
    sigmas = {1e-6};
    orders = {5};
    euler_orders = {};
  }
  for (const std::string& estimator : KnownEstimatorNames()) {
    for (double sigma : sigmas) {
      auto add = [&](int order, Discretization discretization) {
        if (estimator == KnownEstimatorNames().front()) {
          const Case d{"", sigma, order, discretization};
          const std::string dname = fmt::format("BM_DifferentiatorAccuracy/sigma:{:g}/order:{}/{}",
                                                sigma, order, ToString(discretization));
          benchmark::RegisterBenchmark(dname.c_str(), BM_DifferentiatorAccuracy, d)
              ->Iterations(1)
              ->Unit(benchmark::kMillisecond);
        }
        const Case c{estimator, sigma, order, discretization};
        const std::string name = fmt::format("BM_Accuracy/{}/sigma:{:g}/order:{}/{}", estimator,
                                             sigma, order, ToString(discretization));
        benchmark::RegisterBenchmark(name.c_str(), BM_Accuracy, c)
            ->Iterations(1)
            ->Unit(benchmark::kMillisecond);
      };
      for (int order : orders) add(order, Discretization::kTaylor);
      for (int order : euler_orders) add(order, Discretization::kEuler);
      if (!config.smoke) {
        Case c{estimator, sigma, 0, Discretization::kTaylor, true};
        const std::string name =
            fmt::format("BM_Accuracy/{}/sigma:{:g}/true-derivatives", estimator, sigma);
        benchmark::RegisterBenchmark(name.c_str(), BM_Accuracy, c)
            ->Iterations(1)
            ->Unit(benchmark::kMillisecond);
      }
    }
  }
}

}  // namespace
}  // namespace hosmid::bench

int main(int argc, char** argv) {
  return hosmid::bench::BenchmarkMain(argc, argv, hosmid::bench::RegisterAll);
}
