#include "experiments/support/experiment.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <thread>

#include <unistd.h>

#include <fmt/format.h>

#include "core/process_heap.h"
#include "core/recording.h"
#include "experiments/support/cluster.h"

#ifndef HOSMID_EXPERIMENT_SOURCE_DIR
#define HOSMID_EXPERIMENT_SOURCE_DIR "."
#endif
#ifndef HOSMID_CONFIGURE_GIT_REVISION
#define HOSMID_CONFIGURE_GIT_REVISION "unknown"
#endif

namespace hosmid::experiments {

void AddCommonOptions(CLI::App* app, CommonOptions* options, int default_seeds) {
  options->seeds = default_seeds;
  app->add_option("--out", options->out, "results folder (default results/<name>/)");
  app->add_flag("--quick", options->quick, "small, fast version (smoke test)");
  app->add_option("--seeds", options->seeds, "Monte Carlo seeds")->capture_default_str();
  app->add_option("--threads", options->threads, "worker threads (default: all cores)");
  app->add_option("--seed", options->base_seed, "first seed; trial i uses seed + i")
      ->capture_default_str();
  app->add_flag("--resume", options->resume,
                "reuse the trial files of an interrupted run of this configuration");
  app->add_flag("--progress", options->progress,
                "progress line on stderr even when it is not a terminal");
  options->app = app;
}

namespace {
// Every option that can change a result, as "name=value" lines: the given values, or the
// captured defaults.
std::string Configuration(const CLI::App& app) {
  std::string text;
  for (const CLI::Option* option : app.get_options()) {
    const std::string& name = option->get_single_name();  // "seeds" for --seeds
    if (name == "out" || name == "threads" || name == "resume" || name == "progress" ||
        name == "help") {
      continue;
    }
    text += name + "=";
    if (option->count() > 0) {
      for (const std::string& value : option->results()) text += value + " ";
    } else {
      text += option->get_default_str();
    }
    text += "\n";
  }
  return text;
}
}  // namespace

void FinishCommonOptions(CommonOptions* options) {
  if (options->seeds < 1) {
    throw std::invalid_argument(fmt::format("--seeds must be at least 1, got {}", options->seeds));
  }
  if (options->threads < 0) {
    throw std::invalid_argument(
        fmt::format("--threads must be at least 1, got {}", options->threads));
  }
  const Cluster& cluster = Cluster::Get();
  if (options->threads == 0) {
    options->threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()) /
                                       cluster.local_size());
  }
  if (options->out.empty()) options->out = std::filesystem::path("results") / options->name;
  options->git_revision = GitRevision();
  if (options->app != nullptr) options->configuration = Configuration(*options->app);
  if (cluster.is_root()) {
    std::filesystem::create_directories(options->out);
    if (!options->resume) std::filesystem::remove_all(options->out / "trials");
  }
}

bool IsReportingProcess() { return Cluster::Get().is_root(); }

bool ProgressEnabled(const CommonOptions& options) {
  return IsReportingProcess() && (options.progress || isatty(STDERR_FILENO) == 1);
}

void Note(std::string_view line) {
  if (IsReportingProcess()) std::cerr << line << "\n";
}

std::string GitRevision() {
  const std::string command =
      fmt::format("git -C '{}' describe --always --dirty --abbrev=40 2>/dev/null",
                  HOSMID_EXPERIMENT_SOURCE_DIR);
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  std::string text;
  if (pipe) {
    char buffer[256];
    while (std::fgets(buffer, sizeof buffer, pipe.get()) != nullptr) text += buffer;
  }
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  if (text.empty()) return std::string(HOSMID_CONFIGURE_GIT_REVISION) + " (configure time)";
  return text;
}

nlohmann::json CommonConfigJson(const CommonOptions& options) {
  const std::time_t now = std::time(nullptr);
  char date[64];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return {{"experiment", options.name},
          {"git_revision", options.git_revision},
          {"quick", options.quick},
          {"seeds", options.seeds},
          {"threads", options.threads},
          {"mpi_ranks", Cluster::Get().size()},
          {"base_seed", options.base_seed},
          {"resume", options.resume},
          {"trials", {{"computed", options.trials_computed}, {"resumed", options.trials_resumed}}},
          {"date_utc", date}};
}

