#include "solvers/output_error_fit.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>

#include <ceres/ceres.h>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/memo.h"
#include "core/zoh_integrator.h"
#include "solvers/fit_coordinates.h"
#include "solvers/fit_segments.h"
#include "solvers/internal/ceres_logging.h"
#include "solvers/internal/fit_problem.h"
#include "solvers/output_error_uncertainty.h"
#include "solvers/output_sensitivities.h"

namespace hosmid {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// RK4 substeps of the Jacobian passes: the option, else the fewest that keep the rates' decay per
// step ≤ 2.5 (stable: RK4 to 2.79) and the nutation phase per step ≤ kMaxJacobianPhasePerStepRad (4×
// the residuals' allowance, core/zoh_integrator.h: the sensitivities carry ~256× the outputs'
// integrator error, ~1e-5 of their size on the docs/conventions.md §4 record). They only steer
// Levenberg–Marquardt; the residuals, hence the optimum, keep `substeps`; covariance and CRLB reuse the last pass.
constexpr double kMaxJacobianPhasePerStepRad = 4.0 * kMaxNutationPhasePerStepRad;
constexpr double kMaxJacobianDampingPerStep = 2.5;
int JacobianSubsteps(const OutputErrorFitOptions& o, int substeps, const Parameters& p, double sample_time_s) {
  return o.jacobian_substeps > 0 ? std::min(substeps, o.jacobian_substeps)
                                 : AutomaticJacobianSubsteps(substeps, p, sample_time_s);
}

// Relative slack on a horizon (initial_horizon_s × growth^j): one ending on a sample includes it.
constexpr double kHorizonSlack = 1e-12;
// Iteration limit of the intermediate horizons (at most the options' max_iterations).
constexpr int kIntermediateHorizonMaxIterations = 20;
constexpr int kMaxHeldColumns = 3;  // rounds of Fit::HoldUnidentified, each holding columns

// The horizon stages: per stage, each record's prefix (samples within the horizon of its
// start, at least kMinOutputErrorSamples, at most all). A stage enters when it adds
// samples and leaves some record incomplete; the last stage is every record whole.
std::vector<std::vector<std::size_t>> HorizonStages(std::span<const FitRecord> records,
                                                    const OutputErrorFitOptions& o) {
  std::vector<std::size_t> whole;
  for (const FitRecord& r : records) whole.push_back(r.size());
  std::vector<std::vector<std::size_t>> stages;
  if (o.initial_horizon_s > 0.0) {
    std::size_t previous = 0;
    for (double horizon = o.initial_horizon_s;; horizon *= o.horizon_growth) {
      std::vector<std::size_t> prefix(records.size());
      bool complete = true, long_enough = true;
      std::size_t total = 0;
      for (std::size_t r = 0; r < records.size(); ++r) {
        const std::vector<double>& t = records[r].data->t;
        const std::size_t b = records[r].begin;
        std::size_t samples = 0;
        while (samples < whole[r] && t[b + samples] - t[b] <= horizon * (1.0 + kHorizonSlack)) ++samples;
        prefix[r] = samples;
        complete = complete && samples >= whole[r];
        long_enough = long_enough && samples >= std::min(whole[r], kMinOutputErrorSamples);
        total += samples;
      }
      if (complete) break;
      if (long_enough && total > previous) {
        stages.push_back(prefix);
        previous = total;
      }
    }
  }
  stages.push_back(whole);
  return stages;
}

// FitOutputError's arguments; throws std::invalid_argument naming the problem.
void ValidateFitArguments(std::span<const FitRecord> records, const Parameters& start,
                          const OutputErrorFitOptions& options) {
  if (records.empty()) throw std::invalid_argument("output-error fit: no records");
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("output-error fit options: " + why);
  if (!start.IsValid(&why)) throw std::invalid_argument("output-error start: " + why);
  int logs = 0;
  for (std::size_t r = 0; r < records.size(); ++r) {
    const FitRecord& record = records[r];
    const std::string which = records.size() == 1 ? std::string("output-error") : fmt::format("record {}", r + 1);
    if (record.data == nullptr) throw std::invalid_argument(which + " has no data");
    if (r == 0 || record.data != records[r - 1].data) record.data->Validate();
    if (!(record.begin < record.End() && record.End() <= record.data->size() && record.size() >= 2)) {
      throw std::invalid_argument(fmt::format("{}: samples [{}, {}) are not 2 or more samples of its {}", which,
                                              record.begin, record.End(), record.data->size()));
    }
    if (!record.start_state.allFinite()) throw std::invalid_argument(which + " start state is not finite");
    if (!(record.weight > 0.0 && std::isfinite(record.weight))) {
      throw std::invalid_argument(fmt::format("{} weight must be > 0, got {}", which, record.weight));
    }
    if (record.log < 0 || record.log > logs) {
      throw std::invalid_argument(fmt::format("{}: log {} is not one of 0..{} (logs are numbered in order)", which,
                                              record.log, logs));
    }
    logs = std::max(logs, record.log + 1);
  }
}

// Levenberg–Marquardt with dense normal equations (m ≤ ~30 unknowns); `loose` for the fits that only
// have to land in the basin of a later one.
ceres::Solver::Options LevenbergMarquardtOptions(const OutputErrorFitOptions& options, bool loose) {
  ceres::Solver::Options o;
  o.minimizer_type = ceres::TRUST_REGION;
  o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  o.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  o.max_num_iterations = options.max_iterations;
  o.function_tolerance = options.function_tolerance;
  o.parameter_tolerance = options.parameter_tolerance;
  if (loose) {
    // Intermediate horizons only have to land in the basin of the next one.
    o.max_num_iterations = std::min(options.max_iterations, kIntermediateHorizonMaxIterations);
    o.function_tolerance = std::max(options.function_tolerance, kBasinTolerance);
    o.parameter_tolerance = std::max(options.parameter_tolerance, kBasinTolerance);
  }
  o.gradient_tolerance = 0.0;
  o.max_num_line_search_step_size_iterations = 0;
  o.num_threads = 1;  // the records' passes share the cores in FitProblem's evaluation callback
  ApplySolverLogging(&o);  // quiet unless --verbose (solvers/solver_logging.h)
  return o;
}

// ω_n τ of p, rad per sample; NaN if p is not valid.
double NutationPhasePerSample(const Parameters& p, double sample_time_s) {
  return p.IsValid(nullptr) ? NutationFrequency(p) * sample_time_s : std::numeric_limits<double>::quiet_NaN();
}

double SampleTime(const FitRecord& r) {
  return (r.data->t[r.End() - 1] - r.data->t[r.begin]) / static_cast<double>(r.size() - 1);
}

// Included samples of [begin, end) of a record's data.
std::size_t IncludedSamples(const FitRecord& record) {
  std::size_t included = record.size();
  if (!record.data->excluded.empty()) {
    for (std::size_t k = record.begin; k < record.End(); ++k) included -= record.data->excluded[k] != 0 ? 1 : 0;
  }
  return included;
}

// One fit: the records in one problem, their RK4 substeps, the stages run on it.
class Fit {
 public:
  Fit(std::span<const FitRecord> records, const Parameters& start, const OutputErrorFitOptions& options)
      : records_(records), options_(options), problem_(records, StartPoints(records, start, options)) {
    for (std::size_t r = 0; r < records.size(); ++r) {
      sample_time_.push_back(SampleTime(records[r]));
      const Parameters& p0 = problem_.start(r).parameters;
      substeps_.push_back(options.substeps > 0 ? options.substeps : RecordSubsteps(r, p0, records[r].start_state));
      // The Jacobian passes' substeps follow the start's nutation and damping.
      jacobian_substeps_.push_back(JacobianSubsteps(options, substeps_.back(), p0, sample_time_.back()));
    }
    result_.substeps = *std::max_element(substeps_.begin(), substeps_.end());
  }

