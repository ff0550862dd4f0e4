#include "estimators/paper_stages.h"

#include "estimators/equation_error_details.h"

#include <string>
#include <string_view>

#include <fmt/format.h>

namespace hosmid {

bool PaperStrategyOptions::IsValid(std::string* why) const {
  return law_of_gyroscope.IsValid(why) && newton_raphson.IsValid(why) && joint.IsValid(why);
}

void Fields(OptionsVisitor& v, PaperStrategyOptions& o) {
  using L = LargeParameterSource;
  TorqueAlignmentField(v, o.torque_alignment);
  v.Enum("large_parameters", o.large_parameters, EnumNames<L>{{"joint", L::kJoint}, {"paper", L::kPaper}});
  v.Object("law_of_gyroscope", o.law_of_gyroscope);
  v.Object("newton_raphson", o.newton_raphson);
  v.Object("joint", o.joint);
}

void Fields(OptionsVisitor& v, LawOfGyroscope::Options& o) {
  using Form = LawOfGyroscope::Form;
  using Channels = LawOfGyroscope::Channels;
  v.Enum("form", o.form,
         EnumNames<Form>{{"per-sample-average", Form::kPerSampleAverage},
                         {"least-squares", Form::kLeastSquares}});
  v.Enum("channels", o.channels,
         EnumNames<Channels>{{"both", Channels::kBoth}, {"pitch", Channels::kPitch},
                             {"yaw", Channels::kYaw}});
  v.Number("min_rate_fraction", o.min_rate_fraction);
  v.Number("min_torque_fraction", o.min_torque_fraction);
}

void Fields(OptionsVisitor& v, InertiaNewtonRaphson::Options& o) {
  v.Integer("max_iterations", o.max_iterations);
  v.Number("relative_tolerance", o.relative_tolerance);
  v.Number("initial_Jy_kg_m2", o.initial_Jy_kg_m2);
  v.Number("initial_Jz_kg_m2", o.initial_Jz_kg_m2);
  v.Number("max_condition_number", o.max_condition_number);
}

PaperStagesResult RunPaperStages(const EquationErrorData& w, const PaperStrategyOptions& options,
                                 const hosmid::Estimate* start) {
  PaperStagesResult r;
  r.law_of_gyroscope = LawOfGyroscope(options.law_of_gyroscope).Run(w);
  if (!r.law_of_gyroscope.status.succeeded()) {
    r.status = r.law_of_gyroscope.status;
    return r;
  }
  std::optional<Parameters> start_parameters;
  if (start != nullptr) start_parameters = start->parameters;
  r.newton_raphson = InertiaNewtonRaphson(options.newton_raphson)
                         .Run(w, r.law_of_gyroscope.h, start_parameters);
  r.status = r.newton_raphson.status;
  return r;
}

void ReportPaperStages(const PaperStagesResult& stages, Summary* summary) {
  const LawOfGyroscope::Result& g = stages.law_of_gyroscope;
  EquationErrorDetails& d = EquationErrorDetailsOf(summary);
  d.law_of_gyroscope_samples = static_cast<double>(g.samples_used);
  if (!g.status.succeeded()) return;
  d.law_of_gyroscope_h = g.h;
  if (std::isfinite(g.ratio_spread)) d.law_of_gyroscope_ratio_spread = g.ratio_spread;
  hosmid::Estimate h_only;
  h_only.parameters = UnknownParameters();
  h_only.parameters.h = g.h;
  summary->stages.emplace_back("law-of-gyroscope", h_only);

  const InertiaNewtonRaphson::Result& n = stages.newton_raphson;
  if (n.iterations_Jy < 0) return;
  d.newton_iterations_Jy = n.iterations_Jy;
  d.newton_iterations_Jz = n.iterations_Jz;
  d.newton_initial_Jy = n.initial_Jy;
  d.newton_initial_Jz = n.initial_Jz;
  d.newton_residual_Jy = n.residual_Jy;
  d.newton_residual_Jz = n.residual_Jz;
  d.condition_number_newton_raphson = n.condition_number;
  summary->iterations = n.iterations_Jy + n.iterations_Jz;
  if (!n.status.usable()) return;
  hosmid::Estimate inertias;
  inertias.parameters = UnknownParameters();
  inertias.parameters.h = g.h;
  inertias.parameters.Jy = n.Jy;
  inertias.parameters.Jz = n.Jz;
  summary->stages.emplace_back("newton-raphson", inertias);
}

LargeParameters IdentifyLargeParameters(const EquationErrorData& w, const PaperStrategyOptions& o,
                                        const hosmid::Estimate* start, Summary* summary) {
  LargeParameters r;
  const PaperStagesResult paper = RunPaperStages(w, o, start);
  ReportPaperStages(paper, summary);
  if (o.large_parameters == LargeParameterSource::kPaper) {
    r.status = paper.status;
    if (paper.status.usable()) {
      r.h = paper.law_of_gyroscope.h;
      r.Jy = paper.newton_raphson.Jy;
      r.Jz = paper.newton_raphson.Jz;
    }
    return r;
  }
  if (!paper.status.usable()) EquationErrorDetailsOf(summary).paper_stages_failed = true;
  const JointRegression::Result joint = JointRegression::Solve(w, o.joint);
  EquationErrorDetailsOf(summary).condition_number_joint = joint.condition_number;
  r.status = joint.status;
  if (joint.status.succeeded()) {
    r.h = joint.parameters.h;
    r.Jy = joint.parameters.Jy;
    r.Jz = joint.parameters.Jz;
    hosmid::Estimate joint_estimate;
    joint_estimate.parameters = joint.parameters;
    summary->stages.emplace_back("joint", joint_estimate);
  }
  return r;
}

std::optional<PaperStrategyStart> StartPaperStrategy(std::span<const DifferentiatedDataset> records,
                                                     const PaperStrategyOptions& o,
                                                     const hosmid::Estimate* start,
                                                     Summary* summary) {
  PaperStrategyStart begin;
  begin.window = ExtractValidWindows(records, o.torque_alignment);
  if (auto problem = CheckEquationErrorData(begin.window, kMinEquationErrorSamples)) {
    summary->SetStatus(std::move(*problem));
    return std::nullopt;
  }
  summary->samples_used = static_cast<std::size_t>(begin.window.size());
  begin.large = IdentifyLargeParameters(begin.window, o, start, summary);
  if (!begin.large.status.usable()) {
    summary->SetStatus(begin.large.status);
    return std::nullopt;
  }
  return begin;
}

Summary FinishStateMatrixEstimate(const StateMatrixSolution& a, const LargeParameters& large,
                                  std::string_view strategy, std::string_view equation,
                                  const std::string& singular_message, Summary s) {
  if (!a.well_conditioned) {
    s.SetStatus(Status(a.zero_state >= 0 ? StatusCode::kInsufficientExcitation
                                          : StatusCode::kIllConditioned,
                       singular_message));
    return s;
  }
  s.estimate.parameters = ParametersFromStateMatrix(a.A, large.h, large.Jy, large.Jz);
  std::string why;
  if (!s.estimate.parameters.IsValid(&why)) {
    s.SetStatus(Status(StatusCode::kFailure,
                       fmt::format("{} gives unphysical parameters: {}", equation, why)));
    return s;
  }
  s.stages.emplace_back(std::string(strategy), s.estimate);
  s.SetStatus(large.status);
  return s;
}

}  // namespace hosmid
