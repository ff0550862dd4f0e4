#include "solvers/internal/ceres_logging.h"

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <ceres/iteration_callback.h>
#include <fmt/format.h>

#include "solvers/solver_logging.h"

namespace hosmid {
namespace {

// Ceres' own per-iteration table of the trust-region minimizer (the one it prints with
// minimizer_progress_to_stdout), on stderr instead, so that stdout keeps hosmid's output.
class StderrProgress final : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    std::string line;
    if (s.iteration == 0) {
      line = "iter      cost      cost_change  |gradient|   |step|    tr_ratio  tr_radius  ls_iter  "
             "iter_time  total_time\n";
    }
    line += fmt::format("{: 4d} {: 8e}   {: 3.2e}   {: 3.2e}  {: 3.2e}  {: 3.2e} {: 3.2e}     {: 4d}   "
                        "{: 3.2e}   {: 3.2e}\n",
                        s.iteration, s.cost, s.cost_change, s.gradient_max_norm, s.step_norm,
                        s.relative_decrease, s.trust_region_radius, s.linear_solver_iterations,
                        s.iteration_time_in_seconds, s.cumulative_time_in_seconds);
    std::fputs(line.c_str(), stderr);
    return ceres::SOLVER_CONTINUE;
  }
};

// Stateless, so one instance serves every solve (and every thread).
StderrProgress* Progress() {
  static StderrProgress progress;
  return &progress;
}

}  // namespace

void ApplySolverLogging(ceres::Solver::Options* options) {
  ConfigureSolverLogging();
  // PER_MINIMIZER_ITERATION without minimizer_progress_to_stdout would go to glog's
  // VLOG(1), which FLAGS_v = 0 drops: the callback prints the table instead.
  options->logging_type = ceres::SILENT;
  options->minimizer_progress_to_stdout = false;
  std::vector<ceres::IterationCallback*>& callbacks = options->callbacks;
  callbacks.erase(std::remove(callbacks.begin(), callbacks.end(), Progress()), callbacks.end());
  if (SolverVerbose()) callbacks.push_back(Progress());
}

void ReportSolve(const ceres::Solver::Summary& summary, std::string_view what) {
  if (!SolverVerbose()) return;
  const std::string text = fmt::format("ceres: {}\n{}\n", what, summary.FullReport());
  std::fputs(text.c_str(), stderr);
}

}  // namespace hosmid