  // The horizon stages from the start, then the refit at the estimate's substeps.
  void Run() {
    const std::vector<std::vector<std::size_t>> stages = HorizonStages(records_, options_);
    bool usable = true;
    for (std::size_t s = 0; s < stages.size() && usable; ++s) {
      usable = problem_.Run(stages[s], substeps_, jacobian_substeps_,
                            LevenbergMarquardtOptions(options_, s + 1 < stages.size()), &result_);
    }
    if (usable) usable = RefitWithTheEstimatesSubsteps();
    TakeSolution(usable);
  }

  // σ̂, the residuals' counts and RMS, the uncertainty.
  void Finish() {
    result_.free_unknowns = problem_.FreeUnknowns();
    double squares = 0.0;
    for (std::size_t r = 0; r < records_.size(); ++r) {
      const FitRecord& record = records_[r];
      const std::size_t included = IncludedSamples(record);
      const double n = static_cast<double>(2 * included);
      const double unweighted = 2.0 * problem_.CostOf(r) / (record.weight * record.weight);
      result_.records[r].residual_rms_rad = std::sqrt(unweighted / n);
      result_.residual_count += 2 * included;
      squares += unweighted;
    }
    // σ̂² = 2 cost / (2N − dim q) of the (weighted) residuals.
    const double n_residuals = static_cast<double>(result_.residual_count);
    result_.residual_rms_rad = std::sqrt(squares / n_residuals);
    result_.noise_sigma_rad = std::sqrt(2.0 * result_.final_cost / (n_residuals - result_.free_unknowns));
    if (options_.compute_uncertainty) {
      // R of the sensitivities at the estimate (cached from the last Jacobian pass), every
      // record's own unknowns but the first's eliminated.
      const Eigen::MatrixXd r = problem_.SquareRootInformationOfFirst();
      const std::vector<int> free = problem_.start(0).FreeColumns();
      ComputeUncertainty(problem_.coordinates(0), problem_.RecordZ(0), r, free, &result_);
      const SensitivityLayout& layout = problem_.coordinates(0).layout;
      if (!result_.standard_errors && layout.with_disturbance) {
        // A disturbance the record does not hold (q → 0: its column vanishes) is no
        // nuisance left: the others' uncertainty with q held where it ended.
        std::vector<int> without;
        for (int i : free) {
          if (i < layout.predictor_offset()) without.push_back(i);
        }
        UncertaintyWithOnly(r, without);
      }
      if (!result_.standard_errors) HoldUnidentified(r, free);
    }
  }

