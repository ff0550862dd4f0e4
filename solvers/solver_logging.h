#ifndef HOSMID_SOLVERS_SOLVER_LOGGING_H_
#define HOSMID_SOLVERS_SOLVER_LOGGING_H_

// What the third-party solvers (Ceres and its glog, CVODE, NLopt) may write to stderr
// (docs/conventions.md §5: "third-party libraries stay quiet unless the user asks").
//
// Quiet (the default): nothing of theirs reaches stderr — no glog WARNING/ERROR lines
// (Ceres' "Linear solver failure", "Error in evaluating the ResidualBlock" dumps), no
// CVODE error or warning messages (the CVODE return codes still become exceptions), no
// solver reports. Only a glog FATAL line (a broken invariant inside Ceres, which aborts)
// is still printed. Verbose (`--verbose` of identify, validate and design-excitation;
// `verbose=True` in Python): glog's INFO and above, CVODE's messages, Ceres' progress
// per iteration and its full report per solve, NLopt's stage results, all on stderr.
//
// glog never writes log files (not to /tmp, not anywhere): it logs to stderr only.
// The switch is process-wide, as glog's flags are.

namespace hosmid {

/// Sets the process-wide verbosity of the solvers and (re)configures glog for it
/// (ConfigureSolverLogging). Thread-safe; meant to be set before solving.
void SetSolverVerbose(bool verbose);

/// The process-wide verbosity (false unless SetSolverVerbose(true)).
bool SolverVerbose();

/// The glog setup, done once per process (idempotent, thread-safe): InitGoogleLogging
/// unless the host already did, log to stderr only (no log files), and the minimum
/// level of SolverVerbose(). Every Ceres solve in solvers/ calls it (ApplySolverLogging
/// in solvers/internal/ceres_logging.h), so library users are quiet without doing anything.
void ConfigureSolverLogging();

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_SOLVER_LOGGING_H_
