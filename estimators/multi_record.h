#ifndef HOSMID_ESTIMATORS_MULTI_RECORD_H_
#define HOSMID_ESTIMATORS_MULTI_RECORD_H_

// Several records of one gyroscope identified together (docs/output_error.md, "Several
// records"): each record is first identified on its own by output-error (model selection
// included); the joint fit (solvers/output_error_fit.h FitOutputErrorJoint) then shares
// the physical parameters — the seven, D, and the extensions except the sensor offsets —
// and gives each record its own x(t_0) and offsets, each record's residuals weighted by
// 1/σ_r (its own fit's noise estimate). The model structure is the given one, or with
// model = "auto" the union of the records' own choices. Per record: the residual tests
// under the joint model, and whether its own estimate agrees with the joint one:
//
//   z_i = |p_i,own − p_i,joint| / √(SE_i,own² − SE_i,joint²)
//
// (the joint estimate contains the record's information, so the variance of the
// difference is the difference of the variances, floored at (SE_own/10)²); a record
// with max_i z_i > kDisagreementStd is named in the message.

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/differentiated_dataset.h"
#include "estimators/estimator.h"
#include "estimators/estimator_options.h"
#include "estimators/residual_diagnostics.h"

namespace hosmid {

/// The z (in standard deviations of the difference) beyond which a record's own estimate
/// disagrees with the joint one (at 4 a chance disagreement of one of ~10 parameters
/// happens about once in 1600 records).
inline constexpr double kDisagreementStd = 4.0;

/// One record's part of a joint identification.
struct JointRecordReport {
  std::string input;
  Summary own;                        // the record identified on its own
  State4d initial_state = State4d::Zero();  // its x(t_0) under the joint model
  std::optional<double> theta_offset, psi_offset;  // its offsets (with the offsets group)
  double residual_rms_rad = std::nan("");   // under the joint model
  double noise_sigma_rad = std::nan("");    // σ_r, the weight 1/σ_r of its residuals
  ResidualDiagnostics residual_tests;       // under the joint model
  double worst_disagreement_std = std::nan("");  // max_i z_i
  std::string worst_parameter;                   // its i
  bool agrees = true;                            // max_i z_i ≤ kDisagreementStd
};

struct JointEstimate {
  Summary summary;  // the joint estimate: parameters, standard errors, CRLB (shared)
  std::vector<JointRecordReport> records;
};

/// Identifies the gyroscope from all `records` at once with the output-error options of
/// `options` (names[i] names records[i]). A record whose own fit is not usable makes the
/// joint estimate fail with a message naming it. Throws std::invalid_argument on fewer
/// than two records or invalid options.
JointEstimate EstimateJointly(std::span<const DifferentiatedDataset> records, std::span<const std::string> names,
                              const EstimatorOptions& options);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_MULTI_RECORD_H_