  OutputErrorFitResult& result() { return result_; }

 private:
  // A free parameter without information at the estimate (a saturation limit above every
  // command) or exactly collinear with others (ColumnsToHold): the others' uncertainty with
  // it held, the parameter listed in result_.unidentified — at most kMaxHeldColumns rounds.
  void HoldUnidentified(const Eigen::MatrixXd& r, std::vector<int> informed) {
    const Coordinates& c = problem_.coordinates(0);
    std::vector<std::string> unidentified;
    for (int round = 0; round < kMaxHeldColumns && r.size() > 0; ++round) {
      const std::vector<int> held = ColumnsToHold(r, c, informed);
      for (int i : held) {
        unidentified.push_back(c.names[static_cast<std::size_t>(i)]);
        std::erase(informed, i);
      }
      if (held.empty() || UncertaintyWithOnly(r, informed)) break;
    }
    if (result_.standard_errors && !unidentified.empty()) result_.unidentified = std::move(unidentified);
  }

  // The uncertainty with only `columns` free (the others held where the fit ended) replaces
  // result_'s where it has standard errors, else only its message (why not, even so);
  // returns whether it did.
  bool UncertaintyWithOnly(const Eigen::MatrixXd& r, const std::vector<int>& columns) {
    OutputErrorFitResult held = result_;
    held.covariance_message.clear();
    ComputeUncertainty(problem_.coordinates(0), problem_.RecordZ(0), r, columns, &held);
    result_.covariance_message = held.covariance_message;
    if (held.standard_errors) result_ = std::move(held);
    return result_.standard_errors.has_value();
  }

  // The substeps that keep record r's integration within kIntegratorToleranceRad of the
  // truth for p from x0 (AccurateSubsteps, core/zoh_integrator.h).
  int RecordSubsteps(std::size_t r, const Parameters& p, const State4d& x0) const {
    const FitRecord& record = records_[r];
    const auto first = static_cast<std::ptrdiff_t>(record.begin), last = static_cast<std::ptrdiff_t>(record.End());
    const std::vector<double> t(record.data->t.begin() + first, record.data->t.begin() + last);
    const std::vector<Eigen::Vector2d> u(record.data->torque.begin() + first, record.data->torque.begin() + last);
    return AccurateSubsteps(p, x0, t, u);
  }

