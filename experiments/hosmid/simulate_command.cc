// hosmid simulate: truth simulation of a gyroscope to a recording CSV (docs/conventions.md §5).
//
//   hosmid simulate --output FILE.csv [--params paper|FILE.json]
//     [--excitation multisine|pulses|large-deflection|FILE.csv] [--duration S] [--rate HZ]
//     [--start S] [--noise SIGMA] [--seed N] [--quantization STEP]
//     [--initial-state THETA,THETA_D,PSI,PSI_D] [--with-states]
//   hosmid simulate --hardware quanser|FILE.json --output FILE [--format csv|quanser]
//     [--params paper|FILE.json] [--seed N]
//
// --hardware: a hardware-like record (experiments/hosmid/simulate_hardware.h); its options
// file holds the time grid, the sensor, the actuator and the excitation, so the flags of
// those are refused beside it.
//
// Every option is checked before anything runs; a bad one throws std::invalid_argument
// naming the option, and main() prints it as one stderr line with a non-zero exit. The
// output file is written atomically at the end, so it never exists half-written.

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "core/dynamics.h"
#include "core/excitation.h"
#include "core/file_checks.h"
#include "core/noise.h"
#include "core/parameters.h"
#include "core/recording.h"
#include "experiments/hosmid/column_flag.h"
#include "experiments/hosmid/commands.h"
#include "experiments/hosmid/number_options.h"
#include "experiments/hosmid/simulate_hardware.h"
#include "solvers/simulator.h"

