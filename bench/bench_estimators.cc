// Speed of the estimators on the docs/conventions.md §4 reference problem (paper gyroscope, multisine,
// 10 s at 3 kHz = 30 001 samples, noise 1σ = 1e-6 rad, seed 1), the output-error fit
// alone, the whole identify pipeline, their scaling and peak memory.
//
//   BM_Estimator/<name>                 MakeEstimator(name)->Estimate on the reference
//                                       dataset (levant order 5 Taylor, automatic L,
//                                       2.5 s skipped), one per registered name;
//                                       output-error refines the separated estimate
//                                       (computed outside the timing), as identify does
//   BM_Estimator/output-error/no-start  output-error alone: its global search first
//   BM_OutputErrorFit/start:<s>/uncertainty:<0|1>
//                                       FitOutputError (solvers/output_error_fit.h)
//                                       alone, from the separated estimate (0), from
//                                       every parameter 20 % off (1), or from the
//                                       separated estimate identify computes (2); 1 = with
//                                       ceres::Covariance and the CRLB. Target ≤ 0.5 s.
//   BM_IdentifyPipeline                 what `hosmid identify` runs by default (without
//                                       the CSV): DifferentiateRecording with
//                                       DefaultIdentifyDifferentiatorOptions() (levant
//                                       order 4, forward–backward), then the default
//                                       estimator, which runs its own start. Target ≤ 1 s.
//   BM_IdentifyPipelineScaling/<N>      the same pipeline on N = 10k, 30k, 100k, 300k
//                                       samples of the reference gyroscope at 3 kHz
//                                       (1e-6 rad): ns_per_sample should stay within
//                                       ±25 % from 30k to 300k (cost linear in samples)
//   BM_EstimatorScaling/<name>/<N>      N = 1e3 … 1e6 samples (excited throughout, true
//                                       derivatives, so only the estimator is timed),
//                                       complexity fit O(N)
//   BM_IdentifyPeakMemory               peak resident set of a fresh process that
//                                       simulates the 30 001-sample record and runs the
//                                       pipeline on it (this binary re-run, wait4
//                                       ru_maxrss), and of one that only simulates it;
//                                       fit_rss_MB, fit_uncertainty_rss_MB: FitOutputError
//                                       alone without/with uncertainty, above that
//   BM_IdentifyCliPeakMemory/<N>        peak resident set of `build/bin/hosmid identify`
//                                       on the reference record of N samples (30 001:
//                                       the record above; 180 001: 60 s) as a CSV (wait4
//                                       ru_maxrss), and kB_per_sample. Targets ≤ 50 MB at
//                                       30 001, ≤ 0.5 kB per sample at 180 001.
//
// Counters: err_h … err_k4, err_max (relative errors against the truth), converged,
// usable, iterations, samples_used; peak_rss_MB (whole child process: binary, shared
// libraries, data), record_only_rss_MB, pipeline_rss_MB (the difference). items_per_second = samples per second.
// Smoke mode (bench/support.h): N ∈ {1e3, 1e4}, one BM_OutputErrorFit variant, no
// output-error/no-start and no memory breakdown of the fit; everything else once.

#include <cstdint>
#include <filesystem>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "bench/datasets.h"
#include "bench/support.h"
#include "core/differentiate_recording.h"
#include "core/excitation.h"
#include "core/model_structure.h"
#include "core/noise.h"
#include "core/outlier_screening.h"
#include "core/parameters.h"
#include "core/recording.h"
#include "estimators/differentiator_request.h"
#include "estimators/estimator_options.h"
#include "estimators/output_error.h"
#include "estimators/output_error_details.h"
#include "estimators/registry.h"
#include "solvers/output_error_fit.h"
#include "solvers/simulator.h"