  static std::vector<StartPoint> StartPoints(std::span<const FitRecord> records, const Parameters& start,
                                             const OutputErrorFitOptions& options) {
    std::vector<StartPoint> points;
    for (const FitRecord& record : records) {
      Parameters p = start;
      if (record.theta_offset) p.theta_offset = *record.theta_offset;
      if (record.psi_offset) p.psi_offset = *record.psi_offset;
      points.push_back(MakeStartPoint(record, p, options));
    }
    return points;
  }

  // The substeps were chosen for the start's nutation ω_n = h/√(Jy Jz) and damping. If the
  // estimate's are faster and the nutation still resolved, the integrator would be less
  // accurate than promised (core/zoh_integrator.h): refit every record whole once with the
  // substeps the estimate needs. Returns whether the fit is still usable.
  bool RefitWithTheEstimatesSubsteps() {
    if (options_.substeps != 0) return true;
    bool more = false;
    std::vector<int> substeps = substeps_, jacobian = jacobian_substeps_;
    for (std::size_t r = 0; r < records_.size(); ++r) {
      const Parameters p = problem_.RecordParameters(r);
      const double phase = NutationPhasePerSample(p, sample_time_[r]);
      if (!(phase <= kMaxResolvedNutationPhaseRad)) return true;
      const int needed = std::max(substeps[r], RecordSubsteps(r, p, problem_.RecordInitialState(r)));
      // A damping grown since the start may need more Jacobian substeps (a stable Jet pass).
      const int jacobian_needed = JacobianSubsteps(options_, needed, p, sample_time_[r]);
      if (needed <= substeps[r] && jacobian_needed <= jacobian[r]) continue;
      more = true;
      substeps[r] = needed;
      jacobian[r] = jacobian_needed;
    }
    if (!more) return true;
    substeps_ = substeps;
    jacobian_substeps_ = jacobian;
    result_.substeps = *std::max_element(substeps_.begin(), substeps_.end());
    std::vector<std::size_t> whole;
    for (const FitRecord& r : records_) whole.push_back(r.size());
    return problem_.Run(whole, substeps_, jacobian_substeps_, LevenbergMarquardtOptions(options_, false), &result_);
  }

  // The solution and its status (OutputErrorFitResult::status), after the stages; `usable`:
  // every stage ran and left a usable solution.
  void TakeSolution(bool usable) {
    const ceres::Solver::Summary& summary = problem_.summary();
    result_.termination = ceres::TerminationTypeToString(summary.termination_type);
    result_.final_cost = summary.final_cost;
    result_.parameters = problem_.RecordParameters(0);
    result_.initial_state = problem_.RecordInitialState(0);
    result_.noise_model = options_.noise_model;
    if (options_.noise_model == NoiseModel::kProcess) {
      const Eigen::Vector2d q = problem_.coordinates(0).Disturbance(problem_.RecordQ(0));
      result_.disturbance = q;
      const Eigen::Matrix2d s =
          InnovationCovariance(SteadyStatePriorCovariance(ToModel(result_.parameters), q[0], q[1], sample_time_[0]));
      result_.innovation_scale = std::sqrt(0.5 * s.trace());
    }
    bool finite = usable && result_.parameters.IsValid(nullptr);
    double worst_phase = 0.0, worst_sample_time = sample_time_[0];
    result_.records.resize(records_.size());
    for (std::size_t r = 0; r < records_.size(); ++r) {
      const Parameters p = problem_.RecordParameters(r);
      FitRecordResult& own = result_.records[r];
      own.initial_state = problem_.RecordInitialState(r);
      own.theta_offset = p.theta_offset.value_or(0.0);
      own.psi_offset = p.psi_offset.value_or(0.0);
      own.substeps = substeps_[r];
      finite = finite && problem_.RecordQ(r).allFinite();
      const double phase = NutationPhasePerSample(p, sample_time_[r]);
      if (!(phase <= worst_phase)) {
        worst_phase = phase;
        worst_sample_time = sample_time_[r];
      }
    }
    result_.nutation_phase_per_sample_rad = worst_phase;
    if (!finite) {
      result_.status = Status(StatusCode::kFailure, summary.message);
    } else if (!(worst_phase <= kMaxResolvedNutationPhaseRad)) {
      // An aliased nutation fitted to the noise (seen at 1e-4 rad: Jy → 3e-7 kg·m² with
      // θ̇0 = 179 rad/s): not an estimate of this gyroscope.
      result_.termination = "UNRESOLVED_NUTATION";
      result_.status = Status(
          StatusCode::kFailure,
          fmt::format("the fitted nutation h/sqrt(Jy Jz) = {:.4g} rad/s turns {:.3g} rad per sample (> {}): "
                      "the sampling cannot resolve it, an aliased fit to the noise",
                      worst_phase / worst_sample_time, worst_phase, kMaxResolvedNutationPhaseRad));
    } else {
      result_.status = Status(summary.termination_type == ceres::CONVERGENCE ? StatusCode::kSuccess
                                                                             : StatusCode::kNotConverged,
                              summary.message);
    }
  }

