#include "estimators/paper_stages.h"

#include <string>
#include <string_view>

#include <fmt/format.h>

namespace hosmid {

PaperStagesResult RunPaperStages(const EquationErrorData& w, const PaperStagesOptions& options,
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
  summary->diagnostics["law_of_gyroscope_samples"] = static_cast<double>(g.samples_used);
  if (!g.status.succeeded()) return;
  summary->diagnostics["law_of_gyroscope_h"] = g.h;
  if (std::isfinite(g.ratio_spread)) summary->diagnostics["law_of_gyroscope_ratio_spread"] = g.ratio_spread;
  hosmid::Estimate h_only;
  h_only.parameters = UnknownParameters();
  h_only.parameters.h = g.h;
  summary->stages.emplace_back("law-of-gyroscope", h_only);

  const InertiaNewtonRaphson::Result& n = stages.newton_raphson;
  if (n.iterations_Jy < 0) return;
  summary->diagnostics["newton_iterations_Jy"] = n.iterations_Jy;
  summary->diagnostics["newton_iterations_Jz"] = n.iterations_Jz;
  summary->diagnostics["newton_initial_Jy"] = n.initial_Jy;
  summary->diagnostics["newton_initial_Jz"] = n.initial_Jz;
  summary->diagnostics["newton_residual_Jy"] = n.residual_Jy;
  summary->diagnostics["newton_residual_Jz"] = n.residual_Jz;
  summary->diagnostics["condition_number_newton_raphson"] = n.condition_number;
  summary->iterations = n.iterations_Jy + n.iterations_Jz;
  if (!n.status.usable()) return;
  hosmid::Estimate inertias;
  inertias.parameters = UnknownParameters();
  inertias.parameters.h = g.h;
  inertias.parameters.Jy = n.Jy;
  inertias.parameters.Jz = n.Jz;
  summary->stages.emplace_back("newton-raphson", inertias);
}

LargeParameters IdentifyLargeParameters(const EquationErrorData& w, LargeParameterSource source,
                                        const PaperStagesOptions& paper_options,
                                        const JointRegression::Options& joint_options,
                                        const hosmid::Estimate* start, Summary* summary) {
  LargeParameters r;
  const PaperStagesResult paper = RunPaperStages(w, paper_options, start);
  ReportPaperStages(paper, summary);
  if (source == LargeParameterSource::kPaper) {
    r.status = paper.status;
    if (paper.status.usable()) {
      r.h = paper.law_of_gyroscope.h;
      r.Jy = paper.newton_raphson.Jy;
      r.Jz = paper.newton_raphson.Jz;
    }
    return r;
  }
  if (!paper.status.usable()) summary->diagnostics["paper_stages_failed"] = 1.0;
  const JointRegression::Result joint = JointRegression::Solve(w, joint_options);
  summary->diagnostics["condition_number_joint"] = joint.condition_number;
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

bool SharedStageOptionsAreValid(const LawOfGyroscope::Options& law_of_gyroscope,
                                const InertiaNewtonRaphson::Options& newton_raphson,
                                const JointRegression::Options& joint,
                                double max_condition_number, std::string_view strategy,
                                std::string* why) {
  if (!law_of_gyroscope.IsValid(why) || !newton_raphson.IsValid(why) || !joint.IsValid(why)) {
    return false;
  }
  if (!(max_condition_number > 1.0)) {
    if (why != nullptr) {
      *why = fmt::format("{}.max_condition_number must be > 1, got {}", strategy,
                         max_condition_number);
    }
    return false;
  }
  return true;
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