namespace hosmid::cli {
namespace {

// Raw option text; parsed and checked in RunSimulate so that every message is ours.
struct SimulateArguments {
  std::string output;
  std::string params = "paper";
  std::string excitation = "multisine";
  std::string duration_s = "10";
  std::string rate_hz = "3000";
  std::string start_s = "0";
  std::string noise_sigma_rad = "0";
  std::string disturbance = "0";
  std::string seed = "1";
  std::string quantization_rad = "0";
  std::size_t glitches = 0;
  std::string glitch_size_rad = "2e-4";
  std::string initial_state;
  bool with_states = false;
  std::string columns;  // --columns: the column map of --excitation FILE.csv
  std::string hardware;
  std::string format = "csv";
  // Whether the time-grid options were given (they conflict with --excitation FILE.csv).
  CLI::Option* duration_option = nullptr;
  CLI::Option* rate_option = nullptr;
  CLI::Option* start_option = nullptr;
  CLI::Option* params_option = nullptr;
  CLI::Option* seed_option = nullptr;
  CLI::Option* format_option = nullptr;
  // The flags refused with --hardware, and why (the options file's key that replaces it).
  std::vector<std::pair<CLI::Option*, const char*>> hardware_conflicts;
};

double NonNegative(const std::string& option, const std::string& text, const char* unit) {
  const std::optional<double> v = ParseNumber(text);
  if (!v || *v < 0.0) {
    throw std::invalid_argument(
        fmt::format("{} must be a non-negative number ({}), got '{}'", option, unit, text));
  }
  return *v;
}

std::uint64_t Seed(const std::string& text) {
  std::uint64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size()) {
    throw std::invalid_argument(
        fmt::format("--seed must be a non-negative integer below 2^64, got '{}'", text));
  }
  return value;
}

Eigen::Vector4d InitialState(const std::string& text) {
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  if (text.empty()) return x;
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    parts.push_back(text.substr(start, comma == std::string::npos ? comma : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  bool ok = parts.size() == 4;
  for (std::size_t i = 0; ok && i < 4; ++i) {
    const std::optional<double> v = ParseNumber(parts[i]);
    ok = v.has_value();
    if (ok) x[static_cast<int>(i)] = *v;
  }
  if (!ok) {
    throw std::invalid_argument(fmt::format(
        "--initial-state takes four comma-separated numbers THETA,THETA_D,PSI,PSI_D (rad, "
        "rad/s), got '{}'",
        text));
  }
  return x;
}

// A known excitation name wins; anything else that looks like a file is one.
bool IsFileExcitation(const std::string& name) {
  const std::vector<std::string> known = KnownExcitationNames();
  if (std::find(known.begin(), known.end(), name) != known.end()) return false;
  return name.ends_with(".csv") || name.find('/') != std::string::npos ||
         std::filesystem::exists(name);
}

Parameters ReadParameters(const std::string& params) {
  try {
    return params == "paper" ? Parameters::Paper() : ReadParametersJson(params);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("--params: {}", e.what()));
  }
}

// --hardware: the flags it replaces are refused, --params and --seed replace its values.
void RunHardware(const SimulateArguments& a, const std::filesystem::path& output) {
  for (const auto& [option, reason] : a.hardware_conflicts) {
    if (option->count() > 0) {
      throw std::invalid_argument(
          fmt::format("{} does not apply with --hardware ({})", option->get_name(), reason));
    }
  }
  HardwareRequest request;
  request.hardware = a.hardware;
  request.output = output;
  request.format = RecordFormatFromString(a.format);
  if (a.params_option->count() > 0) request.parameters = ReadParameters(a.params);
  if (a.seed_option->count() > 0) request.seed = Seed(a.seed);
  RunSimulateHardware(request);
}

void RunSimulate(const SimulateArguments& a) {
  // 1. Check every option before doing anything.
  const std::filesystem::path output(a.output);
  CheckOutputFile(output, "--output");  // a folder, a missing folder, read-only, ...
  if (!a.hardware.empty()) return RunHardware(a, output);
  if (a.format_option->count() > 0 && a.format != "csv") {
    throw std::invalid_argument(
        fmt::format("--format {} needs --hardware (the raw layout holds a rig's references and "
                    "rotor speed)",
                    a.format));
  }
  const bool from_file = IsFileExcitation(a.excitation);
  const std::vector<std::string> known = KnownExcitationNames();
  if (!from_file && std::find(known.begin(), known.end(), a.excitation) == known.end()) {
    throw std::invalid_argument(
        fmt::format("--excitation: unknown excitation '{}' (known: {}, or a torque CSV file)",
                    a.excitation, fmt::join(known, ", ")));
  }
  if (from_file &&
      a.duration_option->count() + a.rate_option->count() + a.start_option->count() > 0) {
    throw std::invalid_argument(
        "--duration, --rate and --start do not apply with --excitation FILE.csv (the file "
        "gives the time grid)");
  }
  const double duration_s = Positive("--duration", a.duration_s, "s");
  const double rate_hz = Positive("--rate", a.rate_hz, "Hz");
  const std::optional<double> start_s = ParseNumber(a.start_s);
  if (!start_s) {
    throw std::invalid_argument(
        fmt::format("--start must be a finite number (s), got '{}'", a.start_s));
  }
  SimulationOptions options;
  options.noise_sigma_rad = NonNegative("--noise", a.noise_sigma_rad, "rad");
  options.quantization_step_rad = NonNegative("--quantization", a.quantization_rad, "rad");
  options.seed = Seed(a.seed);
  options.initial_state = InitialState(a.initial_state);

  // 2. Parameters and torques (their readers name the problem and the row).
  const Parameters p = ReadParameters(a.params);
  std::vector<double> grid;
  if (!from_file) {
    try {
      grid = UniformTimeGrid(duration_s, rate_hz, *start_s);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("--duration, --rate: {}", e.what()));
    }
  }
  if (!from_file && !a.columns.empty()) throw std::invalid_argument("--columns applies to a torque CSV file");
  TorqueProfile u;
  try {
    u = from_file ? ExcitationFromRecording(ReadTorqueCsv(a.excitation, ColumnsFromFlag(a.columns)))
                  : MakeExcitation(a.excitation, grid, p);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("--excitation: {}", e.what()));
  }