  std::span<const FitRecord> records_;
  const OutputErrorFitOptions& options_;
  internal::FitProblem problem_;
  std::vector<double> sample_time_;
  std::vector<int> substeps_, jacobian_substeps_;
  OutputErrorFitResult result_;
};

OutputErrorFitResult FitRecords(std::span<const FitRecord> records, const Parameters& start,
                                const OutputErrorFitOptions& options) {
  Fit fit(records, start, options);
  fit.Run();
  if (fit.result().status.usable()) fit.Finish();
  return std::move(fit.result());
}

// Multiple shooting: the records' segments fitted as records of one fit, each record's own results
// gathered from its segments (the first's x(t_0), the segments' RMS together).
OutputErrorFitResult FitSegments(std::span<const FitRecord> records, const Parameters& start,
                                 const OutputErrorFitOptions& options) {
  std::vector<std::size_t> owner;
  const std::vector<FitRecord> pieces = SplitIntoSegments(records, options.segment_s, start, &owner);
  OutputErrorFitOptions whole = options;
  whole.segment_s = 0.0;
  OutputErrorFitResult fit = FitRecords(pieces, start, whole);
  double span = 0.0;
  for (const FitRecord& piece : pieces) span += piece.data->t[piece.End() - 1] - piece.data->t[piece.begin];
  fit.segments = static_cast<int>(pieces.size());
  fit.segment_s = span / static_cast<double>(pieces.size());
  if (fit.records.size() != pieces.size()) return fit;  // no usable solution: nothing per piece
  std::vector<FitRecordResult> own(records.size());
  std::vector<double> squares(records.size(), 0.0), counted(records.size(), 0.0);
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const std::size_t r = owner[i];
    const FitRecordResult& piece = fit.records[i];
    if (pieces[i].begin == records[r].begin) {
      own[r] = piece;
    } else {
      own[r].segment_starts.push_back({pieces[i].begin, piece.initial_state});
      own[r].substeps = std::max(own[r].substeps, piece.substeps);
    }
    const double n = static_cast<double>(2 * IncludedSamples(pieces[i]));
    squares[r] += n * piece.residual_rms_rad * piece.residual_rms_rad;
    counted[r] += n;
  }
  for (std::size_t r = 0; r < records.size(); ++r) own[r].residual_rms_rad = std::sqrt(squares[r] / counted[r]);
  fit.records = std::move(own);
  return fit;
}

}  // namespace

OutputErrorData OutputErrorDataOf(const Recording& record) {
  OutputErrorData d;
  d.t = record.t;
  d.theta_measured = record.theta;
  d.psi_measured = record.psi;
  d.torque.resize(record.size());
  for (std::size_t k = 0; k < record.size(); ++k) d.torque[k] = {record.tau1[k], record.tau2[k]};
  return d;
}

int AutomaticJacobianSubsteps(int substeps, const Parameters& p, double sample_time_s) {
  const double phase = NutationFrequency(p) * sample_time_s;
  const int automatic = std::max(1, static_cast<int>(std::ceil(phase / kMaxJacobianPhasePerStepRad)));
  return std::min(substeps, std::max(automatic, DampingSubsteps(p, sample_time_s, kMaxJacobianDampingPerStep)));
}

