#ifndef HOSMID_ESTIMATORS_IDENTIFICATION_H_
#define HOSMID_ESTIMATORS_IDENTIFICATION_H_

// The result of `hosmid identify` (estimators/identify.h): the one result document type.
// estimators/result_json.h writes it as the result JSON; the CLI prints its Report();
// Python wraps it.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "core/differentiated_dataset.h"
#include "core/outlier_screening.h"
#include "core/rotor_momentum.h"
#include "core/time_axis.h"
#include "estimators/estimator.h"
#include "estimators/estimator_options.h"
#include "estimators/residual_diagnostics.h"

namespace hosmid {

/// One record of an identification: the differentiated record and what was screened.
struct IdentifiedRecord {
  std::string input;             // its name (the CSV's path for the CLI)
  DifferentiatedDataset data;    // the record, differentiated, glitches marked
  OutlierReport glitches;        // where the screen found glitches
  std::size_t samples = 0;       // rows of the recording (with the samples bridged into it)
  double sample_time_s = 0.0;    // s
  double differentiation_wall_time_s = -1.0;
  TimeAxisReport time_axis;      // its log's time axis (core/time_axis.h)
  std::size_t first_row = 1;     // its first and last logged rows in its log (a piece between gaps)
  std::size_t last_row = 0;
  std::vector<unsigned char> inserted;  // per sample: bridged into a missed sample (left out of the fit); empty = none
};

struct Identification {
  std::string estimator;            // the registry name used ("estimator")
  Summary summary;                  // the estimate (joint, for several records)
  std::vector<IdentifiedRecord> records;
  EstimatorOptions estimator_options;  // the options it ran with ("estimator_options")
  // The residual tests of the estimate on the first record (diagnostics.residual_tests;
  // a fit over several records has each record's in its details).
  ResidualDiagnostics residual_tests;
  double total_wall_time_s = -1.0;  // the whole identification, s
  // h from a logged rotor speed (identify --rotor-inertia, core/rotor_momentum.h), set by
  // the front end that fixed it ("diagnostics.rotor").
  std::optional<RotorMomentum> rotor;

  bool usable() const { return summary.IsUsable() && summary.estimate.parameters.IsValid(nullptr); }
  /// The samples left out of the fit as glitches (the details' outlier_samples without the
  /// samples bridged into the first record where its log missed some).
  std::vector<std::size_t> GlitchSamples() const;
  /// "<input>: <estimator> <status>: <message>" for an estimate that is not usable.
  std::string FailureMessage() const;
  /// The result document (estimators/result_json.h), as `hosmid identify` writes it.
  std::string ToJson() const;
  /// The human summary `hosmid identify` prints: status, the parameter table with
  /// standard errors, the model, glitches, the residual tests' line, notes.
  std::string Report() const;
};

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_IDENTIFICATION_H_
