#ifndef HOSMID_EXPERIMENTS_SUPPORT_EXPERIMENT_H_
#define HOSMID_EXPERIMENTS_SUPPORT_EXPERIMENT_H_

// The common contract of every experiments/exp_*.cc binary:
//   --out DIR      results folder (default results/<name>/)
//   --quick        a small, fast version for smoke tests (well under a minute)
//   --seeds N      Monte Carlo seeds
//   --threads N    worker threads per rank (default: the cores of the machine divided
//                  by the ranks on it); results do not depend on it
//   --resume       reuse the trial files of an interrupted run of the same configuration
//   --progress     the progress line on stderr even when it is not a terminal
// under `mpirun -np N` too (experiments/support/trials.h: trials dealt to ranks and
// threads, gathered on rank 0), and the shared output machinery: JSON (config, git
// revision, results), CSV (the data behind every table and plot), Markdown tables,
// gnuplot PNGs, a progress line on stderr, and the PASS/FAIL verdict of the experiment's
// stated criterion. Only rank 0 writes files and prints the report.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstddef>
#include <exception>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

namespace hosmid::experiments {

struct CommonOptions {
  std::string name;                // experiment name, e.g. "exp_paper_tables"
  std::filesystem::path out;       // results folder
  bool quick = false;              // smoke-test size
  int seeds = 1;                   // Monte Carlo seeds
  int threads = 0;                 // per rank; 0 = the machine's cores / ranks on it
  std::uint64_t base_seed = 1;     // seed of trial i is base_seed + i
  bool resume = false;             // reuse <out>/trials/ of an interrupted run
  bool progress = false;           // progress line even when stderr is not a terminal
  std::string git_revision;        // GitRevision() when the run started
  const CLI::App* app = nullptr;   // set by AddCommonOptions: its options key the trial files
  std::string configuration;       // every option but --out/--threads/--resume/--progress
  // Trials of this run so far, over every RunTrials stage (trials.h): computed here and
  // read back by --resume. Written into results.json by CommonConfigJson.
  mutable std::size_t trials_computed = 0;
  mutable std::size_t trials_resumed = 0;
};

/// Adds --out, --quick, --seeds, --threads, --seed, --resume, --progress to `app`;
/// `options` receives them with `default_seeds` as the default of --seeds. Call
/// FinishCommonOptions after parsing.
void AddCommonOptions(CLI::App* app, CommonOptions* options, int default_seeds);

/// Resolves the defaults (out = results/<name>/, threads = the cores / the ranks on this
/// machine), records the git revision at the start of the run and the configuration,
/// validates (seeds ≥ 1, threads ≥ 1; std::invalid_argument otherwise), and on rank 0
/// creates the folder and, without --resume, removes <out>/trials/.
void FinishCommonOptions(CommonOptions* options);

/// True on the process that writes files and prints: rank 0 of an MPI job, or the only
/// process.
bool IsReportingProcess();
/// Whether the progress line is shown: on the reporting process, when stderr is a
/// terminal or --progress was given.
bool ProgressEnabled(const CommonOptions& options);
/// One line on stderr from the reporting process.
void Note(std::string_view line);

/// The git revision of the source tree at run time (`git describe --always --dirty`),
/// or the one baked in at configure time when git is unavailable.
std::string GitRevision();

/// {"experiment", "git_revision", "quick", "seeds", "threads", "mpi_ranks", "base_seed",
///  "resume", "trials": {"computed", "resumed"}, "date_utc"}.
nlohmann::json CommonConfigJson(const CommonOptions& options);

/// The progress line on stderr: "name: label k/n, t s elapsed, about r s left", at most
/// once a second — rewritten in place on a terminal, one line per update otherwise.
/// The estimate of the time left is the mean time of the items done here so far (items
/// counted as already done, e.g. resumed trials, excluded) times the items left.
class Progress {
 public:
  /// `enabled` false: silent. `already_done` of the `total` items count as done.
  Progress(std::string name, std::string label, std::size_t total, bool enabled,
           std::size_t already_done = 0);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  /// One more item done (thread-safe).
  void Advance();
  /// Ends the line (also done by the destructor).
  void Finish();
  /// The text of the line for `done` of `total` items after `elapsed_s` (`already_done`
  /// of them not timed here).
  static std::string Line(std::string_view name, std::string_view label, std::size_t done,
                          std::size_t total, std::size_t already_done, double elapsed_s,
                          bool final);