namespace hosmid::bench {
namespace {

// docs/conventions.md §4 reference noise level, rad (the paper's Table 2).
constexpr double kReferenceSigmaRad = 1e-6;

const DifferentiatedDataset& Dataset() {
  const LevantOptions defaults;
  return ReferenceDataset(kReferenceSigmaRad, defaults.order, defaults.hosm.discretization);
}

void BM_Estimator(benchmark::State& state, const std::string& name, bool with_start) {
  const DifferentiatedDataset& data = Dataset();
  const std::unique_ptr<Estimator> estimator = MakeEstimator(name);
  std::optional<Estimate> start;
  if (with_start) start = StartEstimate(data);
  Summary summary;
  for (auto _ : state) {
    summary = estimator->Estimate(data, start ? &*start : nullptr);
    KeepAlive(summary);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(data.size()));
  SetSummaryCounters(state, summary);
  SetRelativeErrorCounters(state, summary.estimate.parameters, Parameters::Paper());
  state.SetLabel(std::string(ToString(summary.status)));
}

OutputErrorData OutputErrorDataFrom(const Recording& recording) {
  OutputErrorData data;
  data.t = recording.t;
  data.torque = TorqueSamples(recording);
  data.theta_measured = recording.theta;
  data.psi_measured = recording.psi;
  return data;
}

// Every parameter 20 % off the truth, alternately high and low: a poor start.
Parameters PerturbedStart() {
  ParameterVector v = ToVector(Parameters::Paper());
  for (int i = 0; i < 7; ++i) v[i] *= (i % 2 == 0) ? 1.2 : 0.8;
  return FromVector(v);
}

// start_kind 0: the separated estimate on the reference dataset (levant order 5 causal:
// Jz 55 % off); 1: PerturbedStart(); 2: the separated estimate on the dataset `hosmid
// identify` builds (DefaultIdentifyDifferentiatorOptions: the fit identify runs).
void BM_OutputErrorFit(benchmark::State& state) {
  const SimulationResult& sim = ReferenceSimulation(kDurationS, kReferenceSigmaRad);
  const OutputErrorData data = OutputErrorDataFrom(sim.recording);
  OutputErrorFitOptions options;
  options.compute_uncertainty = state.range(1) != 0;
  Parameters start = PerturbedStart();
  State4d start_state = State4d::Zero();
  if (state.range(0) == 0 || state.range(0) == 2) {
    const std::optional<Estimate> estimate =
        state.range(0) == 0
            ? StartEstimate(Dataset())
            : StartEstimate(DifferentiateRecording(sim.recording, DefaultIdentifyDifferentiatorOptions()));
    if (!estimate) {
      state.SkipWithError("no usable separated estimate to start from");
      return;
    }
    start = estimate->parameters;
  }
  OutputErrorFitResult result;
  for (auto _ : state) {
    result = FitOutputError(data, start, start_state, options);
    KeepAlive(result);
  }
  if (!result.status.usable()) state.SkipWithError(("fit not usable: " + result.status.message).c_str());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(data.size()));
  state.counters["iterations"] = result.iterations;
  state.counters["jacobian_evaluations"] = result.jacobian_evaluations;
  state.counters["jacobian_share"] = result.jacobian_time_s / result.solver_time_s;
  state.counters["covariance_s"] = result.covariance_time_s;
  SetRelativeErrorCounters(state, result.parameters, Parameters::Paper());
}

// The pipeline of `hosmid identify` with its defaults: differentiate, then the default
// estimator (refining the separated estimate when it is output-error).
// What `hosmid identify` does with its defaults: DefaultIdentifyDifferentiatorOptions,
// then the default estimator (output-error runs its own start estimator).
Summary RunPipeline(const Recording& recording) {
  const DifferentiatedDataset data =
      DifferentiateRecording(recording, DefaultIdentifyDifferentiatorOptions());
  return MakeEstimator(DefaultEstimatorName())->Estimate(data);
}

void BM_IdentifyPipeline(benchmark::State& state) {
  const Recording& recording = ReferenceSimulation(kDurationS, kReferenceSigmaRad).recording;
  Summary summary;
  for (auto _ : state) {
    summary = RunPipeline(recording);
    KeepAlive(summary);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(recording.size()));
  SetSummaryCounters(state, summary);
  SetRelativeErrorCounters(state, summary.estimate.parameters, Parameters::Paper());
  state.SetLabel(summary.estimator);
}

// The pipeline on `samples` samples (the reference record of that length, from rest).
void BM_IdentifyPipelineScaling(benchmark::State& state) {
  const auto samples = state.range(0);
  const Recording& recording = ReferenceSimulation(DurationForSamples(samples), kReferenceSigmaRad).recording;
  Summary summary;
  for (auto _ : state) {
    summary = RunPipeline(recording);
    KeepAlive(summary);
  }
  if (!summary.IsUsable()) state.SkipWithError(("not usable: " + summary.message).c_str());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(recording.size()));
  state.counters["samples"] = static_cast<double>(recording.size());
  state.counters["ns_per_sample"] =
      benchmark::Counter(static_cast<double>(recording.size()) * 1e-9,
                         benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  SetRelativeErrorCounters(state, summary.estimate.parameters, Parameters::Paper());
}

// The records of BM_ModelSelection (`duration_s` long):
//   nominal       the paper's gyroscope, multisine, 3 kHz, 1e-6 rad;
//   friction-lag  the same with Coulomb friction 1e-4 N·m on both gimbals and a 0.5 ms lag;
//   disturbed     nominal with a white torque disturbance of 2 % of each command's RMS
//                 (`hosmid simulate --disturbance 0.02`; the predictor's record);
//   bench-top     h 0.3, Jy 1.2e-3, Jz 1.6e-3 with torque biases 4e-4 / −3e-4 N·m, Coulomb
//                 friction 3e-4 / 2e-4 N·m and a 1 ms lag, 16-bit encoders, 15 glitches per
//                 channel, 2 kHz (tests/estimators/real_records_test.cc).
struct SelectionRecord {
  Parameters truth;
  Recording recording;
};

SelectionRecord MakeSelectionRecord(const std::string& record, double duration_s) {
  SelectionRecord r;
  r.truth = Parameters::Paper();
  SimulationOptions so;
  so.noise_sigma_rad = kReferenceSigmaRad;
  so.seed = 10;
  double rate_hz = 3000.0;
  if (record == "friction-lag") {
    r.truth.coulomb1 = 1e-4;
    r.truth.coulomb2 = 1e-4;
    r.truth.actuator_lag = 5e-4;
  } else if (record == "bench-top") {
    r.truth.h = 0.3;
    r.truth.Jy = 1.2e-3;
    r.truth.Jz = 1.6e-3;
    r.truth.k1 = 6e-3;
    r.truth.k2 = 2e-3;
    r.truth.k3 = 5e-3;
    r.truth.k4 = 2.5e-3;
    r.truth.tau1_bias = 4e-4;
    r.truth.tau2_bias = -3e-4;
    r.truth.coulomb1 = 3e-4;
    r.truth.coulomb2 = 2e-4;
    r.truth.actuator_lag = 1e-3;
    so.noise_sigma_rad = 0.0;
    so.quantization_step_rad = 2.0 * std::numbers::pi / 65536.0;
    so.seed = 7;
    rate_hz = 2000.0;
  }
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(duration_s, rate_hz));
  const TorqueProfile applied = record == "disturbed" ? WithWhiteTorqueDisturbance(u, 0.02, so.seed + 2) : u;
  r.recording = Simulate(r.truth, applied, so).recording;
  r.recording.tau1 = u.tau1;
  r.recording.tau2 = u.tau2;
  if (record == "bench-top") {
    std::mt19937_64 generator(8);
    AddGlitches(15, 2e-4, &generator, &r.recording.theta);
    AddGlitches(15, 2e-4, &generator, &r.recording.psi);
  }
  return r;
}

