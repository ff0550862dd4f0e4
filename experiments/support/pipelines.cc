#include "experiments/support/pipelines.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>

#include <fmt/format.h>

#include "core/differentiate_recording.h"
#include "core/dynamics.h"
#include "core/noise.h"
#include "estimators/registry.h"
#include "experiments/support/trials.h"

namespace hosmid::experiments {

ParameterVector PaperTable1RelativeErrors() {
  ParameterVector v;
  v << 0.00023, 0.0, 0.00013, 0.125, 0.032, 0.200, 0.355;
  return v;
}

ParameterVector PaperTable2RelativeErrors() {
  ParameterVector v;
  v << 0.00025, 0.371, 0.778, 0.275, 0.129, 9.50, 0.581;
  return v;
}

ParameterVector RelativeErrors(const Parameters& estimate, const Parameters& truth) {
  const ParameterVector e = ToVector(estimate);
  const ParameterVector t = ToVector(truth);
  ParameterVector r;
  for (int i = 0; i < 7; ++i) {
    r[i] = std::isfinite(e[i]) ? std::abs(e[i] - t[i]) / std::abs(t[i]) : std::nan("");
  }
  return r;
}

SimulationResult SimulateTruth(const Parameters& p, const TorqueProfile& u) {
  return Simulate(p, u, SimulationOptions{});
}

SmoothDerivatives SmoothDerivativeTruth(const SimulationResult& truth, const Parameters& p) {
  const Recording& r = truth.recording;
  const ModelParameters<double> m = ToModel(p);
  const double tau = r.sample_time_s();
  const std::size_t n = r.size();
  SmoothDerivatives s;
  s.theta_d.reserve(n);
  s.psi_d.reserve(n);
  s.theta_dd.reserve(n);
  s.psi_dd.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    const State4d& x = truth.states[k];
    const Eigen::Vector2d right = truth.accelerations[k];
    const Eigen::Vector2d left = k == 0 ? right : Accelerations(x, r.tau1[k - 1], r.tau2[k - 1], m);
    // The jerk jumps by the directional derivative of the accelerations along the jump of
    // ẋ = [θ̇, θ̈, ψ̇, ψ̈] (only θ̈, ψ̈ jump); the accelerations are affine in θ̇, ψ̇ up to the
    // small quadratic terms, so a central difference with unit step is exact enough.
    const State4d jump(0.0, right[0] - left[0], 0.0, right[1] - left[1]);
    const Eigen::Vector2d jerk_jump =
        0.5 * (Accelerations<double>(x + jump, r.tau1[k], r.tau2[k], m) -
               Accelerations<double>(x - jump, r.tau1[k], r.tau2[k], m));
    s.theta_d.push_back(x[1] + tau / 12.0 * (right[0] - left[0]));
    s.psi_d.push_back(x[3] + tau / 12.0 * (right[1] - left[1]));
    s.theta_dd.push_back(0.5 * (left[0] + right[0]) + tau / 12.0 * jerk_jump[0]);
    s.psi_dd.push_back(0.5 * (left[1] + right[1]) + tau / 12.0 * jerk_jump[1]);
  }
  return s;
}

Recording AddNoise(const Recording& clean, double sigma_rad, std::uint64_t seed) {
  Recording noisy = clean;
  std::mt19937_64 generator(seed);
  AddGaussianNoise(sigma_rad, &generator, &noisy.theta);
  AddGaussianNoise(sigma_rad, &generator, &noisy.psi);
  return noisy;
}

DifferentiatorOptions PaperDifferentiator() {
  DifferentiatorOptions d;
  d.kind = DifferentiatorKind::kLevant;
  d.order = FixedOrder{5};
  d.hosm.discretization = Discretization::kEuler;
  d.mode = DifferentiationMode::kCausal;
  d.skip_s = kSkipSeconds;
  return d;
}

DifferentiatorOptions TaylorDifferentiator(DifferentiationMode mode) {
  DifferentiatorOptions d = PaperDifferentiator();
  d.hosm.discretization = Discretization::kTaylor;
  d.mode = mode;
  return d;
}

