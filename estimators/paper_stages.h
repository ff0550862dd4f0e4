#ifndef HOSMID_ESTIMATORS_PAPER_STAGES_H_
#define HOSMID_ESTIMATORS_PAPER_STAGES_H_

// The paper's first two stages chained (docs/conventions.md §2, steps 3–4): h from the law of the
// gyroscope (Eq. 28), then Jy, Jz by Newton–Raphson on Eq. 31 with that h. Shared by
// eq9, eq11 and separated; each stage's estimate and figures go into the Summary.

#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "estimators/equation_error_data.h"
#include "estimators/estimator.h"
#include "estimators/inertia_newton_raphson.h"
#include "estimators/joint_regression.h"
#include "estimators/law_of_gyroscope.h"
#include "estimators/state_matrix.h"
#include "estimators/strategy_options.h"

namespace hosmid {

/// Where an estimator takes h, Jy, Jz from before it identifies the small parameters.
enum class LargeParameterSource {
  // The exact-model joint regression (joint_regression.h): accurate to the derivative
  // error. The paper's stages still run and are reported.
  kJoint,
  // The paper's stages: h from Eq. 28, then Jy, Jz from Eq. 31. On smooth excitation
  // Eq. 31 is ill-conditioned in h: the row-2 identification of τ1 alone gives a ψ̇
  // coefficient β ≈ h (τ1 ≈ h ψ̇), so the root Jy = (β − h)/a24 is a small difference of
  // nearly equal numbers and a relative error δ in h becomes ≈ δ·h/(β − h) in Jy.
  kPaper,
};

/// The options the paper-style strategies (eq9, eq11, separated) share, declared once:
/// each strategy's Options derives from it and adds those of its final solve.
struct PaperStrategyOptions {
  // Torque paired with the derivatives at t_k (equation_error_data.h): automatic =
  // held τ_k for true derivatives, ½ (τ_{k−1} + τ_k) for differentiated ones. It makes
  // the valid window that every stage runs on, the joint regression included.
  TorqueAlignment torque_alignment = TorqueAlignment::kAutomatic;
  // Source of h, Jy, Jz, hence B. The paper's stages are ill-conditioned on smooth
  // excitation, so the exact-model joint regression is the default.
  LargeParameterSource large_parameters = LargeParameterSource::kJoint;
  LawOfGyroscope::Options law_of_gyroscope;      // Eqs. 26–28 (always run, reported)
  InertiaNewtonRaphson::Options newton_raphson;  // Eqs. 29–31 (always run, reported)
  JointRegression::RegressionOptions joint;      // used when large_parameters = joint
  /// The stages' options valid; `why` names the first bad field.
  bool IsValid(std::string* why) const;
};

/// The JSON keys of the shared options and of the stages' own (strategy_options.h).
void Fields(OptionsVisitor& v, PaperStrategyOptions& o);
void Fields(OptionsVisitor& v, LawOfGyroscope::Options& o);
void Fields(OptionsVisitor& v, InertiaNewtonRaphson::Options& o);

/// IsValid and Fields of a strategy's Options = PaperStrategyOptions + the condition limit
/// of its final solve, `max_condition_number` (eq9, eq11; separated adds more): the
/// stages' options valid and max_condition_number > 1 (named
/// "<strategy>.max_condition_number"); the shared keys and "max_condition_number".
template <typename Options>
bool PaperStrategyOptionsAreValid(const Options& o, std::string_view strategy, std::string* why) {
  return o.PaperStrategyOptions::IsValid(why) &&
         ConditionLimitIsValid(o.max_condition_number,
                               std::string(strategy) + ".max_condition_number", why);
}
template <typename Options>
void PaperStrategyFields(OptionsVisitor& v, Options& o) {
  Fields(v, static_cast<PaperStrategyOptions&>(o));
  v.Number("max_condition_number", o.max_condition_number);
}

struct PaperStagesResult {
  LawOfGyroscope::Result law_of_gyroscope;
  InertiaNewtonRaphson::Result newton_raphson;  // not run if the law of the gyroscope failed
  /// The law of the gyroscope's status if it did not succeed, else Newton–Raphson's (the
  /// worse of the two): the stages' h, Jy, Jz may be used when usable().
  Status status;
};

/// Runs both stages (o.law_of_gyroscope, o.newton_raphson). `start`, if given, supplies
/// Newton's starting inertias.
PaperStagesResult RunPaperStages(const EquationErrorData& window, const PaperStrategyOptions& o,
                                 const hosmid::Estimate* start);

/// Appends the stages' estimates ("law-of-gyroscope": h; "newton-raphson": h, Jy, Jz;
/// the rest NaN) and their figures (law_of_gyroscope_samples, newton_iterations_Jy, …) to
/// `summary`; Summary::iterations becomes the Newton steps on Jy plus those on Jz.
void ReportPaperStages(const PaperStagesResult& stages, Summary* summary);

struct LargeParameters {
  // The chosen source's status (PaperStagesResult's or JointRegression::Result's); h, Jy,
  // Jz are set and may be used when usable().
  Status status;
  double h = std::numeric_limits<double>::quiet_NaN();   // N·m·s
  double Jy = std::numeric_limits<double>::quiet_NaN();  // kg·m²
  double Jz = std::numeric_limits<double>::quiet_NaN();  // kg·m²
};

/// Runs (and reports into `summary`) the paper's stages, then, for o.large_parameters =
/// kJoint, the joint regression (stage "joint", details condition_number_joint);
/// returns the chosen h, Jy, Jz. With kJoint a failure of the paper's stages is only
/// reported (details paper_stages_failed).
LargeParameters IdentifyLargeParameters(const EquationErrorData& window,
                                        const PaperStrategyOptions& o,
                                        const hosmid::Estimate* start, Summary* summary);

/// The valid window and the large parameters of a paper-style strategy.
struct PaperStrategyStart {
  EquationErrorData window;
  LargeParameters large;
};

/// The start the paper-style strategies (eq9, eq11, separated) share: the valid window
/// (o.torque_alignment; of several records, their windows stacked: ExtractValidWindows)
/// and its checks, then h, Jy, Jz (o.large_parameters: Eqs. 28 and
/// 31, or the joint regression) from o's stage options; summary->samples_used = the
/// window's size. nullopt when either fails, with `summary`'s status and message saying
/// why (the stages that ran are in summary too).
std::optional<PaperStrategyStart> StartPaperStrategy(std::span<const DifferentiatedDataset> records,
                                                     const PaperStrategyOptions& o,
                                                     const hosmid::Estimate* start,
                                                     Summary* summary);

/// The common end of the state-matrix strategies (Eqs. 9 and 11): a solved A becomes
/// k1..k4 with the large parameters (docs/conventions.md §2 step 6) and the last stage `strategy`; a
/// singular X gives kInsufficientExcitation (a state never moves) or kIllConditioned
/// with `singular_message`, unphysical parameters give kFailure.
Summary FinishStateMatrixEstimate(const StateMatrixSolution& a, const LargeParameters& large,
                                  std::string_view strategy, std::string_view equation,
                                  const std::string& singular_message, Summary s);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_PAPER_STAGES_H_