Progress::Progress(std::string name, std::string label, std::size_t total, bool enabled,
                   std::size_t already_done)
    : name_(std::move(name)),
      label_(std::move(label)),
      total_(total),
      already_done_(already_done),
      enabled_(enabled),
      terminal_(isatty(STDERR_FILENO) == 1),
      done_(already_done),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

Progress::~Progress() { Finish(); }

void Progress::Advance() {
  // The last item is reported by Finish.
  if (done_.fetch_add(1) + 1 >= total_ || !enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() || finished_) return;
  if (now - last_print_ >= std::chrono::seconds(1)) {
    last_print_ = now;
    Print(false);
  }
}

void Progress::Finish() {
  std::lock_guard lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (enabled_) Print(true);
}

std::string Progress::Line(std::string_view name, std::string_view label, std::size_t done,
                           std::size_t total, std::size_t already_done, double elapsed_s,
                           bool final) {
  std::string line = fmt::format("{}: {} {}/{}", name, label, done, total);
  if (already_done > 0) line += fmt::format(" ({} resumed)", already_done);
  if (final) return line + fmt::format(" in {:.1f} s", elapsed_s);
  line += fmt::format(", {:.0f} s elapsed", elapsed_s);
  const std::size_t timed = done - std::min(done, already_done);
  if (timed > 0 && done <= total) {
    const double left = elapsed_s / static_cast<double>(timed) * static_cast<double>(total - done);
    line += fmt::format(", about {:.0f} s left", left);
  }
  return line;
}

void Progress::Print(bool final) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const std::string line = Line(name_, label_, done_.load(), total_, already_done_, elapsed, final);
  // On a terminal the line is rewritten in place (cleared to its end); in a log, one line each.
  if (terminal_) {
    std::cerr << "\r" << line << "\x1b[K" << (final ? "\n" : "") << std::flush;
  } else {
    std::cerr << line << "\n" << std::flush;
  }
}

void ParallelFor(std::size_t count, int threads, const std::function<void(std::size_t)>& body,
                 Progress* progress) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    while (true) {
      const std::size_t i = next.fetch_add(1);
      if (i >= count) return;
      {
        std::lock_guard lock(error_mutex);
        if (error) return;
      }
      try {
        body(i);
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        return;
      }
      if (progress != nullptr) progress->Advance();
    }
  };
  const int n = std::max(1, std::min<int>(threads, static_cast<int>(std::max<std::size_t>(count, 1))));
  if (n == 1) {
    worker();
  } else {
    std::vector<std::jthread> pool;
    pool.reserve(static_cast<std::size_t>(n));
    for (int t = 0; t < n; ++t) pool.emplace_back(worker);
  }
  if (error) std::rethrow_exception(error);
}

std::string Table::ToMarkdown() const {
  std::string text = "|";
  for (const std::string& h : header) text += " " + h + " |";
  text += "\n|";
  for (std::size_t i = 0; i < header.size(); ++i) text += i == 0 ? "---|" : "---:|";
  text += "\n";
  for (const auto& row : rows) {
    text += "|";
    for (const std::string& cell : row) text += " " + cell + " |";
    text += "\n";
  }
  return text;
}

namespace {
std::string CsvCell(const std::string& cell) {
  if (cell.find_first_of(",\"\n") == std::string::npos) return cell;
  std::string quoted = "\"";
  for (char c : cell) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}
}  // namespace

std::string Table::ToCsv() const {
  std::string text;
  auto append_line = [&text](const std::vector<std::string>& cells) {
    for (std::size_t i = 0; i < cells.size(); ++i) {
      if (i > 0) text.push_back(',');
      text.append(CsvCell(cells[i]));
    }
    text.push_back('\n');
  };
  append_line(header);
  for (const auto& row : rows) append_line(row);
  return text;
}

void WriteText(const std::filesystem::path& path, const std::string& text) {
  if (IsReportingProcess()) WriteFileAtomically(path, text);
}

void WriteColumns(const std::filesystem::path& path, const std::vector<std::string>& names,
                  const std::vector<const std::vector<double>*>& columns) {
  if (IsReportingProcess()) WriteCsvColumns(path, names, columns);
}

void WriteJson(const std::filesystem::path& path, const nlohmann::json& json) {
  // NaN is not JSON: it is written as null by nlohmann::json.
  WriteText(path, json.dump(2) + "\n");
}

std::string FormatNumber(double value, int significant) {
  if (!std::isfinite(value)) return "n/a";
  return fmt::format("{:.{}g}", value, significant);
}

