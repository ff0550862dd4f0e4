// hosmid differentiate: a recording CSV in, the differentiated angles out (docs/conventions.md §5):
// columns t, theta, theta_d, theta_dd, psi, psi_d, psi_dd, the estimates at each sample,
// and beside it OUTPUT.json, the metadata: the differentiator used (by default auto: per
// channel the tuned Kalman filter under noise, levant at its automatic order at the
// sampling floor; core/auto_differentiator.h), what it chose per channel, the order where
// a HOSM ran, the valid window.

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/differentiate_recording.h"
#include "core/differentiator.h"
#include "core/file_checks.h"
#include "core/recording.h"
#include "experiments/hosmid/commands.h"
#include "experiments/hosmid/differentiator_flags.h"

namespace hosmid::cli {
namespace {

struct DifferentiateArguments {
  std::string input;
  std::string output;
  DifferentiatorOptions options;
};

void RunDifferentiate(const DifferentiateArguments& a) {
  CheckOutputFile(a.output, "--output");
  const Recording recording = ReadRecordingCsv(a.input);
  OrderChoice choice;
  OfflineChoice offline;
  ReferenceChoice reference;
  const DifferentiatedDataset d =
      DifferentiateRecording(recording, a.options, &choice, &offline, &reference);
  const bool is_offline = a.options.mode == DifferentiationMode::kOffline;
  const bool is_best = !reference.candidates.empty();  // order best ran
  const DifferentiatorOptions& used =
      is_offline ? offline.chosen : (is_best ? reference.chosen : a.options);
  // The order was chosen when a HOSM differentiator ran with the automatic order.
  const bool automatic_order = !choice.predictions.empty() && IsHosmDifferentiator(used.name);
  const std::size_t n = d.size();
  std::vector<double> columns[6];
  for (auto& c : columns) c.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    columns[0][k] = d.x[k][0];
    columns[1][k] = d.x[k][1];
    columns[2][k] = d.acceleration[k][0];
    columns[3][k] = d.x[k][2];
    columns[4][k] = d.x[k][3];
    columns[5][k] = d.acceleration[k][1];
  }
  WriteCsvColumns(a.output, {"t", "theta", "theta_d", "theta_dd", "psi", "psi_d", "psi_dd"},
                  {&d.t, &columns[0], &columns[1], &columns[2], &columns[3], &columns[4],
                   &columns[5]});
  nlohmann::json meta{{"output", a.output},
                      {"input", a.input},
                      {"differentiator", d.differentiator},
                      {"name", used.name},
                      {"mode", std::string(ToString(is_offline ? a.options.mode : used.mode))},
                      {"valid_begin", d.valid_begin},
                      {"valid_end", d.valid_end}};
  if (is_offline) {
    meta["offline_candidates"] = offline.candidates;
    meta["offline_held_out_residuals_rad"] = offline.residuals;
    meta["offline_chosen"] = offline.candidates[offline.chosen_index];
  }
  if (IsHosmDifferentiator(used.name) || is_best) {
    meta["order"] = automatic_order ? choice.order : used.order;
    meta["order_chosen_automatically"] = automatic_order || is_best;
    if (used.name == "filtering") meta["filtering_order"] = used.filtering_order;
  }
  if ((used.name == "rts-smoother" || used.name == "kalman") && used.order != kAutomaticOrder) {
    meta["process_noise_factor"] = used.process_noise_factor;
  }
  if (!d.theta_setting.empty() || !d.psi_setting.empty()) {
    meta["theta_setting"] = d.theta_setting;
    meta["psi_setting"] = d.psi_setting;
  }
  if (is_best) {
    meta["best_candidates"] = reference.candidates;
    meta["best_reference_scores"] = reference.scores;
    meta["best_chosen"] = reference.candidates[reference.chosen_index];
  }
  if (automatic_order) {
    meta["noise_sigma_rad"] = choice.noise_sigma;
    nlohmann::json predictions = nlohmann::json::array();
    for (const OrderPrediction& p : choice.predictions) {
      predictions.push_back({{"order", p.order},
                             {"log_cost", p.log_cost},
                             {"predicted_theta_d_theta_dd_psi_d_psi_dd",
                              {p.predicted[0][0], p.predicted[0][1], p.predicted[1][0],
                               p.predicted[1][1]}}});
    }
    meta["order_predictions"] = predictions;
  }
  const std::string meta_path = a.output + ".json";
  WriteFileAtomically(meta_path, meta.dump(2) + "\n");
  std::cout << fmt::format("differentiated {} samples with {}\n", n, d.differentiator);
  if (is_offline) {
    std::cout << fmt::format("  {} chosen (mode offline, smallest held-out prediction residual)\n",
                             offline.candidates[offline.chosen_index]);
  }
  if (is_best) {
    std::cout << fmt::format("  {} chosen (order best: closest to the record's RTS-smoothed "
                             "derivatives, geometric-mean relative distance {:.3g})\n",
                             reference.candidates[reference.chosen_index],
                             reference.scores[reference.chosen_index]);
  }
  if (automatic_order) {
    std::cout << fmt::format("  order {} chosen from the record (noise {:.2g} / {:.2g} rad); "
                             "--order N overrides\n",
                             choice.order, choice.noise_sigma[0], choice.noise_sigma[1]);
  }
  if (d.valid_size() == 0) {
    std::cout << "  warning: the estimates did not converge within the record (empty valid window)\n";
  } else {
    std::cout << fmt::format("  valid window: samples [{}, {}), t in [{:.6g}, {:.6g}] s\n",
                             d.valid_begin, d.valid_end, d.t[d.valid_begin], d.t[d.valid_end - 1]);
  }
  std::cout << fmt::format("  wrote {} and {}\n", a.output, meta_path);
}

}  // namespace

void AddDifferentiateCommand(CLI::App& app) {
  auto args = std::make_shared<DifferentiateArguments>();
  CLI::App* cmd = app.add_subcommand(
      "differentiate",
      "Differentiate theta and psi of a recording CSV; writes t,theta,theta_d,theta_dd,psi,"
      "psi_d,psi_dd");
  KeepArgumentsAlive(cmd, args);
  cmd->add_option("--input", args->input, "Recording CSV (t, theta, psi, tau1, tau2)")
      ->required();
  cmd->add_option("--output", args->output, "CSV to write (and OUTPUT.json, the metadata)")
      ->required();
  // differentiate's default: auto, the differentiator that follows the noise
  // (core/auto_differentiator.h); an order, forward-backward or a HOSM setting without
  // --differentiator asks for levant (DefaultDifferentiatorGivesWay).
  args->options.name = "auto";
  args->options.order = kAutomaticOrder;
  AddDifferentiatorFlags(cmd, &args->options);
  cmd->callback([args, cmd] {
    const bool hosm_flag_given =
        cmd->count("--order") + cmd->count("--discretization") + cmd->count("--lipschitz") +
            cmd->count("--lipschitz-safety") + cmd->count("--no-lipschitz-refinement") +
            cmd->count("--lipschitz-profile") + cmd->count("--filtering-order") +
            cmd->count("--gains") + cmd->count("--user-gains") >
        0;
    if (cmd->count("--differentiator") == 0) {
      args->options = DefaultDifferentiatorGivesWay(args->options, hosm_flag_given);
    }
    RunDifferentiate(*args);
  });
}

}  // namespace hosmid::cli
