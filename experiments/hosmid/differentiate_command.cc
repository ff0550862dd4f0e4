// hosmid differentiate: a recording CSV in, the differentiated angles out (docs/conventions.md §5):
// columns t, theta, theta_d, theta_dd, psi, psi_d, psi_dd, the estimates at each sample,
// and beside it OUTPUT.json, the metadata: the differentiator used (by default auto: per
// channel the tuned Kalman filter under noise, levant at its automatic order at the
// sampling floor; core/auto_differentiator.h), what it chose per channel, the order where
// a HOSM ran, the valid window. The differentiator options: the flags
// (experiments/hosmid/differentiator_flags.h) over an optional --config JSON of the same
// fields (core/differentiator_options.h) over differentiate's defaults, then the rule of
// DifferentiateOptionsFor (estimators/differentiator_request.h). The record is read through
// --columns (core/column_map.h) and differentiated piece by piece along its time axis
// (core/time_axis.h): the output has the logged rows, OUTPUT.json its "time_axis".

#include <algorithm>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/differentiate_recording.h"
#include "core/differentiator.h"
#include "core/file_checks.h"
#include "core/recording.h"
#include "core/time_axis.h"
#include "estimators/differentiator_request.h"
#include "experiments/hosmid/column_flag.h"
#include "experiments/hosmid/commands.h"
#include "experiments/hosmid/differentiator_flags.h"

namespace hosmid::cli {
namespace {

struct DifferentiateArguments {
  std::string input;
  std::string output;
  std::string config;  // differentiator options JSON (optional)
  std::unique_ptr<DifferentiatorFlags> flags;
  std::string columns;  // --columns: the record's column map
};

// The request: the --config JSON's fields over differentiate's defaults, the flags over them.
DifferentiatorRequest RequestOf(const DifferentiateArguments& a) {
  DifferentiatorRequest request{DefaultDifferentiateDifferentiatorOptions(), {}};
  if (!a.config.empty()) {
    const std::string text = ReadSmallTextFile(a.config, "differentiator options file");
    try {
      for (const std::string& key : ReadDifferentiatorOptionsJson(text, &request.options)) {
        request.given.insert(key);
      }
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("{}: {}", a.config, e.what()));
    }
  }
  a.flags->ApplyTo(&request);
  return request;
}

// The rows of `d` that were logged (`inserted` marks the others), its valid window
// counted in those rows.
DifferentiatedDataset LoggedRowsOnly(const DifferentiatedDataset& d, const std::vector<unsigned char>& inserted) {
  if (inserted.empty()) return d;
  auto logged = [&](const auto& v) {
    std::decay_t<decltype(v)> out;
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (inserted[k] == 0) out.push_back(v[k]);
    }
    return out;
  };
  DifferentiatedDataset out = d;
  out.t = logged(d.t);
  out.x = logged(d.x);
  out.acceleration = logged(d.acceleration);
  out.torque = logged(d.torque);
  out.theta_measured = logged(d.theta_measured);
  out.psi_measured = logged(d.psi_measured);
  out.excluded = d.excluded.empty() ? d.excluded : logged(d.excluded);
  auto logged_before = [&](std::size_t end) {
    return static_cast<std::size_t>(std::count(inserted.begin(), inserted.begin() + static_cast<std::ptrdiff_t>(end), 0));
  };
  out.valid_begin = logged_before(d.valid_begin);
  out.valid_end = logged_before(d.valid_end);
  return out;
}

// The log differentiated piece by piece (core/time_axis.h: rounded stamps on their grid,
// missed samples inserted for the differentiator and dropped again, split at its gaps):
// the logged rows of all pieces in order, each piece's valid window in those rows. The
// choices of the first piece go to *choice, *offline, *reference.
struct DifferentiatedLog {
  DifferentiatedDataset first;  // the first piece (its logged rows)
  std::vector<double> t;
  std::vector<State4d> x;
  std::vector<Eigen::Vector2d> acceleration;
  nlohmann::json pieces = nlohmann::json::array();  // [{rows, valid_window}], rows of the output
  TimeAxisReport time_axis;
};

DifferentiatedLog DifferentiateLog(const Recording& log, const std::string& name, const DifferentiatorOptions& options,
                                   OrderChoice* choice, OfflineChoice* offline, ReferenceChoice* reference) {
  DifferentiatedLog out;
  const std::vector<RecordPiece> pieces = PiecesOfLog(log, name);
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const bool first = i == 0;
    const DifferentiatedDataset d = LoggedRowsOnly(
        DifferentiateRecording(pieces[i].recording, options, first ? choice : nullptr, first ? offline : nullptr,
                               first ? reference : nullptr),
        pieces[i].inserted);
    const std::size_t offset = out.t.size();
    out.pieces.push_back({{"rows", {pieces[i].first_row, pieces[i].last_row}},
                          {"valid_window", {offset + d.valid_begin, offset + d.valid_end}}});
    out.t.insert(out.t.end(), d.t.begin(), d.t.end());
    out.x.insert(out.x.end(), d.x.begin(), d.x.end());
    out.acceleration.insert(out.acceleration.end(), d.acceleration.begin(), d.acceleration.end());
    if (first) out.first = d;
  }
  out.time_axis = pieces.front().time_axis;
  return out;
}

