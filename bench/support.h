#ifndef HOSMID_BENCH_SUPPORT_H_
#define HOSMID_BENCH_SUPPORT_H_

// Shared pieces of the bench/bench_*.cc binaries (header-only: every bench_*.cc is its
// own executable, see bench/CMakeLists.txt):
//
//  - BenchmarkMain: the main() of every binary. It decides between the full argument
//    ranges and a reduced "smoke" set, registers the benchmarks with the matching
//    ranges, adds the build to the JSON context, and runs Google Benchmark.
//    Smoke mode is on when --benchmark_min_time is below 0.01 s (the ctest smoke run of
//    cmake/HosmidHelpers.cmake passes 0.001) or when HOSMID_BENCH_SMOKE is set to a
//    value other than "0"; HOSMID_BENCH_SMOKE=0 forces the full set.
//  - ReferenceSimulation: the simulated reference records (paper gyroscope, SPEC §4
//    multisine, fixed seeds), cached per process so setup is paid once.
//  - Relative-error counters err_h … err_k4, err_max for the accuracy benchmarks.
//  - Peak resident-set measurement for the memory figures, of a child process (wait4's
//    ru_maxrss): this binary re-run with HOSMID_BENCH_CHILD=<task>, or the hosmid CLI.

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <spawn.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <vector>

#include <benchmark/benchmark.h>
#include "core/dynamics.h"
#include "core/excitation.h"
#include "core/parameters.h"
#include "core/recording.h"
#include "solvers/simulator.h"

extern char** environ;

namespace hosmid::bench {

/// What the registration functions of a binary may depend on.
struct BenchConfig {
  // Reduced argument ranges (ctest smoke run): every benchmark still runs once.
  bool smoke = false;
};

/// Smoke mode from the command line and the environment (see the header comment).
inline bool DetectSmokeMode(int argc, char** argv) {
  if (const char* env = std::getenv("HOSMID_BENCH_SMOKE"); env != nullptr && *env != '\0') {
    return std::string_view(env) != "0";
  }
  constexpr std::string_view kFlag = "--benchmark_min_time=";
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg(argv[i]);
    if (arg.substr(0, kFlag.size()) == kFlag) {
      // Accepts "0.001" and the newer "0.001s" spelling; an iteration count ("10x")
      // is not a time and leaves the full set.
      std::string value(arg.substr(kFlag.size()));
      if (!value.empty() && value.back() == 'x') return false;
      if (!value.empty() && value.back() == 's') value.pop_back();
      char* end = nullptr;
      const double seconds = std::strtod(value.c_str(), &end);
      if (end != value.c_str() && seconds < 0.01) return true;
    }
  }
  return false;
}

/// A task run instead of the benchmarks when the binary is started with
/// HOSMID_BENCH_CHILD=<task> (see RunSelfMeasuringPeak); returns the exit code.
using ChildTask = int (*)(std::string_view task);

