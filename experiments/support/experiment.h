#ifndef HOSMID_EXPERIMENTS_SUPPORT_EXPERIMENT_H_
#define HOSMID_EXPERIMENTS_SUPPORT_EXPERIMENT_H_

// The common contract of every experiments/exp_*.cc binary:
//   --out DIR      results folder (default results/<name>/)
//   --quick        a small, fast version for smoke tests (well under a minute)
//   --seeds N      Monte Carlo seeds
//   --threads N    worker threads (default: all cores); results do not depend on it
// and the shared output machinery: JSON (config, git revision, results), CSV (the data
// behind every table and plot), Markdown tables, gnuplot PNGs, a progress line on stderr,
// and the PASS/FAIL verdict of the experiment's stated criterion.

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
  int threads = 0;                 // 0 = std::thread::hardware_concurrency()
  std::uint64_t base_seed = 1;     // seed of trial i is base_seed + i
  std::string git_revision;        // GitRevision() when the run started
};

/// Adds --out, --quick, --seeds, --threads, --seed to `app`; `options` receives them with
/// `default_seeds` as the default of --seeds. Call FinishCommonOptions after parsing.
void AddCommonOptions(CLI::App* app, CommonOptions* options, int default_seeds);

/// Resolves the defaults (out = results/<name>/, threads = all cores), records the git
/// revision at the start of the run, validates
/// (seeds ≥ 1, threads ≥ 1; std::invalid_argument otherwise) and creates the folder.
void FinishCommonOptions(CommonOptions* options);

/// The git revision of the source tree at run time (`git describe --always --dirty`),
/// or the one baked in at configure time when git is unavailable.
std::string GitRevision();

/// {"experiment", "git_revision", "quick", "seeds", "threads", "base_seed", "date_utc"}.
nlohmann::json CommonConfigJson(const CommonOptions& options);

/// One line on stderr, rewritten in place at most every 0.5 s: "name: label k/n (t s)".
class Progress {
 public:
  Progress(std::string name, std::string label, std::size_t total);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  /// One more item done (thread-safe).
  void Advance();
  /// Ends the line (also done by the destructor).
  void Finish();

 private:
  void Print(bool final);
  std::string name_, label_;
  std::size_t total_;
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

/// Writes text atomically (core/recording.h WriteFileAtomically) and logs the path.
void WriteText(const std::filesystem::path& path, const std::string& text);
void WriteJson(const std::filesystem::path& path, const nlohmann::json& json);

/// "%.3g"-style short numbers for tables; NaN → "n/a".
std::string FormatNumber(double value, int significant = 3);
/// A relative error as a percentage with 3 significant digits, e.g. "0.0231%"; NaN → "n/a".
std::string FormatPercent(double relative);

/// Writes `script` to dir/<stem>.gp and runs gnuplot on it in `dir`. Returns false (with a
/// warning on stderr, not an error) when gnuplot is missing or fails.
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
/// every check, PASS/FAIL and where the results are. Returns the exit code (0).
int FinishExperiment(const CommonOptions& common, nlohmann::json json, const Verdict& verdict,
                     const std::string& markdown);

/// Runs `body` and turns std::invalid_argument into one stderr line and exit code 2, and
/// any other exception into one stderr line and exit code 1.
int RunMain(std::string_view name, const std::function<int()>& body);

}  // namespace hosmid::experiments

#endif  // HOSMID_EXPERIMENTS_SUPPORT_EXPERIMENT_H_