std::size_t OutputErrorData::included() const {
  std::size_t n = size();
  for (unsigned char e : excluded) n -= e != 0 ? 1 : 0;
  return n;
}

void OutputErrorData::Validate() const {
  const std::size_t n = t.size();
  if (n < 2) throw std::invalid_argument(fmt::format("output-error needs >= 2 samples, got {}", n));
  if (torque.size() != n || theta_measured.size() != n || psi_measured.size() != n ||
      (!excluded.empty() && excluded.size() != n)) {
    throw std::invalid_argument("output-error data columns differ in length");
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(t[k]) || !torque[k].allFinite() || !std::isfinite(theta_measured[k]) ||
        !std::isfinite(psi_measured[k])) {
      throw std::invalid_argument(fmt::format("output-error data sample {} is not finite", k));
    }
    if (k > 0 && !(t[k] > t[k - 1])) {
      throw std::invalid_argument(fmt::format("output-error data sample {}: time not increasing", k));
    }
  }
}

bool OutputErrorFitOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (substeps < 0 || substeps > kMaxOutputErrorSubsteps) {
    return fail(fmt::format("substeps must be in [0, {}] (0 = automatic), got {}", kMaxOutputErrorSubsteps,
                            substeps));
  }
  if (jacobian_substeps < 0 || jacobian_substeps > kMaxOutputErrorSubsteps) {
    return fail(fmt::format("jacobian_substeps must be in [0, {}] (0 = automatic), got {}",
                            kMaxOutputErrorSubsteps, jacobian_substeps));
  }
  if (max_iterations < 1) return fail(fmt::format("max_iterations must be >= 1, got {}", max_iterations));
  if (!(function_tolerance >= 0.0 && function_tolerance < 1.0)) {
    return fail(fmt::format("function_tolerance must be in [0, 1), got {}", function_tolerance));
  }
  if (!(parameter_tolerance >= 0.0 && parameter_tolerance < 1.0)) {
    return fail(fmt::format("parameter_tolerance must be in [0, 1), got {}", parameter_tolerance));
  }
  if (!(initial_horizon_s >= 0.0 && std::isfinite(initial_horizon_s))) {
    return fail(fmt::format("initial_horizon_s must be finite and >= 0, got {}", initial_horizon_s));
  }
  if (!(segment_s >= 0.0 && std::isfinite(segment_s))) {
    return fail(fmt::format("segment_s must be finite and >= 0 (0 = no segments), got {}", segment_s));
  }
  if (!(horizon_growth > 1.0 && std::isfinite(horizon_growth))) {
    return fail(fmt::format("horizon_growth must be > 1, got {}", horizon_growth));
  }
  auto known = [](const std::string& name) { return FindParameterInfo(name) != nullptr; };
  for (const std::string& name : fixed) {
    if (!known(name)) return fail(fmt::format("fixed parameter '{}' is not a parameter name", name));
  }
  for (const auto& [name, bound] : bounds) {
    if (!known(name)) return fail(fmt::format("bounded parameter '{}' is not a parameter name", name));
    if (!(bound.first < bound.second)) {
      return fail(fmt::format("bound of '{}' must have lower < upper, got {}:{}", name, bound.first, bound.second));
    }
  }
  return true;
}

std::vector<double> OutputErrorResidualsKey(const OutputErrorData& data, const Parameters& p, const State4d& x0,
                                            std::span<const SegmentStart> segments,
                                            const std::optional<Eigen::Vector2d>& disturbance) {
  std::vector<double> key;
  AppendModelKey(ToModel(p), &key);
  key.insert(key.end(), {x0[0], x0[1], x0[2], x0[3]});
  for (const SegmentStart& s : segments) {
    key.push_back(static_cast<double>(s.begin));
    for (int i = 0; i < 4; ++i) key.push_back(s.state[i]);
  }
  key.push_back(static_cast<double>(segments.size()));
  key.push_back(disturbance ? 1.0 : 0.0);
  if (disturbance) key.insert(key.end(), {(*disturbance)[0], (*disturbance)[1]});
  key.push_back(static_cast<double>(data.size()));
  std::uint64_t h = HashBytes(data.t.data(), data.t.size() * sizeof(double));
  h = HashBytes(data.theta_measured.data(), data.theta_measured.size() * sizeof(double), h);
  h = HashBytes(data.psi_measured.data(), data.psi_measured.size() * sizeof(double), h);
  h = HashBytes(data.torque.data(), data.torque.size() * sizeof(Eigen::Vector2d), h);
  h = HashBytes(data.excluded.data(), data.excluded.size(), h);
  key.push_back(HashKey(h));
  return key;
}