Pipeline PaperPipeline() {
  Pipeline p;
  p.key = "paper";
  p.label = "paper: Euler HOSM, Eq. 28, Eq. 31, Eq. 11";
  p.differentiator = PaperDifferentiator();
  p.estimator = "eq11";
  p.options.eq11.large_parameters = LargeParameterSource::kPaper;
  p.torque_alignment = TorqueAlignment::kHeld;  // x̂(t_k) with u(t_k), as Eq. 11 reads
  return p;
}

Pipeline PaperTaylorPipeline() {
  Pipeline p = PaperPipeline();
  p.key = "paper-taylor";
  p.label = "paper's estimator on Taylor HOSM";
  p.differentiator = TaylorDifferentiator();
  p.torque_alignment = TorqueAlignment::kMidpoint;
  return p;
}

void SetTorqueAlignment(TorqueAlignment alignment, EstimatorOptions* options) {
  options->eq9.torque_alignment = alignment;
  options->eq11.torque_alignment = alignment;
  options->separated.torque_alignment = alignment;
  options->joint.torque_alignment = alignment;
}

namespace {
Pipeline RegistryPipeline(std::string name, std::string label) {
  Pipeline p;
  p.key = name;
  p.label = std::move(label);
  p.differentiator = TaylorDifferentiator();
  p.estimator = std::move(name);
  p.torque_alignment = TorqueAlignment::kMidpoint;
  return p;
}
}  // namespace

Pipeline Eq9Pipeline() { return RegistryPipeline("eq9", "eq9 (Taylor HOSM, joint h/Jy/Jz)"); }
Pipeline Eq11Pipeline() { return RegistryPipeline("eq11", "eq11 (Taylor HOSM, joint h/Jy/Jz)"); }
Pipeline SeparatedPipeline() {
  return RegistryPipeline("separated", "separated, exact regressors (Taylor HOSM)");
}
Pipeline JointPipeline() { return RegistryPipeline("joint", "joint exact-model regression (Taylor HOSM)"); }

Pipeline OutputErrorPipeline(const std::string& start_from) {
  Pipeline p = RegistryPipeline(std::string(OutputErrorEstimator::kName), "output-error fit from " + start_from);
  p.start_from = start_from;  // the fit itself always simulates the held torques
  return p;
}

bool RefinesStart(const std::string& estimator) { return EstimatorTraitsOf(estimator).refines_start; }

OutputErrorEstimator::Options ExperimentOutputErrorOptions(bool compute_uncertainty) {
  OutputErrorEstimator::Options o;
  o.fit.compute_uncertainty = compute_uncertainty;
  // RK4 substeps fixed at 3: within 1e-9 rad of the CVODE truth for the paper's gyroscope
  // at 3 kHz (docs/output_error.md). The automatic choice follows the START's nutation
  // frequency, and a noisy equation-error start with a small Jz (h/√(Jy Jz) several times
  // the truth's) made it pick 19 substeps and the fit 6× slower.
  o.fit.substeps = 3;
  // The paper's records follow the nominal model: the experiments compare estimators on
  // it, without the automatic model selection (docs/model.md, "Model extensions").
  o.model = "nominal";
  return o;
}

namespace {

// The pipeline's estimator, made by the registry from its options with the pipeline's
// torque alignment; the output-error fit gets the experiment's options and no start
// estimator of its own: its start is the earlier pipeline's estimate (start_from), made
// on the same record with that pipeline's torque pairing.
std::unique_ptr<Estimator> MakePipelineEstimator(const Pipeline& pipeline,
                                                 const OutputErrorEstimator::Options& output_error) {
  EstimatorOptions options = pipeline.options;
  SetTorqueAlignment(pipeline.torque_alignment, &options);
  if (RefinesStart(pipeline.estimator)) {
    options.output_error = output_error;
    options.output_error.start_estimator = "";
  }
  return MakeEstimator(pipeline.estimator, options);
}

}  // namespace