  // 3. Simulate (under the disturbed torques, if asked: a generator of its own, seed + 2,
  // so that the noise and the glitches stay the same) and write the logged ones.
  const double disturbance = NonNegative("--disturbance", a.disturbance, "(fraction of the command RMS)");
  const TorqueProfile applied = WithWhiteTorqueDisturbance(u, disturbance, options.seed + 2);
  const auto started = std::chrono::steady_clock::now();
  SimulationResult result = Simulate(p, applied, options);
  result.recording.tau1 = u.tau1;
  result.recording.tau2 = u.tau2;
  const double elapsed_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started)
          .count();
  Recording rec = result.recording;
  if (a.glitches > 0) {
    // After the noise: a generator of its own (seed + 1) so the noise stays the same.
    std::mt19937_64 generator(options.seed + 1);
    const double size = NonNegative("--glitch-size", a.glitch_size_rad, "rad");
    AddGlitches(a.glitches, size, &generator, &rec.theta);
    AddGlitches(a.glitches, size, &generator, &rec.psi);
  }
  if (a.with_states) {
    const char* names[4] = {"theta_d", "psi_d", "theta_dd", "psi_dd"};
    for (int c = 0; c < 4; ++c) {
      ExtraColumn column{names[c], {}};
      column.cells.reserve(rec.size());
      for (std::size_t k = 0; k < rec.size(); ++k) {
        const double v = c == 0   ? result.states[k][1]
                         : c == 1 ? result.states[k][3]
                                  : result.accelerations[k][c - 2];
        column.cells.push_back(fmt::format("{}", v));
      }
      rec.extra.push_back(std::move(column));
    }
  }
  WriteRecordingCsv(output, rec);

  double max_theta = 0.0, max_psi = 0.0;
  for (std::size_t k = 0; k < rec.size(); ++k) {
    max_theta = std::max(max_theta, std::abs(result.states[k][0]));
    max_psi = std::max(max_psi, std::abs(result.states[k][2]));
  }
  constexpr double kDegree = std::numbers::pi / 180.0;
  std::cout << fmt::format(
      "simulated {} samples, {:.6g} s at {:.6g} Hz from t = {:.6g} s, excitation {}, noise {:g} "
      "rad{}\n"
      "  nutation frequency {:.1f} rad/s ({:.1f} Hz); max |theta| {:.4g} deg, max |psi| "
      "{:.4g} deg\n"
      "  CVODE: {} steps, {} right-hand sides, {:.1f} ms\n"
      "  wrote {}\n",
      rec.size(), rec.t.back() - rec.t.front(), 1.0 / rec.sample_time_s(), rec.t.front(),
      a.excitation, options.noise_sigma_rad,
      disturbance > 0.0 ? fmt::format(", torque disturbance {:g} of each command's RMS (not in the torque columns)",
                                      disturbance)
                        : "",
      NutationFrequency(p),
      NutationFrequency(p) / (2.0 * std::numbers::pi), max_theta / kDegree, max_psi / kDegree,
      result.cvode_steps, result.rhs_evaluations, elapsed_ms, output.string());
}

}  // namespace