 private:
  void Print(bool final);
  std::string name_, label_;
  std::size_t total_, already_done_;
  bool enabled_, terminal_;
  std::atomic<std::size_t> done_{0};
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_, last_print_;
  bool finished_ = false;
};

/// Runs body(i) for i = 0 … count−1 on `threads` worker threads (dynamic scheduling).
/// body must write only its own slot of any shared output, so results are identical
/// whatever the thread count. The first exception thrown by a body is rethrown here
/// after all workers stopped. `progress`, if given, advances once per item.
void ParallelFor(std::size_t count, int threads, const std::function<void(std::size_t)>& body,
                 Progress* progress = nullptr);

/// A Markdown / CSV table of text cells.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string ToMarkdown() const;
  std::string ToCsv() const;
};

/// Writes text atomically (core/recording.h WriteFileAtomically) on the reporting
/// process; nothing elsewhere. Likewise WriteJson and WriteColumns
/// (core/recording.h WriteCsvColumns).
void WriteText(const std::filesystem::path& path, const std::string& text);
void WriteJson(const std::filesystem::path& path, const nlohmann::json& json);
void WriteColumns(const std::filesystem::path& path, const std::vector<std::string>& names,
                  const std::vector<const std::vector<double>*>& columns);

/// "%.3g"-style short numbers for tables; NaN → "n/a".
std::string FormatNumber(double value, int significant = 3);
/// A relative error as a percentage with 3 significant digits, e.g. "0.0231%"; NaN → "n/a".
std::string FormatPercent(double relative);

/// Writes `script` to dir/<stem>.gp and runs gnuplot on it in `dir` (on the reporting
/// process; elsewhere returns true). Returns false (with a warning on stderr, not an
/// error) when gnuplot is missing or fails.
bool RunGnuplot(const std::filesystem::path& dir, const std::string& stem, const std::string& script);

/// The gnuplot preamble: pngcairo terminal of the given size writing <stem>.png, fonts,
/// grid, key placement.
std::string GnuplotPreamble(const std::string& stem, int width = 1000, int height = 620);

/// The pass criterion's checks and the verdict.
class Verdict {
 public:
  /// Records one check: its description, whether it passed, and the measured figure.
  void Check(std::string description, bool passed, std::string measured);
  bool passed() const;
  nlohmann::json ToJson() const;
  std::string ToMarkdown() const;
  /// Prints every check and "PASS"/"FAIL" to stdout.
  void Print(std::string_view experiment) const;

 private:
  struct Item {
    std::string description;
    bool passed;
    std::string measured;
  };
  std::vector<Item> items_;
};

/// The common end of every experiment: adds the verdict to `json` and writes it to
/// <out>/results.json, prints `markdown` up to its "## Pass criterion" section, then
/// every check, PASS/FAIL and where the results are (on the reporting process only).
/// Returns the exit code (0).
int FinishExperiment(const CommonOptions& common, nlohmann::json json, const Verdict& verdict,
                     const std::string& markdown);

/// Joins the MPI job when launched by mpirun (experiments/support/cluster.h), runs `body`
/// and turns std::invalid_argument into one stderr line and exit code 2, and any other
/// exception into one stderr line and exit code 1; in a job of several ranks an error on
/// any rank ends them all (MPI_Abort) with that code.
int RunMain(std::string_view name, const std::function<int()>& body);

}  // namespace hosmid::experiments

#endif  // HOSMID_EXPERIMENTS_SUPPORT_EXPERIMENT_H_