// `hosmid identify`'s pipeline (glitch screen, offline differentiation, output-error) on
// one of the records above under output_error.model = `model`. Targets (docs/output_error.md,
// "Model structure"): auto on a nominal record ≤ 1.5× nominal; auto on the friction+lag
// record ≤ 10 s at 10 s, 3 kHz; bench-top ≤ 4 s at 12 s; disturbed ≤ 3 s at 10 s.
void BM_ModelSelection(benchmark::State& state, const std::string& record, const std::string& model,
                       double duration_s) {
  const SelectionRecord r = MakeSelectionRecord(record, duration_s);
  EstimatorOptions options;
  options.output_error.model = model;
  Summary summary;
  for (auto _ : state) {
    const DifferentiatedDataset data = DifferentiateScreened(r.recording, DefaultIdentifyDifferentiatorOptions());
    summary = MakeEstimator(std::string(OutputErrorEstimator::kName), options)->Estimate(data);
    KeepAlive(summary);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(r.recording.size()));
  SetSummaryCounters(state, summary);
  SetRelativeErrorCounters(state, summary.estimate.parameters, r.truth);
  const OutputErrorDetails* details = summary.Details<OutputErrorDetails>();
  state.counters["candidates"] = static_cast<double>(details != nullptr ? details->model_candidates.size() : 0);
  state.counters["extensions"] = static_cast<double>(summary.model_extensions.size());
  std::string label = summary.model_extensions.empty() ? std::string("nominal")
                                                       : StructureOf(summary.estimate.parameters).ToString();
  if (details != nullptr && details->noise_model != "output") label += " (" + details->noise_model + " noise)";
  state.SetLabel(label + ", " + std::string(ToString(summary.status)));
}

