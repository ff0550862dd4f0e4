// Accuracy against noise level and differentiator order — the framework's question.
// The SPEC §4 reference problem (paper gyroscope, multisine, 10 s at 3 kHz) with
// Gaussian noise of 1σ = sigma on θ and ψ (seed 1, the same realization for every
// estimator and order), differentiated by levant of order n (automatic L, 2.5 s
// skipped), then every registered estimator:
//
//   BM_Accuracy/<estimator>/sigma:<σ>/order:<n>/<taylor|euler>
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

#include <array>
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

namespace hosmid::bench {
namespace {

struct Case {
  std::string estimator;
  double sigma_rad = 0.0;
  int order = 5;
  Discretization discretization = Discretization::kTaylor;
};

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
  const DifferentiatedDataset& data = ReferenceDataset(c.sigma_rad, c.order, c.discretization);
  const std::unique_ptr<Estimator> estimator = MakeEstimator(c.estimator);
  std::optional<Estimate> start;
  if (RefinesStart(c.estimator)) start = StartEstimate(data);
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
        const Case c{estimator, sigma, order, discretization};
        const std::string name = fmt::format("BM_Accuracy/{}/sigma:{:g}/order:{}/{}", estimator,
                                             sigma, order, ToString(discretization));
        benchmark::RegisterBenchmark(name.c_str(), BM_Accuracy, c)
            ->Iterations(1)
            ->Unit(benchmark::kMillisecond);
      };
      for (int order : orders) add(order, Discretization::kTaylor);
      for (int order : euler_orders) add(order, Discretization::kEuler);
    }
  }
}

}  // namespace
}  // namespace hosmid::bench

int main(int argc, char** argv) {
  return hosmid::bench::BenchmarkMain(argc, argv, hosmid::bench::RegisterAll);
}
