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

#include <fmt/format.h>

#include "core/recording.h"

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
}

void FinishCommonOptions(CommonOptions* options) {
  if (options->seeds < 1) {
    throw std::invalid_argument(fmt::format("--seeds must be at least 1, got {}", options->seeds));
  }
  if (options->threads < 0) {
    throw std::invalid_argument(
        fmt::format("--threads must be at least 1, got {}", options->threads));
  }
  if (options->threads == 0) {
    options->threads = std::max(1u, std::thread::hardware_concurrency());
  }
  if (options->out.empty()) options->out = std::filesystem::path("results") / options->name;
  options->git_revision = GitRevision();
  std::filesystem::create_directories(options->out);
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
  return {{"experiment", options.name}, {"git_revision", options.git_revision},
          {"quick", options.quick},     {"seeds", options.seeds},
          {"threads", options.threads}, {"base_seed", options.base_seed},
          {"date_utc", date}};
}

Progress::Progress(std::string name, std::string label, std::size_t total)
    : name_(std::move(name)),
      label_(std::move(label)),
      total_(total),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

Progress::~Progress() { Finish(); }

void Progress::Advance() {
  done_.fetch_add(1);
  const auto now = std::chrono::steady_clock::now();
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() || finished_) return;
  if (now - last_print_ >= std::chrono::milliseconds(500)) {
    last_print_ = now;
    Print(false);
  }
}

void Progress::Finish() {
  std::lock_guard lock(mutex_);
  if (finished_) return;
  finished_ = true;
  Print(true);
}

void Progress::Print(bool final) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::cerr << fmt::format("\r{}: {} {}/{} ({:.1f} s){}", name_, label_, done_.load(), total_,
                           elapsed, final ? "\n" : "")
            << std::flush;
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
  WriteFileAtomically(path, text);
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
  json["verdict"] = verdict.ToJson();
  WriteJson(common.out / "results.json", json);
  std::cout << markdown.substr(0, markdown.find("## Pass criterion"));
  verdict.Print(common.name);
  std::cout << "results in " << common.out.string() << "\n";
  return 0;
}

int RunMain(std::string_view name, const std::function<int()>& body) {
  try {
    return body();
  } catch (const std::invalid_argument& e) {
    std::cerr << name << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << name << ": error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace hosmid::experiments
