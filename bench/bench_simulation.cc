// Speed of the truth simulation and of the fixed-step machinery behind the output-error
// fit and the Cramér–Rao bound, on the docs/conventions.md §4 reference problem (paper gyroscope,
// multisine, 10 s at 3 kHz = 30 001 samples), and their scaling in record length.
//
//   BM_Simulate/<excitation>           CVODE truth (solvers/simulator.h), target tens of ms
//   BM_SimulateTaylorOrder/<Q>         the same with the per-interval Taylor order Q
//                                      (Q = 0: plain CVODE restarted per interval)
//   BM_ZohIntegrator/<substeps>        RK4 under held torques, doubles (core/zoh_integrator.h)
//   BM_OutputTrajectory/<jacobian>     outputs (0) or outputs + Jet sensitivities (1), the
//                                      residual and Jacobian passes of the output-error fit
//   BM_CramerRaoBound                  F = Σ S_kᵀ S_k / σ² and its inverse
//   BM_SimulateScaling/<N>             CVODE truth for N samples, complexity fit O(N)
//   BM_OutputTrajectoryScaling/<N>     Jacobian pass for N samples, complexity fit O(N)
//   BM_HardwareRecord/<rate_hz>/<loop> a Quanser-like record (solvers/hardware_record.h),
//                                      60 s at 50 or 20 Hz, closed loop (1) or multisine (0):
//                                      one CVODE call per row interval
//
// items_per_second = samples per second. Smoke mode (bench/support.h) keeps one
// excitation, one Taylor order and N ∈ {1e3, 1e4}.

#include <cstdint>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "bench/support.h"
#include "core/excitation.h"
#include "core/parameters.h"
#include "core/zoh_integrator.h"
#include "solvers/cramer_rao_bound.h"
#include "solvers/hardware_record.h"
#include "solvers/output_sensitivities.h"
#include "solvers/simulator.h"

namespace hosmid::bench {
namespace {

// 10 s at 3 kHz.
const std::vector<double>& ReferenceGrid() {
  static const std::vector<double> t = UniformTimeGrid(kDurationS, kRateHz);
  return t;
}

void BM_Simulate(benchmark::State& state, const std::string& excitation) {
  const Parameters p = Parameters::Paper();
  const TorqueProfile u = MakeExcitation(excitation, ReferenceGrid(), p);
  SimulationResult result;
  for (auto _ : state) {
    result = Simulate(p, u, SimulationOptions());
    benchmark::DoNotOptimize(result.states.data());
  }
  const double samples = static_cast<double>(u.size());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(u.size()));
  state.counters["samples"] = samples;
  state.counters["steps_per_sample"] = static_cast<double>(result.cvode_steps) / (samples - 1);
  state.counters["rhs_per_sample"] = static_cast<double>(result.rhs_evaluations) / (samples - 1);
}

void BM_SimulateTaylorOrder(benchmark::State& state) {
  const Parameters p = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(ReferenceGrid());
  SimulationOptions options;
  options.taylor_order = static_cast<int>(state.range(0));
  SimulationResult result;
  for (auto _ : state) {
    result = Simulate(p, u, options);
    benchmark::DoNotOptimize(result.states.data());
  }
  const double samples = static_cast<double>(u.size());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(u.size()));
  state.counters["steps_per_sample"] = static_cast<double>(result.cvode_steps) / (samples - 1);
  state.counters["rhs_per_sample"] = static_cast<double>(result.rhs_evaluations) / (samples - 1);
}

