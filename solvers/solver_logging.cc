#include "solvers/solver_logging.h"

#include <atomic>
#include <mutex>

#include <glog/logging.h>

namespace hosmid {
namespace {

std::atomic<bool> verbose_solvers{false};
std::once_flag glog_initialized;
std::mutex glog_flags;  // serializes the writes of glog's flags and of verbose_solvers

// glog 0.6 (Debian 12, what Ceres 2.1 logs through): with logtostderr every message at or
// above minloglevel goes to stderr and none to a log file (LogMessage::SendToLog);
// stderrthreshold only matters when logging to files, set alike for a host that turns
// files back on. Quiet: FATAL only (a Ceres CHECK failure, which aborts the process).
// Caller holds glog_flags.
void ApplyGlogFlags(bool verbose) {
  FLAGS_logtostderr = true;
  FLAGS_logtostdout = false;
  FLAGS_alsologtostderr = false;
  const int level = verbose ? google::GLOG_INFO : google::GLOG_FATAL;
  FLAGS_minloglevel = level;
  FLAGS_stderrthreshold = level;
}

}  // namespace

void ConfigureSolverLogging() {
  std::call_once(glog_initialized, [] {
    const std::lock_guard<std::mutex> lock(glog_flags);
    // The flags first: glog opens no file when it is initialized with logtostderr set.
    ApplyGlogFlags(verbose_solvers.load());
    // A host that initialized glog itself (an embedding program, another Python module)
    // keeps its own setup; InitGoogleLogging twice would abort. glog keeps the pointer:
    // a string literal.
    if (!google::IsGoogleLoggingInitialized()) google::InitGoogleLogging("hosmid");
  });
}

void SetSolverVerbose(bool verbose) {
  ConfigureSolverLogging();
  const std::lock_guard<std::mutex> lock(glog_flags);
  verbose_solvers.store(verbose);
  ApplyGlogFlags(verbose);
}

bool SolverVerbose() { return verbose_solvers.load(); }

}  // namespace hosmid