DifferentiatedDataset Differentiate(const Pipeline& pipeline, const Recording& recording) {
  return DifferentiateRecording(recording, pipeline.differentiator);
}

std::vector<PipelineRun> RunPipelines(const std::vector<Pipeline>& pipelines,
                                      const Recording& recording, const Parameters& truth,
                                      const OutputErrorEstimator::Options& output_error) {
  struct Cached {
    DifferentiatorOptions options;
    DifferentiatedDataset data;
  };
  std::vector<Cached> cache;
  std::vector<PipelineRun> runs;
  runs.reserve(pipelines.size());
  for (const Pipeline& pipeline : pipelines) {
    const auto begin = std::chrono::steady_clock::now();
    const DifferentiatedDataset* data = nullptr;
    for (const Cached& c : cache) {
      if (c.options == pipeline.differentiator) data = &c.data;
    }
    if (data == nullptr) {
      cache.push_back({pipeline.differentiator, Differentiate(pipeline, recording)});
      data = &cache.back().data;
    }
    const hosmid::Estimate* start = nullptr;
    if (!pipeline.start_from.empty()) {
      for (const PipelineRun& r : runs) {
        if (r.key == pipeline.start_from && r.usable) start = &r.summary.estimate;
      }
    }
    const std::unique_ptr<Estimator> estimator = MakePipelineEstimator(pipeline, output_error);
    PipelineRun run;
    run.key = pipeline.key;
    run.summary = estimator->Estimate(*data, start);
    run.usable = run.summary.IsUsable();
    // A usable-but-poor estimate is still scored: the paper's pipeline reports whatever
    // its numbers are. Non-finite values stay NaN.
    if (run.summary.status == StatusCode::kSuccess ||
        run.summary.status == StatusCode::kNotConverged) {
      run.relative_error = RelativeErrors(run.summary.estimate.parameters, truth);
    }
    run.wall_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    runs.push_back(std::move(run));
  }
  return runs;
}

double Median(std::vector<double> values) {
  std::erase_if(values, [](double v) { return !std::isfinite(v); });
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

double RootMeanSquare(const std::vector<double>& values) {
  double sum = 0.0;
  std::size_t n = 0;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    sum += v * v;
    ++n;
  }
  return n == 0 ? std::nan("") : std::sqrt(sum / static_cast<double>(n));
}

nlohmann::json PipelineRunsToJson(const std::vector<PipelineRun>& runs) {
  nlohmann::json json = nlohmann::json::array();
  for (const PipelineRun& r : runs) {
    json.push_back({{"key", r.key},
                    {"estimator", r.summary.estimator},
                    {"status", static_cast<int>(r.summary.status)},
                    {"message", r.summary.message},
                    {"parameters", ParametersTrialJson(r.summary.estimate.parameters)},
                    {"usable", r.usable},
                    {"relative_error", ParameterVectorJson(r.relative_error)},
                    {"wall_time_s", r.wall_time_s}});
  }
  return json;
}

std::vector<PipelineRun> PipelineRunsFromJson(const nlohmann::json& json) {
  std::vector<PipelineRun> runs;
  for (const nlohmann::json& j : json) {
    PipelineRun r;
    r.key = j.at("key").get<std::string>();
    r.summary.estimator = j.at("estimator").get<std::string>();
    const int status = j.at("status").get<int>();
    if (status < 0 || status > static_cast<int>(StatusCode::kFailure)) {
      throw std::invalid_argument(fmt::format("trial result: unknown status code {}", status));
    }
    r.summary.status = static_cast<StatusCode>(status);
    r.summary.message = j.at("message").get<std::string>();
    r.summary.estimate.parameters = ParametersFromTrialJson(j.at("parameters"));
    r.usable = j.at("usable").get<bool>();
    r.relative_error = ParameterVectorFromJson(j.at("relative_error"));
    r.wall_time_s = TrialDouble(j.at("wall_time_s"));
    runs.push_back(std::move(r));
  }
  return runs;
}

}  // namespace hosmid::experiments
