#ifndef HOSMID_EXPERIMENTS_HOSMID_DIFFERENTIATOR_FLAGS_H_
#define HOSMID_EXPERIMENTS_HOSMID_DIFFERENTIATOR_FLAGS_H_

// The differentiator command-line options, shared by `hosmid differentiate` and
// `hosmid identify`: one flag per field of Fields(OptionsVisitor&, DifferentiatorOptions&)
// (core/differentiator_options.h) — --differentiator, --order, --mode, --discretization,
// --lipschitz, --lipschitz-safety, --no-lipschitz-refinement, --lipschitz-profile, --gains,
// --user-gains, --filtering-order, --sg-window, --sg-order, --process-noise-factor, --skip —
// through the generic OptionFlags (experiments/hosmid/option_flags.h).

#include <memory>

#include <CLI/CLI.hpp>

#include "core/differentiator_options.h"
#include "estimators/differentiator_request.h"
#include "experiments/hosmid/option_flags.h"

namespace hosmid::cli {

class DifferentiatorFlags {
 public:
  /// Registers the flags on `command`; `defaults` (the command's) are shown in the help
  /// and are what Request() starts from. Option values are checked by CLI11 where they can
  /// be alone (names, ranges, signs); the combination by DifferentiatorOptions::IsValid.
  /// Must outlive the parse.
  DifferentiatorFlags(CLI::App* command, const DifferentiatorOptions& defaults);

  /// After parsing: the flags given applied over request->options (in Fields() order),
  /// their keys added to request->given.
  void ApplyTo(DifferentiatorRequest* request) const;
  /// After parsing: the defaults with the flags given (ApplyTo).
  DifferentiatorRequest Request() const;

 private:
  DifferentiatorOptions defaults_;
  std::unique_ptr<OptionFlags> flags_;
};

}  // namespace hosmid::cli

#endif  // HOSMID_EXPERIMENTS_HOSMID_DIFFERENTIATOR_FLAGS_H_
