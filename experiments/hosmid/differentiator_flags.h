#ifndef HOSMID_EXPERIMENTS_HOSMID_DIFFERENTIATOR_FLAGS_H_
#define HOSMID_EXPERIMENTS_HOSMID_DIFFERENTIATOR_FLAGS_H_

// The differentiator command-line options, shared by `hosmid differentiate` and
// `hosmid identify`: --differentiator, --order, --discretization, --lipschitz,
// --lipschitz-safety, --no-lipschitz-refinement, --lipschitz-profile, --mode, --filtering-order, --gains,
// --user-gains, --sg-window, --sg-order, --skip.

#include <CLI/CLI.hpp>

#include "core/differentiator.h"

namespace hosmid::cli {

/// Registers the flags on `command`; parsing writes into *options, which must outlive
/// the parse. Option values are checked by CLI11 where it can (names, ranges); the
/// combination is checked by DifferentiatorOptions::Validate (MakeDifferentiator).
void AddDifferentiatorFlags(CLI::App* command, DifferentiatorOptions* options);

}  // namespace hosmid::cli

#endif  // HOSMID_EXPERIMENTS_HOSMID_DIFFERENTIATOR_FLAGS_H_