/// The main() of every bench binary: registers through `register_all` with the ranges
/// of the detected mode, then runs the benchmarks selected on the command line. With
/// HOSMID_BENCH_CHILD set, runs child(task) instead and returns its code.
inline int BenchmarkMain(int argc, char** argv, void (*register_all)(const BenchConfig&),
                         ChildTask child = nullptr) {
  if (const char* task = std::getenv("HOSMID_BENCH_CHILD"); task != nullptr && child != nullptr) {
    return child(task);
  }
  BenchConfig config;
  config.smoke = DetectSmokeMode(argc, argv);
  benchmark::AddCustomContext("hosmid_mode", config.smoke ? "smoke" : "full");
  benchmark::AddCustomContext("hosmid_compiler", __VERSION__);
#ifdef NDEBUG
  benchmark::AddCustomContext("hosmid_assertions", "off (NDEBUG)");
#else
  benchmark::AddCustomContext("hosmid_assertions", "on");
#endif
  register_all(config);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

/// Keeps `value` observable by the optimizer. Never call benchmark::DoNotOptimize on a
/// scalar lvalue here: with GCC 12 and Google Benchmark 1.7.1 its "+m,r" constraint can
/// hand back garbage for a double held in an SSE register (google/benchmark#903; seen in
/// this project as h = 6.9e-310 read back from a Summary). Passing the address is safe.
template <typename T>
inline void KeepAlive(const T& value) {
  benchmark::DoNotOptimize(&value);
  benchmark::ClobberMemory();
}

// ---------------------------------------------------------------------------------
// Reference problems.

/// The SPEC §4 sample rate and record length.
inline constexpr double kRateHz = 3000.0;
inline constexpr double kDurationS = 10.0;
/// SPEC §4: equation-error regressions skip the fade-in.
inline constexpr double kSkipS = 2.5;

/// Duration (s) of a record of `samples` samples at kRateHz (both ends included).
inline double DurationForSamples(std::int64_t samples) {
  return static_cast<double>(samples - 1) / kRateHz;
}

/// The paper's gyroscope under the SPEC §4 multisine, simulated by CVODE for
/// duration_s at kRateHz with noise 1σ = sigma_rad (seed `seed`), cached: the same
/// arguments return the same object for the life of the process.
inline const SimulationResult& ReferenceSimulation(double duration_s, double sigma_rad = 0.0,
                                                   std::uint64_t seed = 1) {
  using Key = std::tuple<double, double, std::uint64_t>;
  static std::map<Key, std::unique_ptr<SimulationResult>> cache;
  const Key key{duration_s, sigma_rad, seed};
  auto it = cache.find(key);
  if (it == cache.end()) {
    const std::vector<double> t = UniformTimeGrid(duration_s, kRateHz);
    SimulationOptions options;
    options.noise_sigma_rad = sigma_rad;
    options.seed = seed;
    auto result = std::make_unique<SimulationResult>(
        Simulate(Parameters::Paper(), MultisineExcitation(t), options));
    it = cache.emplace(key, std::move(result)).first;
  }
  return *it->second;
}

/// Samples of the 2.5 s multisine fade-in, skipped by ReferenceSlice.
inline constexpr std::int64_t kFadeInSamples = 7'500;

/// `samples` consecutive samples of the reference gyroscope (as ReferenceSimulation)
/// starting after the fade-in: a record that does not start at rest (SPEC §5) and is
/// excited throughout, for the scaling benchmarks. Cached like ReferenceSimulation.
inline const SimulationResult& ReferenceSlice(std::int64_t samples, double sigma_rad = 0.0,
                                              std::uint64_t seed = 1) {
  using Key = std::tuple<std::int64_t, double, std::uint64_t>;
  static std::map<Key, std::unique_ptr<SimulationResult>> cache;
  const Key key{samples, sigma_rad, seed};
  auto it = cache.find(key);
  if (it == cache.end()) {
    const SimulationResult full = [&] {
      const std::vector<double> t = UniformTimeGrid(DurationForSamples(samples + kFadeInSamples), kRateHz);
      SimulationOptions options;
      options.noise_sigma_rad = sigma_rad;
      options.seed = seed;
      return Simulate(Parameters::Paper(), MultisineExcitation(t), options);
    }();
    const auto begin = static_cast<std::ptrdiff_t>(kFadeInSamples);
    const auto end = begin + static_cast<std::ptrdiff_t>(samples);
    auto slice = [&](const auto& v) {
      return std::decay_t<decltype(v)>(v.begin() + begin, v.begin() + end);
    };
    auto result = std::make_unique<SimulationResult>();
    result->recording.t = slice(full.recording.t);
    result->recording.theta = slice(full.recording.theta);
    result->recording.psi = slice(full.recording.psi);
    result->recording.tau1 = slice(full.recording.tau1);
    result->recording.tau2 = slice(full.recording.tau2);
    result->states = slice(full.states);
    result->accelerations = slice(full.accelerations);
    it = cache.emplace(key, std::move(result)).first;
  }
  return *it->second;
}

/// [τ1, τ2] per sample of a recording (held over [t_k, t_{k+1}), SPEC §1).
inline std::vector<Eigen::Vector2d> TorqueSamples(const Recording& recording) {
  std::vector<Eigen::Vector2d> torque(recording.size());
  for (std::size_t k = 0; k < recording.size(); ++k) {
    torque[k] = {recording.tau1[k], recording.tau2[k]};
  }
  return torque;
}

// ---------------------------------------------------------------------------------
// Accuracy counters.

/// err_<name> = |p̂ − p| / |p| for the seven parameters and err_max their maximum
/// (dimensionless; 1e-2 = 1 %). A non-finite estimate gives +∞.
inline void SetRelativeErrorCounters(benchmark::State& state, const Parameters& estimated,
                                     const Parameters& truth) {
  const ParameterVector p = ToVector(estimated);
  const ParameterVector q = ToVector(truth);
  double worst = 0.0;
  for (int i = 0; i < 7; ++i) {
    double error = std::abs(p[i] - q[i]) / std::abs(q[i]);
    if (!std::isfinite(error)) error = std::numeric_limits<double>::infinity();
    state.counters["err_" + std::string(kParameterNames[i])] = error;
    worst = std::max(worst, error);
  }
  state.counters["err_max"] = worst;
}

// ---------------------------------------------------------------------------------
// Memory.

/// Runs `arguments` (argv[0] = the program path) as a child with stdout and stderr
/// discarded and `extra_environment` ("NAME=value") added to this process's; returns
/// its exit status (or −1 if it could not be started or did not exit) and its peak
/// resident set in bytes (wait4's ru_maxrss) in *peak_bytes.
inline int RunChildMeasuringPeak(const std::vector<std::string>& arguments, double* peak_bytes,
                                 const std::vector<std::string>& extra_environment = {}) {
  std::vector<char*> argv;
  for (const std::string& a : arguments) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::vector<std::string> environment_strings;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string_view entry(*e);
    bool overridden = false;
    for (const std::string& extra : extra_environment) {
      const std::size_t name_end = extra.find('=');
      overridden |= entry.substr(0, name_end + 1) == std::string_view(extra).substr(0, name_end + 1);
    }
    if (!overridden) environment_strings.emplace_back(entry);
  }
  for (const std::string& extra : extra_environment) environment_strings.push_back(extra);
  std::vector<char*> envp;
  for (std::string& e : environment_strings) envp.push_back(e.data());
  envp.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return -1;
  int status = 0;
  rusage usage{};
  if (wait4(pid, &status, 0, &usage) != pid) return -1;
  *peak_bytes = 1024.0 * static_cast<double>(usage.ru_maxrss);  // ru_maxrss is in KiB
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// Runs this binary again as a child with HOSMID_BENCH_CHILD=task (so BenchmarkMain
/// runs its ChildTask in a fresh process, whose peak is not inflated by what earlier
/// benchmarks left allocated); returns its exit status and peak resident set in bytes.
inline int RunSelfMeasuringPeak(std::string_view task, double* peak_bytes) {
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) return -1;
  return RunChildMeasuringPeak({self.string()}, peak_bytes,
                               {"HOSMID_BENCH_CHILD=" + std::string(task)});
}

/// The folder of the running binary (build/bin/), where the hosmid CLI lives too.
inline std::filesystem::path BinaryFolder() {
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::filesystem::current_path() : self.parent_path();
}

}  // namespace hosmid::bench

#endif  // HOSMID_BENCH_SUPPORT_H_