namespace {

std::vector<double> ComputeOutputErrorResiduals(const OutputErrorData& data, const Parameters& p, const State4d& x0,
                                                int substeps, std::span<const SegmentStart> segments,
                                                const std::optional<Eigen::Vector2d>& disturbance);

RecentResults<std::vector<double>>& ResidualsMemo() {
  static RecentResults<std::vector<double>> memo(4);
  return memo;
}

}  // namespace

std::vector<double> OutputErrorResiduals(const OutputErrorData& data, const Parameters& p,
                                         const State4d& x0, int substeps, std::span<const SegmentStart> segments,
                                         const std::optional<Eigen::Vector2d>& disturbance) {
  if (data.size() < 2 || !p.IsValid(nullptr) || !x0.allFinite() || substeps < 0) return {};
  // Automatic substeps over a single shooting are one count (AccurateSubsteps remembers it):
  // resolved, so that the callers asking with 0 and with that count share the answer.
  if (substeps == 0 && segments.empty()) substeps = AccurateSubsteps(p, x0, data.t, data.torque);
  std::vector<double> key = OutputErrorResidualsKey(data, p, x0, segments, disturbance);
  key.push_back(static_cast<double>(substeps));
  if (std::optional<std::vector<double>> known = ResidualsMemo().Find(key)) return *std::move(known);
  std::vector<double> r = ComputeOutputErrorResiduals(data, p, x0, substeps, segments, disturbance);
  ResidualsMemo().Remember(std::move(key), r);
  return r;
}

namespace {

std::vector<double> ComputeOutputErrorResiduals(const OutputErrorData& data, const Parameters& p, const State4d& x0,
                                                int substeps, std::span<const SegmentStart> segments,
                                                const std::optional<Eigen::Vector2d>& disturbance) {
  std::vector<double> r(2 * data.size());
  const ModelParameters<double> model = ToModel(p);
  // Piece j: samples [from, to) simulated from its state.
  for (std::size_t j = 0; j <= segments.size(); ++j) {
    const std::size_t from = j == 0 ? 0 : segments[j - 1].begin;
    const std::size_t to = j < segments.size() ? segments[j].begin : data.size();
    if (!(from < to && to <= data.size())) return {};
    const State4d& x = j == 0 ? x0 : segments[j - 1].state;
    const std::vector<double> t(data.t.begin() + static_cast<std::ptrdiff_t>(from),
                                data.t.begin() + static_cast<std::ptrdiff_t>(to));
    const std::vector<Eigen::Vector2d> u(data.torque.begin() + static_cast<std::ptrdiff_t>(from),
                                         data.torque.begin() + static_cast<std::ptrdiff_t>(to));
    const int steps = substeps > 0 ? substeps : t.size() >= 2 ? AccurateSubsteps(p, x, t, u) : 1;
    // The piece's residuals from its outputs y [θ, ψ, …].
    auto subtract = [&](const double* y) {
      for (std::size_t k = from; k < to; ++k) {
        r[2 * k] = y[2 * (k - from)] - data.theta_measured[k];
        r[2 * k + 1] = y[2 * (k - from) + 1] - data.psi_measured[k];
      }
    };
    if (!disturbance) {
      // The angles through ModelAngles (remembered: AccurateSubsteps has usually just
      // integrated this model at these substeps).
      const std::vector<double> y = ModelAngles(model, x, t, u, steps);
      if (y.empty()) return {};
      subtract(y.data());
      continue;
    }
    std::vector<double> measured;
    for (std::size_t k = from; k < to; ++k) measured.insert(measured.end(), {data.theta_measured[k], data.psi_measured[k]});
    PredictorInput predictor;
    predictor.measured = measured.data();
    predictor.excluded = data.excluded.empty() ? nullptr : data.excluded.data() + from;
    predictor.disturbance = *disturbance;
    predictor.sample_time_s = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
    const OutputTrajectory y = ComputeOutputTrajectory(model, x, t, u, steps, SensitivityLayout{}, false, &predictor);
    if (!y.finite) return {};
    subtract(y.outputs.data());
  }
  return r;
}

}  // namespace