std::string FormatPercent(double relative) {
  if (!std::isfinite(relative)) return "n/a";
  const double percent = 100.0 * relative;
  if (percent == 0.0) return "0%";
  if (percent != 0.0 && std::abs(percent) < 1e-3) return fmt::format("{:.2e}%", percent);
  if (std::abs(percent) >= 100.0) return fmt::format("{:.0f}%", percent);
  return fmt::format("{:.3g}%", percent);
}

bool RunGnuplot(const std::filesystem::path& dir, const std::string& stem, const std::string& script) {
  if (!IsReportingProcess()) return true;
  WriteText(dir / (stem + ".gp"), script);
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) {
    std::cerr << fmt::format("warning: gnuplot not found, {}.png not drawn\n", stem);
    return false;
  }
  const std::string command =
      fmt::format("cd '{}' && gnuplot '{}.gp' 2> '{}.gp.log'", dir.string(), stem, stem);
  if (std::system(command.c_str()) != 0) {
    std::cerr << fmt::format("warning: gnuplot failed on {}/{}.gp (see {}.gp.log)\n",
                             dir.string(), stem, stem);
    return false;
  }
  std::filesystem::remove(dir / (stem + ".gp.log"));
  return true;
}

std::string GnuplotPreamble(const std::string& stem, int width, int height) {
  return fmt::format(
      "set terminal pngcairo size {},{} enhanced font 'Sans,11' linewidth 1.5\n"
      "set output '{}.png'\n"
      "set datafile separator ','\n"
      "set grid lc rgb '#d0d0d0'\n"
      "set key box opaque\n",
      width, height, stem);
}

void Verdict::Check(std::string description, bool passed, std::string measured) {
  items_.push_back({std::move(description), passed, std::move(measured)});
}

bool Verdict::passed() const {
  return std::all_of(items_.begin(), items_.end(), [](const Item& i) { return i.passed; });
}

nlohmann::json Verdict::ToJson() const {
  nlohmann::json checks = nlohmann::json::array();
  for (const Item& i : items_) {
    checks.push_back({{"criterion", i.description}, {"passed", i.passed}, {"measured", i.measured}});
  }
  return {{"passed", passed()}, {"checks", checks}};
}

std::string Verdict::ToMarkdown() const {
  std::string text = fmt::format("**{}**\n\n", passed() ? "PASS" : "FAIL");
  for (const Item& i : items_) {
    text += fmt::format("- [{}] {} — measured {}\n", i.passed ? "x" : " ", i.description, i.measured);
  }
  return text;
}

void Verdict::Print(std::string_view experiment) const {
  for (const Item& i : items_) {
    std::cout << fmt::format("  {} {} (measured {})\n", i.passed ? "ok  " : "FAIL", i.description,
                             i.measured);
  }
  std::cout << fmt::format("{}: {}\n", experiment, passed() ? "PASS" : "FAIL");
}

int FinishExperiment(const CommonOptions& common, nlohmann::json json, const Verdict& verdict,
                     const std::string& markdown) {
  if (!IsReportingProcess()) return 0;
  json["verdict"] = verdict.ToJson();
  WriteJson(common.out / "results.json", json);
  std::cout << markdown.substr(0, markdown.find("## Pass criterion"));
  verdict.Print(common.name);
  std::cout << "results in " << common.out.string() << "\n";
  return 0;
}

int RunMain(std::string_view name, const std::function<int()>& body) {
  PrepareProcessHeap();  // before MPI's and the workers' threads
  Cluster::Start();
  const Cluster& cluster = Cluster::Get();
  // "exp_x (rank 3 of 8)" in a job of several ranks: the error may be on one rank only.
  const std::string who = cluster.size() > 1
                              ? fmt::format("{} (rank {} of {})", name, cluster.rank(), cluster.size())
                              : std::string(name);
  int code = 0;
  try {
    code = body();
  } catch (const std::invalid_argument& e) {
    std::cerr << who + ": " + e.what() + "\n";  // one write: ranks' lines do not interleave
    code = 2;
  } catch (const std::exception& e) {
    std::cerr << who + ": error: " + e.what() + "\n";
    code = 1;
  }
  // One rank failing must not leave the others waiting for its trials.
  if (code != 0 && cluster.size() > 1) Cluster::Abort(code);
  Cluster::Stop();
  return code;
}

}  // namespace hosmid::experiments
