#ifndef HOSMID_SOLVERS_INTERNAL_CERES_LOGGING_H_
#define HOSMID_SOLVERS_INTERNAL_CERES_LOGGING_H_

// Internal to solvers/ (it includes Ceres): the Ceres side of solvers/solver_logging.h,
// for every ceres::Solve in solvers/:
//   ceres::Solver::Options options = …;
//   ApplySolverLogging(&options);
//   ceres::Solve(options, &problem, &summary);
//   ReportSolve(summary, "output-error fit, 1200 samples");

#include <string_view>

#include <ceres/solver.h>

namespace hosmid {

/// Configures glog (ConfigureSolverLogging) and sets the logging of `options` from
/// SolverVerbose(). Quiet: logging_type SILENT, minimizer_progress_to_stdout false,
/// no callback. Verbose: also logging_type SILENT and nothing on stdout, plus an
/// iteration callback that prints Ceres' progress table (iter, cost, cost_change,
/// |gradient|, |step|, tr_ratio, tr_radius, ls_iter, iter_time, total_time) on stderr.
/// Changes nothing else: the solve's result is the same either way.
void ApplySolverLogging(ceres::Solver::Options* options);

/// Verbose: "ceres: <what>" and summary.FullReport() on stderr; quiet: nothing.
void ReportSolve(const ceres::Solver::Summary& summary, std::string_view what);

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_INTERNAL_CERES_LOGGING_H_
