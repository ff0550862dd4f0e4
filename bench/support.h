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
//  - ReferenceSimulation: the simulated reference records (paper gyroscope, docs/conventions.md §4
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
#include <fstream>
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
#include "core/process_heap.h"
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

inline int RunSpawner(int argc, char** argv, const std::string& result_path);

/// A task run instead of the benchmarks when the binary is started with
/// HOSMID_BENCH_CHILD=<task> (see RunSelfMeasuringPeak); returns the exit code.
using ChildTask = int (*)(std::string_view task);

/// The main() of every bench binary: registers through `register_all` with the ranges
/// of the detected mode, then runs the benchmarks selected on the command line. With
/// HOSMID_BENCH_CHILD set, runs child(task) instead and returns its code; with
/// HOSMID_BENCH_SPAWN_RESULT set, acts as the spawner of RunChildMeasuringPeak.
inline int BenchmarkMain(int argc, char** argv, void (*register_all)(const BenchConfig&),
                         ChildTask child = nullptr) {
  PrepareProcessHeap();
  if (const char* result = std::getenv("HOSMID_BENCH_SPAWN_RESULT"); result != nullptr) {
    return RunSpawner(argc, argv, result);
  }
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

/// The docs/conventions.md §4 sample rate and record length.
inline constexpr double kRateHz = 3000.0;
inline constexpr double kDurationS = 10.0;
/// docs/conventions.md §4: equation-error regressions skip the fade-in.
inline constexpr double kSkipS = 2.5;

/// Duration (s) of a record of `samples` samples at kRateHz (both ends included).
inline double DurationForSamples(std::int64_t samples) {
  return static_cast<double>(samples - 1) / kRateHz;
}

/// The paper's gyroscope under the docs/conventions.md §4 multisine, simulated by CVODE for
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
/// starting after the fade-in: a record that does not start at rest (docs/conventions.md §5) and is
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

/// [τ1, τ2] per sample of a recording (held over [t_k, t_{k+1}), docs/conventions.md §1).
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

/// Spawns `arguments` (argv[0] = the program path) with stdout and stderr discarded and
/// the environment `environment` ("NAME=value" each), waits for it; returns its exit
/// status (or −1 if it could not be started or did not exit) and its wait4 ru_maxrss
/// in bytes in *peak_bytes.
inline int SpawnAndWait(const std::vector<std::string>& arguments,
                        const std::vector<std::string>& environment, double* peak_bytes) {
  std::vector<char*> argv;
  for (const std::string& a : arguments) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::vector<char*> envp;
  for (const std::string& e : environment) envp.push_back(const_cast<char*>(e.c_str()));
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

/// This process's environment without the variables named in `drop` (names with '='),
/// plus `extra` ("NAME=value").
inline std::vector<std::string> Environment(const std::vector<std::string>& drop,
                                            const std::vector<std::string>& extra) {
  std::vector<std::string> environment;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string_view entry(*e);
    bool dropped = false;
    for (const std::string& name : drop) dropped |= entry.substr(0, name.size()) == name;
    if (!dropped) environment.emplace_back(entry);
  }
  environment.insert(environment.end(), extra.begin(), extra.end());
  return environment;
}

/// The running binary's path ("" if unknown).
inline std::string SelfPath() {
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::string() : self.string();
}

inline constexpr std::string_view kSpawnResultVariable = "HOSMID_BENCH_SPAWN_RESULT=";

/// Runs `arguments` as a grandchild with `extra_environment` added, and returns its exit
/// status and its own peak resident set in bytes.
///
/// Why a grandchild: Linux charges a child's ru_maxrss with the peak of the memory image
/// it had before exec — for posix_spawn (vfork) or fork, the parent's. A benchmark
/// process that has allocated 800 MB would report 800 MB for every child. So this binary
/// is first re-executed as a small "spawner" (see BenchmarkMain), which starts the real
/// command from its own fresh image of a few MB, and passes back the status and
/// ru_maxrss through a file.
inline int RunChildMeasuringPeak(const std::vector<std::string>& arguments, double* peak_bytes,
                                 const std::vector<std::string>& extra_environment = {}) {
  const std::string self = SelfPath();
  if (self.empty()) return -1;
  const std::filesystem::path result_path =
      std::filesystem::temp_directory_path() /
      ("hosmid_bench_spawn_" + std::to_string(getpid()) + ".txt");
  std::vector<std::string> spawner_arguments = {self};
  spawner_arguments.insert(spawner_arguments.end(), arguments.begin(), arguments.end());
  std::vector<std::string> extra = extra_environment;
  extra.push_back(std::string(kSpawnResultVariable) + result_path.string());
  double spawner_peak = 0.0;
  const int spawner_status = SpawnAndWait(
      spawner_arguments, Environment({std::string(kSpawnResultVariable)}, extra), &spawner_peak);
  int status = -1;
  std::ifstream result(result_path);
  if (spawner_status != 0 || !(result >> status >> *peak_bytes)) status = -1;
  result.close();
  std::filesystem::remove(result_path);
  return status;
}

/// The spawner side of RunChildMeasuringPeak: runs argv[1 …] with the environment minus
/// HOSMID_BENCH_SPAWN_RESULT and writes "<status> <peak bytes>" to `result_path`.
inline int RunSpawner(int argc, char** argv, const std::string& result_path) {
  const std::vector<std::string> arguments(argv + 1, argv + argc);
  double peak = -1.0;
  const int status =
      arguments.empty()
          ? -1
          : SpawnAndWait(arguments, Environment({std::string(kSpawnResultVariable)}, {}), &peak);
  std::ofstream result(result_path);
  result << status << ' ' << peak << '\n';
  return result ? 0 : 1;
}

/// Runs this binary again as a child with HOSMID_BENCH_CHILD=task (so BenchmarkMain
/// runs its ChildTask in a fresh process, whose peak is not inflated by what earlier
/// benchmarks left allocated); returns its exit status and peak resident set in bytes.
inline int RunSelfMeasuringPeak(std::string_view task, double* peak_bytes) {
  return RunChildMeasuringPeak({SelfPath()}, peak_bytes,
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
