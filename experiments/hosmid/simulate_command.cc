// hosmid simulate: truth simulation of a gyroscope to a recording CSV (SPEC §5).

#include <cmath>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "core/dynamics.h"
#include "core/excitation.h"
#include "core/parameters.h"
#include "core/recording.h"
#include "experiments/hosmid/commands.h"
#include "solvers/simulator.h"

namespace hosmid::cli {
namespace {

struct SimulateArguments {
  std::string output;
  std::string params = "paper";
  std::string excitation = "multisine";
  double duration_s = 10.0;
  double rate_hz = 3000.0;
  double noise_sigma_rad = 0.0;
  std::uint64_t seed = 1;
  double quantization_rad = 0.0;
  std::vector<double> initial_state;
  bool with_states = false;
  double start_s = 0.0;
};

void RunSimulate(const SimulateArguments& a) {
  const Parameters p = a.params == "paper" ? Parameters::Paper() : ReadParametersJson(a.params);
  TorqueProfile u;
  const bool from_file = a.excitation.ends_with(".csv") || std::filesystem::exists(a.excitation);
  if (from_file) {
    u = ExcitationFromRecording(ReadRecordingCsv(a.excitation));
  } else {
    u = MakeExcitation(a.excitation, UniformTimeGrid(a.duration_s, a.rate_hz, a.start_s), p);
  }
  SimulationOptions options;
  options.noise_sigma_rad = a.noise_sigma_rad;
  options.seed = a.seed;
  options.quantization_step_rad = a.quantization_rad;
  if (!a.initial_state.empty()) {
    if (a.initial_state.size() != 4) {
      throw std::invalid_argument(
          "--initial-state takes four numbers THETA,THETA_D,PSI,PSI_D (rad, rad/s)");
    }
    options.initial_state = Eigen::Vector4d(a.initial_state[0], a.initial_state[1],
                                            a.initial_state[2], a.initial_state[3]);
  }
  const SimulationResult result = Simulate(p, u, options);
  Recording rec = result.recording;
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
  WriteRecordingCsv(a.output, rec);

  double max_theta = 0.0, max_psi = 0.0;
  for (std::size_t k = 0; k < rec.size(); ++k) {
    max_theta = std::max(max_theta, std::abs(result.states[k][0]));
    max_psi = std::max(max_psi, std::abs(result.states[k][2]));
  }
  std::cout << fmt::format(
      "simulated {} samples, {:.6g} s at {:.6g} Hz, excitation {}, noise {:g} rad\n"
      "  nutation frequency {:.1f} rad/s ({:.1f} Hz); max |theta| {:.4g} deg, max |psi| "
      "{:.4g} deg\n  wrote {}\n",
      rec.size(), rec.t.back() - rec.t.front(), 1.0 / rec.sample_time_s(), a.excitation,
      a.noise_sigma_rad, NutationFrequency(p), NutationFrequency(p) / (2 * M_PI),
      max_theta * 180 / M_PI, max_psi * 180 / M_PI, a.output);
}

}  // namespace

void AddSimulateCommand(CLI::App& app) {
  auto args = std::make_shared<SimulateArguments>();
  CLI::App* cmd = app.add_subcommand("simulate", "Simulate the gyroscope to a recording CSV");
  cmd->add_option("--output", args->output, "Recording CSV to write")->required();
  cmd->add_option("--params", args->params,
                  "Parameters: 'paper' (Eq. 35) or a JSON file (keys h, Jy, Jz, k1..k4, D)")
      ->capture_default_str();
  cmd->add_option("--excitation", args->excitation,
                  "multisine | pulses | large-deflection | FILE.csv (time grid and torques "
                  "from a recording)")
      ->capture_default_str();
  cmd->add_option("--duration", args->duration_s, "Duration, s")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--rate", args->rate_hz, "Sample rate, Hz")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--start", args->start_s, "Time of the first sample, s")->capture_default_str();
  cmd->add_option("--noise", args->noise_sigma_rad, "1-sigma Gaussian angle noise, rad")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", args->seed, "Seed of the noise generator")->capture_default_str();
  cmd->add_option("--quantization", args->quantization_rad,
                  "Potentiometer quantization step, rad (0 = none)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--initial-state", args->initial_state,
                  "x(t0) = THETA,THETA_D,PSI,PSI_D (rad, rad/s)")
      ->delimiter(',')->expected(4);
  cmd->add_flag("--with-states", args->with_states,
                "Add true theta_d, psi_d, theta_dd, psi_dd columns");
  cmd->callback([args] { RunSimulate(*args); });
}

}  // namespace hosmid::cli