void BM_EstimatorScaling(benchmark::State& state, const std::string& name) {
  const SimulationResult& sim = ReferenceSlice(state.range(0), kReferenceSigmaRad);
  const DifferentiatedDataset data =
      DatasetFromStates(sim.recording, sim.states, sim.accelerations);
  const std::unique_ptr<Estimator> estimator = MakeEstimator(name);
  Summary summary;
  for (auto _ : state) {
    summary = estimator->Estimate(data);
    KeepAlive(summary);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(data.size()));
  state.SetComplexityN(static_cast<std::int64_t>(data.size()));
  state.counters["usable"] = summary.IsUsable() ? 1.0 : 0.0;
}

// Child tasks (a fresh process each, see RunSelfMeasuringPeak): "record" simulates the
// reference record only; "identify" simulates it and runs the pipeline on it; "fit" and
// "fit-uncertainty" run FitOutputError alone on it (from every parameter 20 % off)
// without and with the standard errors and CRLB. Exit 0 if the result is usable.
int RunChildTask(std::string_view task) {
  const Recording& recording = ReferenceSimulation(kDurationS, kReferenceSigmaRad).recording;
  if (task == "record") return recording.size() > 0 ? 0 : 1;
  if (task == "identify") return RunPipeline(recording).IsUsable() ? 0 : 2;
  if (task == "fit" || task == "fit-uncertainty") {
    OutputErrorFitOptions options;
    options.compute_uncertainty = task == "fit-uncertainty";
    const OutputErrorFitResult result = FitOutputError(
        OutputErrorDataFrom(recording), PerturbedStart(), State4d::Zero(), options);
    return result.status.usable() ? 0 : 2;
  }
  return 3;
}

void BM_IdentifyPeakMemory(benchmark::State& state, bool with_fit_breakdown) {
  std::vector<std::string> tasks = {"identify", "record"};
  if (with_fit_breakdown) tasks.insert(tasks.end(), {"fit", "fit-uncertainty"});
  std::vector<double> peaks(tasks.size(), -1.0);
  int status = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < tasks.size() && status == 0; ++i) {
      status = RunSelfMeasuringPeak(tasks[i], &peaks[i]);
    }
  }
  if (status != 0) {
    state.SkipWithError(("child process failed with status " + std::to_string(status)).c_str());
    return;
  }
  state.counters["samples"] = static_cast<double>(
      ReferenceSimulation(kDurationS, kReferenceSigmaRad).recording.size());
  state.counters["peak_rss_MB"] = peaks[0] / 1e6;
  state.counters["record_only_rss_MB"] = peaks[1] / 1e6;
  state.counters["pipeline_rss_MB"] = (peaks[0] - peaks[1]) / 1e6;
  if (with_fit_breakdown) {
    state.counters["fit_rss_MB"] = (peaks[2] - peaks[1]) / 1e6;
    state.counters["fit_uncertainty_rss_MB"] = (peaks[3] - peaks[1]) / 1e6;
  }
}

void BM_IdentifyCliPeakMemory(benchmark::State& state) {
  const std::filesystem::path hosmid = BinaryFolder() / "hosmid";
  if (!std::filesystem::exists(hosmid)) {
    state.SkipWithError(("no " + hosmid.string() + " (build the hosmid target)").c_str());
    return;
  }
  const Recording& recording =
      ReferenceSimulation(DurationForSamples(state.range(0)), kReferenceSigmaRad).recording;
  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() / ("hosmid_bench_" + std::to_string(getpid()));
  std::filesystem::create_directories(folder);
  const std::filesystem::path input = folder / "record.csv";
  const std::filesystem::path output = folder / "result.json";
  WriteRecordingCsv(input, recording);
  double peak = -1.0;
  int status = 0;
  for (auto _ : state) {
    status = RunChildMeasuringPeak(
        {hosmid.string(), "identify", "--input", input.string(), "--output", output.string()},
        &peak);
  }
  std::filesystem::remove_all(folder);
  if (status != 0) {
    state.SkipWithError(("hosmid identify exited with " + std::to_string(status)).c_str());
    return;
  }
  state.counters["samples"] = static_cast<double>(recording.size());
  state.counters["peak_rss_MB"] = peak / 1e6;
  state.counters["kB_per_sample"] = peak / 1e3 / static_cast<double>(recording.size());
}