void AddSimulateCommand(CLI::App& app) {
  auto args = std::make_shared<SimulateArguments>();
  CLI::App* cmd = app.add_subcommand("simulate", "Simulate the gyroscope to a recording CSV");
  KeepArgumentsAlive(cmd, args);
  auto& conflicts = args->hardware_conflicts;
  cmd->add_option("--output", args->output,
                  "Recording CSV to write (t, theta, psi, tau1, tau2), or with --format quanser "
                  "the raw Quanser log")
      ->required();
  args->params_option =
      cmd->add_option("--params", args->params,
                      "Parameters: 'paper' (Eq. 35) or a JSON file (keys h, Jy, Jz, k1..k4, "
                      "optionally D and the extensions theta_offset, psi_offset, tau1_bias, "
                      "tau2_bias, coulomb1, coulomb2, friction_velocity, actuator_lag; at top "
                      "level or under \"parameters\", so an identify result replays); with "
                      "--hardware it replaces the options' parameters")
          ->capture_default_str();
  conflicts.emplace_back(cmd->add_option("--excitation", args->excitation,
                                         "multisine | pulses | large-deflection | FILE.csv (time "
                                         "grid and torques from the columns t, tau1, tau2 of a CSV)")
                             ->capture_default_str(),
                         "set excitation in the hardware options file");
  conflicts.emplace_back(AddColumnsFlag(cmd, &args->columns, "the --excitation FILE.csv (t, tau1, tau2 read)"),
                         "--columns reads a torque file: --excitation FILE.csv");
  args->duration_option =
      cmd->add_option("--duration", args->duration_s, "Duration, s")->capture_default_str();
  args->rate_option =
      cmd->add_option("--rate", args->rate_hz, "Sample rate, Hz")->capture_default_str();
  args->start_option =
      cmd->add_option("--start", args->start_s, "Time of the first sample, s")
          ->capture_default_str();
  conflicts.emplace_back(args->duration_option, "set sampling.duration_s in the hardware options file");
  conflicts.emplace_back(args->rate_option, "set sampling.rate_hz in the hardware options file");
  conflicts.emplace_back(args->start_option, "set sampling.start_s in the hardware options file");
  conflicts.emplace_back(cmd->add_option("--noise", args->noise_sigma_rad,
                                         "1-sigma Gaussian noise added to theta and psi, rad")
                             ->capture_default_str(),
                         "set sensor.noise_sigma in the hardware options file");
  conflicts.emplace_back(
      cmd->add_option("--disturbance", args->disturbance,
                      "Unmeasured torque disturbance: white Gaussian noise of this fraction of each channel's "
                      "command RMS added to the applied torque, a new value per sample (the CSV keeps the "
                      "commands), e.g. 0.02")
          ->capture_default_str(),
      "a hardware record's disturbances are its options file's");
  args->seed_option = cmd->add_option("--seed", args->seed, "Seed of the noise generator")
                          ->capture_default_str();
  conflicts.emplace_back(
      cmd->add_option("--quantization", args->quantization_rad,
                      "Potentiometer quantization step of theta and psi, rad (0 = none)")
          ->capture_default_str(),
      "set sensor.quantum in the hardware options file");
  conflicts.emplace_back(
      cmd->add_option("--glitches", args->glitches,
                      "Single-sample glitches added to each of theta and psi (encoder miscounts)")
          ->capture_default_str(),
      "a hardware record has no glitches");
  conflicts.emplace_back(
      cmd->add_option("--glitch-size", args->glitch_size_rad, "Size of each glitch, rad (sign random)")
          ->capture_default_str(),
      "a hardware record has no glitches");
  conflicts.emplace_back(cmd->add_option("--initial-state", args->initial_state,
                                         "x(t0) = THETA,THETA_D,PSI,PSI_D (rad, rad/s); default at rest"),
                         "set initial_state in the hardware options file");
  conflicts.emplace_back(
      cmd->add_flag("--with-states", args->with_states,
                    "Add the true (noiseless) theta_d, psi_d (rad/s) and theta_dd, psi_dd "
                    "(rad/s^2, under the torque held from each sample) columns"),
      "its truth is the library's HardwareRecord");
  cmd->add_option("--hardware", args->hardware,
                  "A hardware-like record (docs/model.md, 'Hardware-like records'): 'quanser' "
                  "(a Quanser-like gyroscope in step tracking, 60 s at 50 Hz) or a JSON file of "
                  "its options (sampling, actuator, sensor, excitation, ...; unknown keys refused)");
  args->format_option =
      cmd->add_option("--format", args->format,
                      "csv (t, theta, psi, tau1, tau2) | quanser (the raw 16-column Quanser log; "
                      "needs --hardware)")
          ->capture_default_str();
  cmd->callback([args] { RunSimulate(*args); });
}

}  // namespace hosmid::cli
