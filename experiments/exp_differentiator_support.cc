#include "experiments/exp_differentiator_support.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "core/check.h"
#include "core/differentiate_recording.h"
#include "core/differentiator.h"
#include "core/order_selection.h"
#include "experiments/support/pipelines.h"
#include "experiments/support/plots.h"
#include "experiments/support/study.h"
#include "experiments/support/trials.h"

namespace hosmid::experiments::differentiator {
namespace {

struct SweepSetting {
  std::string key;  // e.g. levant-3, filtering-2+1, auto
  DifferentiatorOptions options;
};

std::vector<SweepSetting> SweepSettings() {
  std::vector<SweepSetting> settings;
  for (int n = kLowestAutomaticOrder; n <= kHighestAutomaticOrder; ++n) {
    DifferentiatorOptions o;
    o.order = FixedOrder{n};
    settings.push_back({fmt::format("levant-{}", n), o});
  }
  for (const auto& [n, nf] : std::vector<std::pair<int, int>>{{2, 1}, {3, 1}, {4, 1}, {2, 2}, {3, 2}}) {
    DifferentiatorOptions o;
    o.kind = DifferentiatorKind::kFiltering;
    o.order = FixedOrder{n};
    o.filtering_order = nf;
    settings.push_back({fmt::format("filtering-{}+{}", n, nf), o});
  }
  // Fixed Kalman filters: model order 3, 4 at q = 10^e B²τ (order best's candidates before
  // the tuning), so that "the best fixed setting" includes them.
  for (int m : {3, 4}) {
    for (int e = -4; e <= 3; ++e) {
      DifferentiatorOptions o;
      o.kind = DifferentiatorKind::kKalman;
      o.order = FixedOrder{m};
      o.process_noise_factor = std::pow(10.0, e);
      settings.push_back({fmt::format("kalman-{}-q1e{}", m, e), o});
    }
  }
  DifferentiatorOptions automatic;
  automatic.order = AutomaticOrder{};
  settings.push_back({"auto", automatic});
  DifferentiatorOptions by_default;  // `hosmid differentiate`'s default
  by_default.kind = DifferentiatorKind::kAuto;
  by_default.order = AutomaticOrder{};
  settings.push_back({"default", by_default});
  DifferentiatorOptions best;
  best.order = BestOrder{};
  settings.push_back({"best", best});
  return settings;
}

// θ̇, ψ̇, θ̈, ψ̈ relative RMS errors, the order used, and (auto) the predictions by order:
// order, θ E1, θ E2, ψ E1, ψ E2.
struct SweepOutcome {
  std::array<double, 4> errors{};
  int order = 0;
  std::string chosen;  // order best: the chosen setting ("filtering 3+1")
  std::vector<std::array<double, 5>> predictions;
};

nlohmann::json SweepOutcomeToJson(const SweepOutcome& o) {
  nlohmann::json p = nlohmann::json::array();
  for (const auto& row : o.predictions) p.push_back(std::vector<double>(row.begin(), row.end()));
  return nlohmann::json{{"errors", std::vector<double>(o.errors.begin(), o.errors.end())},
                        {"order", o.order},
                        {"chosen", o.chosen},
                        {"predictions", p}};
}

SweepOutcome SweepOutcomeFromJson(const nlohmann::json& j) {
  SweepOutcome o;
  const std::vector<double> e = TrialDoubles(j.at("errors"));
  std::copy(e.begin(), e.end(), o.errors.begin());
  o.order = j.at("order").get<int>();
  o.chosen = j.value("chosen", std::string());
  for (const auto& row : j.at("predictions")) {
    const std::vector<double> r = TrialDoubles(row);
    std::array<double, 5> a{};
    std::copy(r.begin(), r.end(), a.begin());
    o.predictions.push_back(a);
  }
  return o;
}

double GeometricMean(const std::array<double, 4>& e) {
  double s = 0.0;
  for (double v : e) s += std::log(v);
  return std::exp(s / 4.0);
}

double RelativeRms(const std::vector<double>& estimate, const std::vector<double>& truth,
                   std::size_t begin, std::size_t end) {
  double e = 0.0, f = 0.0;
  for (std::size_t k = begin; k < end; ++k) {
    e += (estimate[k] - truth[k]) * (estimate[k] - truth[k]);
    f += truth[k] * truth[k];
  }
  return end > begin ? std::sqrt(e / f) : std::nan("");
}

// One trial: `setting` on the record with noise σ.
SweepOutcome SweepTrial(const SweepSetting& setting, const Recording& record,
                        const SmoothDerivatives& smooth, std::size_t skip) {
  OrderChoice choice;
  ReferenceChoice reference;
  const DifferentiatedDataset d = DifferentiateRecording(record, setting.options, &choice, nullptr, &reference);
  const std::size_t begin = std::max(skip, d.valid_begin);
  std::vector<double> est[4];
  for (auto& e : est) e.resize(d.size());
  for (std::size_t k = 0; k < d.size(); ++k) {
    est[0][k] = d.x[k][1];
    est[1][k] = d.x[k][3];
    est[2][k] = d.acceleration[k][0];
    est[3][k] = d.acceleration[k][1];
  }
  const std::vector<double>* truths[4] = {&smooth.theta_d, &smooth.psi_d, &smooth.theta_dd, &smooth.psi_dd};
  SweepOutcome out;
  for (int q = 0; q < 4; ++q) out.errors[q] = RelativeRms(est[q], *truths[q], begin, d.valid_end);
  const OrderPolicy& policy = setting.options.order;
  const bool best = std::holds_alternative<BestOrder>(policy);
  // 0: order best chose the tuned Kalman filter, which has no fixed order.
  out.order = std::holds_alternative<AutomaticOrder>(policy) ? choice.order
              : best ? OrderOf(reference.chosen).value_or(0)
                     : std::get<FixedOrder>(policy).order;
  if (best) out.chosen = reference.candidates[reference.chosen_index];
  if (setting.options.kind == DifferentiatorKind::kAuto) {  // what it chose, without the scores
    auto brief = [](const std::string& chosen) {
      const bool floor = chosen.rfind("levant", 0) == 0;  // "levant order 5 taylor …"
      return floor ? chosen.substr(0, chosen.find(" taylor")) + " (sampling floor)"
                   : chosen.substr(0, chosen.find(" ("));
    };
    out.chosen = brief(d.theta_setting);
    if (brief(d.psi_setting) != out.chosen) out.chosen += "; psi " + brief(d.psi_setting);
  }
  for (const OrderPrediction& p : choice.predictions) {
    out.predictions.push_back({static_cast<double>(p.order), p.predicted[0][0], p.predicted[0][1],
                               p.predicted[1][0], p.predicted[1][1]});
  }
  return out;
}

// One σ: the outcomes of the choosers and the best fixed settings.
struct Level {
  double sigma = 0.0;
  const SweepOutcome* automatic = nullptr;     // --order auto
  const SweepOutcome* by_default = nullptr;    // differentiator auto
  const SweepOutcome* by_reference = nullptr;  // --order best
  const SweepOutcome* best = nullptr;          // among the levant orders
  const SweepOutcome* overall = nullptr;       // among every fixed setting
  const SweepOutcome* old_default = nullptr;   // levant 5
  std::string best_key, overall_key;
};

Level Summarize(double sigma, const std::vector<SweepSetting>& settings, const SweepOutcome* outcomes) {
  Level l;
  l.sigma = sigma;
  for (std::size_t v = 0; v < settings.size(); ++v) {
    const SweepOutcome& o = outcomes[v];
    const double g = GeometricMean(o.errors);
    const std::string& key = settings[v].key;
    if (key == "auto") {
      l.automatic = &o;
    } else if (key == "best") {
      l.by_reference = &o;
    } else if (key == "default") {
      l.by_default = &o;
    } else {
      if (key == "levant-5") l.old_default = &o;
      if (l.overall == nullptr || g < GeometricMean(l.overall->errors)) {
        l.overall = &o;
        l.overall_key = key;
      }
      if (settings[v].options.kind == DifferentiatorKind::kLevant && (l.best == nullptr || g < GeometricMean(l.best->errors))) {
        l.best = &o;
        l.best_key = key;
      }
    }
  }
  HOSMID_CHECK(l.automatic != nullptr && l.best != nullptr && l.old_default != nullptr &&
               l.by_reference != nullptr && l.by_default != nullptr);
  return l;
}

void Check(const Level& l, Verdict* verdict) {
  const double ratio = GeometricMean(l.automatic->errors) / GeometricMean(l.best->errors);
  const double reference_ratio = GeometricMean(l.by_reference->errors) / GeometricMean(l.overall->errors);
  const double default_ratio = GeometricMean(l.by_default->errors) / GeometricMean(l.overall->errors);
  verdict->Check(fmt::format("{:g} rad: the default (auto) within 1.1x of the best fixed "
                             "setting (HOSM or Kalman; geometric mean of θ̇, ψ̇, θ̈, ψ̈)",
                             l.sigma),
                 default_ratio <= 1.1,
                 fmt::format("{:.3g}x ({} vs {})", default_ratio, l.by_default->chosen, l.overall_key));
  verdict->Check(fmt::format("{:g} rad: the automatic order's error within 1.25x of the best "
                             "levant order's (geometric mean of θ̇, ψ̇, θ̈, ψ̈)",
                             l.sigma),
                 ratio <= 1.25, fmt::format("{:.3g}x ({} vs {})", ratio, l.automatic->order, l.best_key));
  verdict->Check(fmt::format("{:g} rad: --order best within 1.1x of the best fixed setting of "
                             "all (geometric mean of θ̇, ψ̇, θ̈, ψ̈)",
                             l.sigma),
                 reference_ratio <= 1.1,
                 fmt::format("{:.3g}x ({} vs {})", reference_ratio, l.by_reference->chosen, l.overall_key));
}

std::vector<std::string> MarkdownRow(const Level& l) {
  const double ratio = GeometricMean(l.automatic->errors) / GeometricMean(l.best->errors);
  const double reference_ratio = GeometricMean(l.by_reference->errors) / GeometricMean(l.overall->errors);
  const double default_ratio = GeometricMean(l.by_default->errors) / GeometricMean(l.overall->errors);
  auto pair = [](double a, double b) { return FormatNumber(a) + " / " + FormatNumber(b); };
  auto four = [&](const SweepOutcome& o) { return pair(o.errors[0], o.errors[1]) + ", " + pair(o.errors[2], o.errors[3]); };
  return {FormatNumber(l.sigma), l.by_default->chosen, four(*l.by_default), fmt::format("{:.3g}", default_ratio),
          l.overall_key, four(*l.overall), fmt::format("levant {}", l.automatic->order), four(*l.automatic),
          fmt::format("{:.3g}", ratio), l.best_key, l.by_reference->chosen, four(*l.by_reference),
          fmt::format("{:.3g}", reference_ratio), four(*l.old_default)};
}

}  // namespace

std::string RunNoiseSweep(const CommonOptions& common, const SimulationResult& clean,
                          const Parameters& truth, Verdict* verdict, nlohmann::json* results) {
  const std::vector<SweepSetting> settings = SweepSettings();
  const SmoothDerivatives smooth = SmoothDerivativeTruth(clean, truth);
  const std::size_t skip = FirstIndexAfter(clean.recording.t, kSkipSeconds);
  // σ × the settings, all on the record noised from --seed.
  Grid grid;
  grid.noise = {{0.0, 1e-7, 1e-6, 1e-5, 1e-4}, 1, true};
  grid.inner = {{"setting", settings.size()}};
  GridStudy<SweepOutcome> study{
      "noise-sweep", "noise sweep", grid,
      [&](const GridPoint& p) {
        return SweepTrial(settings[p.inner[0]], AddNoise(clean.recording, p.sigma_rad, common.base_seed),
                          smooth, skip);
      },
      SweepOutcomeToJson, SweepOutcomeFromJson};
  const StudyResults<SweepOutcome> outcomes = RunStudy(common, study);

  Table csv, predictions, md;
  csv.header = {"sigma_rad", "setting", "order", "theta_d", "psi_d", "theta_dd", "psi_dd", "geometric_mean"};
  predictions.header = {"sigma_rad", "order", "theta_d_predicted", "theta_dd_predicted",
                        "psi_d_predicted", "psi_dd_predicted", "theta_d_measured",
                        "theta_dd_measured", "psi_d_measured", "psi_dd_measured"};
  md.header = {"noise (rad)", "default (auto): chosen for θ", "θ̇ / ψ̇, θ̈ / ψ̈",
               "default / best fixed (geom. mean)", "best fixed setting (with the truth)",
               "its θ̇ / ψ̇, θ̈ / ψ̈", "--order auto: order chosen", "θ̇ / ψ̇, θ̈ / ψ̈",
               "--order auto / best levant order", "best levant order", "--order best: chosen",
               "its θ̇ / ψ̇, θ̈ / ψ̈", "best / best fixed (geom. mean)",
               "levant 5 (the first default): θ̇ / ψ̇, θ̈ / ψ̈"};
  *results = nlohmann::json::array();
  const std::vector<double>& sigmas = grid.noise.sigmas_rad;
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    const SweepOutcome* level = &outcomes.results[s * settings.size()];
    for (std::size_t v = 0; v < settings.size(); ++v) {
      const SweepOutcome& o = level[v];
      const double g = GeometricMean(o.errors);
      csv.rows.push_back({CsvNumber(sigmas[s]), settings[v].key, std::to_string(o.order), CsvNumber(o.errors[0]),
                          CsvNumber(o.errors[1]), CsvNumber(o.errors[2]), CsvNumber(o.errors[3]), CsvNumber(g)});
      results->push_back({{"sigma_rad", sigmas[s]}, {"setting", settings[v].key}, {"order", o.order},
                          {"errors", std::vector<double>(o.errors.begin(), o.errors.end())},
                          {"geometric_mean", g}});
    }
    const Level l = Summarize(sigmas[s], settings, level);
    for (const auto& p : l.automatic->predictions) {
      const SweepOutcome& m = level[static_cast<std::size_t>(p[0]) - kLowestAutomaticOrder];  // levant-n
      predictions.rows.push_back({CsvNumber(sigmas[s]), std::to_string(static_cast<int>(p[0])), CsvNumber(p[1]),
                                  CsvNumber(p[2]), CsvNumber(p[3]), CsvNumber(p[4]), CsvNumber(m.errors[0]),
                                  CsvNumber(m.errors[2]), CsvNumber(m.errors[1]), CsvNumber(m.errors[3])});
    }
    md.rows.push_back(MarkdownRow(l));
    Check(l, verdict);
  }
  WriteText(common.out / "noise_sweep.csv", csv.ToCsv());
  WriteText(common.out / "noise_sweep_predictions.csv", predictions.ToCsv());
  return md.ToMarkdown();
}

}  // namespace hosmid::experiments::differentiator