void RunDifferentiate(const DifferentiateArguments& a) {
  CheckOutputFile(a.output, "--output");
  const DifferentiatorRequest request = RequestOf(a);
  const Recording recording = ReadRecordingCsv(a.input, ColumnsFromFlag(a.columns));
  const DifferentiatorOptions options = DifferentiateOptionsFor(request);
  OrderChoice choice;
  OfflineChoice offline;
  ReferenceChoice reference;
  const DifferentiatedLog log = DifferentiateLog(recording, a.input, options, &choice, &offline, &reference);
  const DifferentiatedDataset& d = log.first;
  const bool is_offline = options.mode == DifferentiationMode::kOffline;
  const bool is_best = !reference.candidates.empty();  // order best ran
  // What ran: the offline or best choice, else the kind asked for (its order, when fixed).
  const DifferentiatorKind used =
      is_offline ? KindOf(offline.chosen) : (is_best ? KindOf(reference.chosen) : options.kind);
  const std::optional<int> used_order =
      is_offline ? OrderOf(offline.chosen)
                 : (is_best ? OrderOf(reference.chosen)
                            : (std::holds_alternative<FixedOrder>(options.order)
                                   ? std::optional<int>(std::get<FixedOrder>(options.order).order)
                                   : std::nullopt));
  // 0: order best chose the tuned Kalman filter, which has no fixed order.
  const int used_order_number = used_order.has_value() ? *used_order : 0;
  // The order was chosen when a HOSM differentiator ran with the automatic order.
  const bool automatic_order = !choice.predictions.empty() && IsHosm(used);
  const std::size_t n = log.t.size();
  std::vector<double> columns[6];
  for (auto& c : columns) c.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    columns[0][k] = log.x[k][0];
    columns[1][k] = log.x[k][1];
    columns[2][k] = log.acceleration[k][0];
    columns[3][k] = log.x[k][2];
    columns[4][k] = log.x[k][3];
    columns[5][k] = log.acceleration[k][1];
  }
  WriteCsvColumns(a.output, {"t", "theta", "theta_d", "theta_dd", "psi", "psi_d", "psi_dd"},
                  {&log.t, &columns[0], &columns[1], &columns[2], &columns[3], &columns[4],
                   &columns[5]});
  nlohmann::json meta{{"output", a.output},
                      {"input", a.input},
                      {"differentiator", d.differentiator},
                      {"name", std::string(ToString(used))},
                      {"mode", std::string(ToString(options.mode))},
                      {"valid_begin", d.valid_begin},
                      {"valid_end", d.valid_end},
                      {"time_axis", nlohmann::json::parse(log.time_axis.ToJson())}};
  if (log.pieces.size() > 1) meta["pieces"] = log.pieces;  // valid_begin, valid_end: the first piece's
  if (is_offline) {
    meta["offline_candidates"] = offline.candidates;
    meta["offline_held_out_residuals_rad"] = offline.residuals;
    meta["offline_chosen"] = offline.candidates[offline.chosen_index];
  }
  if (IsHosm(used) || is_best) {
    meta["order"] = automatic_order ? choice.order : used_order_number;
    meta["order_chosen_automatically"] = automatic_order || is_best;
    if (used == DifferentiatorKind::kFiltering) {
      const DifferentiatorSetting* chosen =
          is_offline ? &offline.chosen : (is_best ? &reference.chosen : nullptr);
      meta["filtering_order"] = chosen != nullptr
                                    ? std::get<FilteringOptions>(*chosen).filtering_order
                                    : options.filtering_order;
    }
  }
  if ((used == DifferentiatorKind::kRtsSmoother || used == DifferentiatorKind::kKalman) &&
      used_order) {
    meta["process_noise_factor"] = options.process_noise_factor;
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
  if (log.time_axis.Remarkable()) std::cout << "  time axis: " << log.time_axis.Describe() << "\n";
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
    std::cout << fmt::format("  valid window: samples [{}, {}), t in [{:.6g}, {:.6g}] s{}\n",
                             d.valid_begin, d.valid_end, d.t[d.valid_begin], d.t[d.valid_end - 1],
                             log.pieces.size() > 1 ? " (the first piece; each piece's: OUTPUT.json \"pieces\")" : "");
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
  AddColumnsFlag(cmd, &args->columns);
  cmd->add_option("--config", args->config,
                  "Differentiator options JSON, the flags' fields by their Python names, e.g. "
                  "{\"differentiator\": \"levant\", \"order\": 4}; flags override it, unknown "
                  "keys are rejected");
  // differentiate's default: auto, the differentiator that follows the noise
  // (core/auto_differentiator.h); an order, forward-backward or a HOSM setting without
  // --differentiator asks for levant (DifferentiateOptionsFor).
  args->flags =
      std::make_unique<DifferentiatorFlags>(cmd, DefaultDifferentiateDifferentiatorOptions());
  cmd->callback([args] { RunDifferentiate(*args); });
}

}  // namespace hosmid::cli
