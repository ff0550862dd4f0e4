// Speed of the estimators on the SPEC §4 reference problem (paper gyroscope, multisine,
// 10 s at 3 kHz = 30 001 samples, noise 1σ = 1e-6 rad, seed 1), the output-error fit
// alone, and its peak memory.
//
//   BM_OutputErrorFit/uncertainty:<0|1>  FitOutputError (solvers/output_error_fit.h)
//                                        from every parameter 20 % off, x(t_0) = 0;
//                                        1 = with ceres::Covariance and the CRLB at the
//                                        estimate. Target ≤ 0.5 s.
//   BM_OutputErrorFitPeakMemory          peak resident set during that fit (30k samples)
//
// Counters: iterations (LM steps), jacobian_evaluations, err_max (largest relative
// parameter error), peak_rss_MB / delta_rss_MB (bytes of resident memory above the
// process's own before the call). Smoke mode (bench/support.h) runs the same set once.

#include <cstdint>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "bench/support.h"
#include "core/parameters.h"
#include "solvers/output_error_fit.h"
#include "solvers/simulator.h"

namespace hosmid::bench {
namespace {

// SPEC §4 reference noise level, rad (the paper's Table 2).
constexpr double kReferenceSigmaRad = 1e-6;

OutputErrorData OutputErrorDataFrom(const Recording& recording) {
  OutputErrorData data;
  data.t = recording.t;
  data.torque = TorqueSamples(recording);
  data.theta_measured = recording.theta;
  data.psi_measured = recording.psi;
  return data;
}

// Every parameter 20 % off the truth, alternately high and low: a poor start, as an
// equation-error estimate under heavy noise would be.
Parameters PerturbedStart() {
  ParameterVector v = ToVector(Parameters::Paper());
  for (int i = 0; i < 7; ++i) v[i] *= (i % 2 == 0) ? 1.2 : 0.8;
  return FromVector(v);
}

void BM_OutputErrorFit(benchmark::State& state) {
  const SimulationResult& sim = ReferenceSimulation(kDurationS, kReferenceSigmaRad);
  const OutputErrorData data = OutputErrorDataFrom(sim.recording);
  OutputErrorFitOptions options;
  options.compute_uncertainty = state.range(0) != 0;
  const Parameters start = PerturbedStart();
  OutputErrorFitResult result;
  for (auto _ : state) {
    result = FitOutputError(data, start, State4d::Zero(), options);
    benchmark::DoNotOptimize(result.final_cost);
  }
  if (!result.usable) state.SkipWithError(("fit not usable: " + result.message).c_str());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(data.size()));
  state.counters["iterations"] = result.iterations;
  state.counters["jacobian_evaluations"] = result.jacobian_evaluations;
  state.counters["jacobian_share"] = result.jacobian_time_s / result.solver_time_s;
  state.counters["covariance_s"] = result.covariance_time_s;
  SetRelativeErrorCounters(state, result.parameters, Parameters::Paper());
}

void BM_OutputErrorFitPeakMemory(benchmark::State& state) {
  const SimulationResult& sim = ReferenceSimulation(kDurationS, kReferenceSigmaRad);
  const Parameters start = PerturbedStart();
  double peak = -1.0;
  double before = -1.0;
  for (auto _ : state) {
    before = ResidentSetBytes();
    if (!ResetPeakResidentSet()) {
      state.SkipWithError("cannot reset the peak resident set (/proc/self/clear_refs)");
      break;
    }
    // The data copy is part of what the pipeline holds.
    const OutputErrorData data = OutputErrorDataFrom(sim.recording);
    const OutputErrorFitResult result = FitOutputError(data, start, State4d::Zero());
    benchmark::DoNotOptimize(result.final_cost);
    peak = PeakResidentSetBytes();
  }
  state.counters["samples"] = static_cast<double>(sim.recording.size());
  state.counters["peak_rss_MB"] = peak / 1e6;
  state.counters["delta_rss_MB"] = (peak - before) / 1e6;
}

void RegisterAll(const BenchConfig& /*config*/) {
  benchmark::RegisterBenchmark("BM_OutputErrorFit", BM_OutputErrorFit)
      ->ArgName("uncertainty")
      ->Arg(0)
      ->Arg(1)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_OutputErrorFitPeakMemory", BM_OutputErrorFitPeakMemory)
      ->Iterations(1)
      ->Unit(benchmark::kMillisecond);
}

}  // namespace
}  // namespace hosmid::bench

int main(int argc, char** argv) {
  return hosmid::bench::BenchmarkMain(argc, argv, hosmid::bench::RegisterAll);
}