void RegisterAll(const BenchConfig& config) {
  for (const std::string& name : KnownEstimatorNames()) {
    benchmark::RegisterBenchmark(("BM_Estimator/" + name).c_str(), BM_Estimator, name,
                                 EstimatorTraitsOf(name).refines_start)
        ->Unit(benchmark::kMillisecond);
    if (EstimatorTraitsOf(name).refines_start && !config.smoke) {
      benchmark::RegisterBenchmark(("BM_Estimator/" + name + "/no-start").c_str(), BM_Estimator,
                                   name, false)
          ->Unit(benchmark::kMillisecond);
    }
  }
  auto* fit = benchmark::RegisterBenchmark("BM_OutputErrorFit", BM_OutputErrorFit)
                  ->ArgNames({"start", "uncertainty"})
                  ->Args({0, 1})
                  ->Unit(benchmark::kMillisecond);
  if (!config.smoke) fit->Args({0, 0})->Args({1, 0})->Args({2, 1});
  benchmark::RegisterBenchmark("BM_IdentifyPipeline", BM_IdentifyPipeline)
      ->Unit(benchmark::kMillisecond);
  auto* scaling = benchmark::RegisterBenchmark("BM_IdentifyPipelineScaling", BM_IdentifyPipelineScaling)
                      ->UseRealTime()
                      ->Unit(benchmark::kMillisecond);
  if (config.smoke) {
    scaling->Arg(10'000)->Iterations(1);
  } else {
    scaling->Arg(10'000)->Arg(30'000)->Arg(100'000)->Arg(300'000)->Repetitions(3)->ReportAggregatesOnly(true);
  }

  // The smoke run keeps the records short.
  for (const auto& [record, duration_s] : {std::pair{"nominal", kDurationS}, std::pair{"friction-lag", kDurationS},
                                           std::pair{"disturbed", kDurationS}, std::pair{"bench-top", 12.0}}) {
    for (const std::string model : {"nominal", "auto"}) {
      const bool reference = std::string(record) == "nominal";
      if (!reference && model == "nominal") continue;
      benchmark::RegisterBenchmark(("BM_ModelSelection/" + std::string(record) + "/" + model).c_str(),
                                   BM_ModelSelection, std::string(record), model, config.smoke ? 2.0 : duration_s)
          ->Iterations(reference && !config.smoke ? 3 : 1)
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
    }
  }

  const std::int64_t largest = config.smoke ? 10'000 : 1'000'000;
  for (const std::string name : {"separated", "eq11"}) {
    if (!IsRegistered(name)) continue;
    benchmark::RegisterBenchmark(("BM_EstimatorScaling/" + name).c_str(), BM_EstimatorScaling,
                                 name)
        ->RangeMultiplier(10)
        ->Range(1'000, largest)
        ->Complexity(benchmark::oN)
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark("BM_IdentifyPeakMemory", BM_IdentifyPeakMemory, !config.smoke)
      ->Iterations(1)
      ->UseRealTime()
      ->Unit(benchmark::kMillisecond);
  auto* cli = benchmark::RegisterBenchmark("BM_IdentifyCliPeakMemory", BM_IdentifyCliPeakMemory)
                  ->Arg(30'001)
                  ->Iterations(1)
                  ->UseRealTime()
                  ->Unit(benchmark::kMillisecond);
  if (!config.smoke) cli->Arg(180'001);
}

}  // namespace
}  // namespace hosmid::bench

int main(int argc, char** argv) {
  return hosmid::bench::BenchmarkMain(argc, argv, hosmid::bench::RegisterAll,
                                      hosmid::bench::RunChildTask);
}