void BM_ZohIntegrator(benchmark::State& state) {
  const Parameters p = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(ReferenceGrid());
  const int substeps = static_cast<int>(state.range(0));
  for (auto _ : state) {
    std::vector<State4d> states = IntegrateHeldTorques(p, u, State4d::Zero(), substeps);
    benchmark::DoNotOptimize(states.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(u.size()));
}

void BM_OutputTrajectory(benchmark::State& state) {
  const SimulationResult& sim = ReferenceSimulation(kDurationS);
  const std::vector<Eigen::Vector2d> torque = TorqueSamples(sim.recording);
  const bool with_jacobian = state.range(0) != 0;
  const SensitivityLayout layout;  // 7 parameters + x(t_0): the fit's 11 columns
  const ModelParameters<double> model = ToModel(Parameters::Paper());
  for (auto _ : state) {
    OutputTrajectory trajectory = ComputeOutputTrajectory(
        model, State4d::Zero(), sim.recording.t, torque, /*substeps=*/3, layout, with_jacobian);
    benchmark::DoNotOptimize(trajectory.outputs.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(torque.size()));
  state.counters["columns"] = with_jacobian ? layout.size() : 0;
}

void BM_CramerRaoBound(benchmark::State& state) {
  const Parameters p = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(ReferenceGrid());
  const double sigma_rad = 1e-6;
  CramerRaoBoundResult bound;
  for (auto _ : state) {
    bound = CramerRaoBound(p, u, State4d::Zero(), sigma_rad);
    benchmark::DoNotOptimize(bound.covariance.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(u.size()));
  // Relative 1σ bounds per unit of σ (docs/conventions.md §4 reference: h 0.9, Jy 380, … per rad).
  for (int i = 0; i < 7; ++i) {
    state.counters["crlb_rel_per_sigma_" + std::string(kParameterNames[i])] =
        bound.relative_standard_deviations[i] / sigma_rad;
  }
}

void BM_SimulateScaling(benchmark::State& state) {
  const Parameters p = Parameters::Paper();
  const TorqueProfile u =
      MultisineExcitation(UniformTimeGrid(DurationForSamples(state.range(0)), kRateHz));
  for (auto _ : state) {
    SimulationResult result = Simulate(p, u, SimulationOptions());
    benchmark::DoNotOptimize(result.states.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(u.size()));
  state.SetComplexityN(static_cast<std::int64_t>(u.size()));
}

void BM_OutputTrajectoryScaling(benchmark::State& state) {
  const std::vector<double> t = UniformTimeGrid(DurationForSamples(state.range(0)), kRateHz);
  const TorqueProfile u = MultisineExcitation(t);
  std::vector<Eigen::Vector2d> torque(u.size());
  for (std::size_t k = 0; k < u.size(); ++k) torque[k] = {u.tau1[k], u.tau2[k]};
  const ModelParameters<double> model = ToModel(Parameters::Paper());
  for (auto _ : state) {
    OutputTrajectory trajectory = ComputeOutputTrajectory(model, State4d::Zero(), t, torque, 3,
                                                          SensitivityLayout(), true);
    benchmark::DoNotOptimize(trajectory.jacobian.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(t.size()));
  state.SetComplexityN(static_cast<std::int64_t>(t.size()));
}

void BM_HardwareRecord(benchmark::State& state) {
  HardwareRecordOptions options;
  options.sampling.rate_hz = static_cast<double>(state.range(0));
  options.excitation =
      state.range(1) != 0 ? HardwareExcitation::kStepTracking : HardwareExcitation::kMultisine;
  HardwareRecord record;
  for (auto _ : state) {
    record = Generate(options);
    benchmark::DoNotOptimize(record.states.data());
  }
  const auto rows = static_cast<std::int64_t>(record.recording.size());
  state.SetItemsProcessed(state.iterations() * rows);
  state.counters["rows"] = static_cast<double>(rows);
  state.counters["steps_per_row"] = static_cast<double>(record.cvode_steps) / static_cast<double>(rows - 1);
}

void RegisterAll(const BenchConfig& config) {
  const std::vector<std::string> excitations =
      config.smoke ? std::vector<std::string>{"multisine"} : KnownExcitationNames();
  for (const std::string& name : excitations) {
    benchmark::RegisterBenchmark(("BM_Simulate/" + name).c_str(), BM_Simulate, name)
        ->Unit(benchmark::kMillisecond);
  }
  auto* taylor = benchmark::RegisterBenchmark("BM_SimulateTaylorOrder", BM_SimulateTaylorOrder)
                     ->Unit(benchmark::kMillisecond);
  if (config.smoke) {
    taylor->Arg(8);
  } else {
    taylor->Arg(0)->Arg(4)->Arg(8)->Arg(12);
  }
  benchmark::RegisterBenchmark("BM_ZohIntegrator", BM_ZohIntegrator)
      ->Arg(2)
      ->Arg(3)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_OutputTrajectory", BM_OutputTrajectory)
      ->ArgName("jacobian")
      ->Arg(0)
      ->Arg(1)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_CramerRaoBound", BM_CramerRaoBound)
      ->Unit(benchmark::kMillisecond);

  const std::int64_t largest = config.smoke ? 10'000 : 1'000'000;
  benchmark::RegisterBenchmark("BM_SimulateScaling", BM_SimulateScaling)
      ->RangeMultiplier(10)
      ->Range(1'000, largest)
      ->Complexity(benchmark::oN)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_OutputTrajectoryScaling", BM_OutputTrajectoryScaling)
      ->RangeMultiplier(10)
      ->Range(1'000, largest)
      ->Complexity(benchmark::oN)
      ->Unit(benchmark::kMillisecond);
  auto* hardware = benchmark::RegisterBenchmark("BM_HardwareRecord", BM_HardwareRecord)
                       ->ArgNames({"rate_hz", "loop"})
                       ->Unit(benchmark::kMillisecond);
  if (config.smoke) {
    hardware->Args({20, 1});
  } else {
    hardware->Args({50, 1})->Args({20, 1})->Args({50, 0});
  }
}

}  // namespace
}  // namespace hosmid::bench

int main(int argc, char** argv) {
  return hosmid::bench::BenchmarkMain(argc, argv, hosmid::bench::RegisterAll);
}
