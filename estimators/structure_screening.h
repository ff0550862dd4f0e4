#ifndef HOSMID_ESTIMATORS_STRUCTURE_SCREENING_H_
#define HOSMID_ESTIMATORS_STRUCTURE_SCREENING_H_

// Cheap looks at the model structure a record needs, which decide what model selection
// (estimators/model_selection.cc, docs/output_error.md "Model structure") fits: the
// extended equation-error regression's forward selection, before any output-error fit;
// the score test of extension groups at a fit (solvers/extension_scores.h), between them.

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "core/model_structure.h"
#include "estimators/estimator.h"
#include "estimators/output_error.h"

namespace hosmid {

/// Groups the data can hardly tell apart, the first preferred: offsets and biases at small
/// deflections (b ≈ k·offset; a sensor zero is the commoner cause), a lag and a delay of
/// the same size (both shift the torque in time; a leading delay, which no lag can mimic,
/// wins clearly anyway). Which of the lag and the delay is preferred depends on the shift
/// (PreferredFirst): within a sample it is the logger's timing, a delay; longer, the
/// amplifier's dynamics, a lag.
constexpr std::pair<ModelExtension, ModelExtension> kNearlyCollinearGroups[] = {
    {ModelExtension::kOffsets, ModelExtension::kBias},
    {ModelExtension::kLag, ModelExtension::kDelay},
};

/// The structure a forward selection on the extended equation-error regression suggests,
/// from `from`: each round adds the group that lowers the score most, while it lowers it
/// by at least kEquationErrorGain × rows (about a 5 % smaller RSS in each channel). The
/// regression cannot see a delay (it is not linear in it) and cannot tell offsets from
/// biases (one constant per row): those are left to the output-error rounds (the bias
/// stands for both without springs, where an offset does nothing in the regression).
/// Last, springs the regression finds zero are removed (below).
ModelStructure EquationErrorSuggestion(const DifferentiatedDataset& dataset, const ModelStructure& from,
                                       const std::map<std::string, double>& fixed);

/// Whether the nominal regression of `from` sees a spring on each gimbal: a gimbal is
/// spring-free when its spring's evidence (estimate over standard error) is below half the
/// suggestion's and below a quarter of the other gimbal's, or its k is fixed at 0; springs
/// assumed where the regression cannot tell. A gyroscope with one spring-free gimbal is
/// still marginally stable (a zero mode).
bool RegressionSeesBothSprings(const DifferentiatedDataset& dataset, const ModelStructure& from,
                               const std::map<std::string, double>& fixed);

/// The segments' decision of --segments auto, from one regression: RegressionSeesBothSprings,
/// and EquationErrorSuggestion(dataset, from, fixed).springs — without the forward selection
/// where the nominal regression alone sees the springs beyond doubt (10 × the evidence the
/// suggestion asks for: the paper's gyroscope), and true where k1 or k3 is fixed (at a
/// value other than 0).
bool SpringsHoldBothGimbals(const DifferentiatedDataset& dataset, const ModelStructure& from,
                            const std::map<std::string, double>& fixed);

/// Whether one shooting interval drifts off the record where 2 s segments follow it: the
/// extended regression of `structure` (each of ExtendedRegressionStarts, the fixed values
/// applied) simulated whole from the angles' first state is everywhere worse than predicting
/// no motion (residual RMS above MotionRms: the start check refuses every such start), while
/// one of them in kAutoSegmentS segments is not. --segments auto then fits in segments from
/// the start (docs/output_error.md, "Segments"): the Quanser logs, whose closed loop the
/// regression reads as springs.
bool OneShootingIntervalDrifts(const DifferentiatedDataset& dataset, const ModelStructure& structure,
                               const std::map<std::string, double>& fixed, double friction_velocity);

/// Of `groups` (not in `current`), those the score test at `best` (solvers/extension_scores.h)
/// predicts to lower the BIC by at least min_bic_decrease: the best, with the other of its
/// nearly collinear pair where it has one, else with the second best (one fit per core). The test is
/// local (one Gauss–Newton step from the current fit): it orders and prunes, the fits
/// decide. All of `groups` where it does not apply: the predictor, no estimate.
std::vector<ModelExtension> PromisingGroups(const DifferentiatedDataset& dataset, const Summary& best,
                                            const ModelStructure& current, const std::vector<ModelExtension>& groups,
                                            const FitPlan& plan, const OutputErrorEstimator::Options& options);

/// `e` (an estimate with group `has`) moved to the structure `trial` (`swap` in place of
/// `has`) at the point that mimics it at small angles: a sensor offset o as the torque
/// bias b = k·o that holds the gimbal at the same measured angle (b1 = k1·θ_offset,
/// b2 = k3·ψ_offset; the states move by the offsets) and back; a delay as a lag of the
/// same size (a lag cannot lead: a negative delay gives the lag's default start) and back.
Estimate EquivalentStart(Estimate e, ModelExtension has, ModelExtension swap, const ModelStructure& trial,
                         const StructureDefaults& defaults);

/// A nearly collinear pair (kNearlyCollinearGroups) in preference order, given the fit with
/// the delay (if any): the delay first when its |input_delay| is within one sample time.
std::pair<ModelExtension, ModelExtension> PreferredFirst(std::pair<ModelExtension, ModelExtension> pair,
                                                         const Summary* delay_fit, double sample_time_s);

/// The note that the pair of `preferred` could not be told apart (BICs a and b).
std::string CannotTellApart(ModelExtension preferred, double a, double b);

/// The groups not in `current` (the gains only when they are identifiable: h or a gain fixed).
std::vector<ModelExtension> AddableGroups(const ModelStructure& current, const std::map<std::string, double>& fixed);

/// The groups with a fixed parameter: in every structure model selection tries.
ModelStructure GroupsOfFixedParameters(const std::map<std::string, double>& fixed);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_STRUCTURE_SCREENING_H_