double OutputErrorResidualRms(const OutputErrorData& data, const Parameters& p, const State4d& x0,
                              int substeps, std::size_t samples) {
  const std::size_t n = samples == 0 ? data.size() : std::min(samples, data.size());
  if (n == 0 || !p.IsValid(nullptr) || !x0.allFinite() || substeps < 0) return kInf;
  const std::vector<double> t(data.t.begin(), data.t.begin() + static_cast<std::ptrdiff_t>(n));
  const std::vector<Eigen::Vector2d> u(data.torque.begin(),
                                       data.torque.begin() + static_cast<std::ptrdiff_t>(n));
  if (substeps == 0) substeps = n >= 2 ? AccurateSubsteps(p, x0, t, u) : 1;
  const OutputTrajectory y =
      ComputeOutputTrajectory(ToModel(p), x0, t, u, substeps, SensitivityLayout{}, false);
  if (!y.finite) return kInf;
  double sum = 0.0;
  std::size_t counted = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (!data.excluded.empty() && data.excluded[k] != 0) continue;
    const double e1 = y.outputs[static_cast<Eigen::Index>(2 * k)] - data.theta_measured[k];
    const double e2 = y.outputs[static_cast<Eigen::Index>(2 * k + 1)] - data.psi_measured[k];
    sum += e1 * e1 + e2 * e2;
    ++counted;
  }
  const double rms = std::sqrt(sum / static_cast<double>(2 * std::max<std::size_t>(counted, 1)));
  return std::isfinite(rms) ? rms : kInf;
}

Eigen::Vector2d DefaultDisturbanceStart(const ModelParameters<double>& model, double sample_time_s) {
  Eigen::Vector2d q;
  const double inertia[2] = {model.Jy, model.Jz};
  for (int i = 0; i < 2; ++i) {
    const double angle_per_torque = sample_time_s * sample_time_s / (2.0 * inertia[i]);
    q[i] = 1.0 / (angle_per_torque * angle_per_torque);
  }
  return q;
}

StructureDefaults FitStartDefaults(const OutputErrorData& data) {
  StructureDefaults d;
  const double sample_time_s = (data.t.back() - data.t.front()) / static_cast<double>(data.size() - 1);
  d.actuator_lag_s = kDefaultLagStartSamples * sample_time_s;
  for (const Eigen::Vector2d& u : data.torque) {
    d.tau1_limit = std::max(d.tau1_limit, std::abs(u[0]));
    d.tau2_limit = std::max(d.tau2_limit, std::abs(u[1]));
  }
  if (!(d.tau1_limit > 0.0)) d.tau1_limit = 1.0;
  if (!(d.tau2_limit > 0.0)) d.tau2_limit = 1.0;
  return d;
}

OutputErrorFitResult FitOutputError(std::span<const FitRecord> records, const Parameters& start,
                                    const OutputErrorFitOptions& options) {
  ValidateFitArguments(records, start, options);
  if (options.segment_s > 0.0) return FitSegments(records, start, options);
  OutputErrorFitResult fit = FitRecords(records, start, options);
  fit.segments = static_cast<int>(records.size());
  return fit;
}

OutputErrorFitResult FitOutputError(const OutputErrorData& data, const Parameters& start,
                                    const State4d& start_state, const OutputErrorFitOptions& options,
                                    std::span<const SegmentStart> segment_states) {
  FitRecord record;
  record.data = &data;
  record.start_state = start_state;
  record.segment_states.assign(segment_states.begin(), segment_states.end());
  return FitOutputError(std::span<const FitRecord>(&record, 1), start, options);
}

}  // namespace hosmid
