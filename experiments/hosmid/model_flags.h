#ifndef HOSMID_EXPERIMENTS_HOSMID_MODEL_FLAGS_H_
#define HOSMID_EXPERIMENTS_HOSMID_MODEL_FLAGS_H_

// identify's model flags (docs/conventions.md §5): --model, --fix and --bound, applied to
// the output-error options. Shared with the CLI fuzzer (fuzz/fuzz_cli.cc).

#include <string>
#include <vector>

#include "estimators/estimator_options.h"

namespace hosmid::cli {

/// --model (empty = keep the options' own), --fix NAME=VALUE… and --bound NAME=LO:HI…
/// into options->output_error (the syntax of the config JSON's output_error.model,
/// .fixed and .bounds, which they extend). Throws std::invalid_argument naming an
/// unknown group or parameter, a malformed entry or options that are not valid.
void ApplyModelFlags(const std::string& model, const std::vector<std::string>& fix,
                     const std::vector<std::string>& bound, EstimatorOptions* options);

}  // namespace hosmid::cli

#endif  // HOSMID_EXPERIMENTS_HOSMID_MODEL_FLAGS_H_
