#include "experiments/exp_validation_support.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "experiments/support/plots.h"
#include "experiments/support/trials.h"

namespace hosmid::experiments::validation {
namespace {

// An outcome through the trial files (experiments/support/trials.h): every field the
// statistics read.
nlohmann::json OutcomeToJson(const Outcome& o) {
  return {{"validated", o.validated}, {"status", o.status}, {"fit_theta", o.fit_theta}, {"fit_psi", o.fit_psi},
          {"rms_to_noise", o.rms_to_noise}, {"white", o.white}, {"uncorrelated", o.uncorrelated},
          {"consistent", o.consistent}, {"relative_error", ParameterVectorJson(o.relative_error)},
          {"error", ParameterVectorJson(o.error)}};
}

Outcome OutcomeFromJson(const nlohmann::json& j) {
  Outcome o;
  o.validated = j.at("validated").get<bool>();
  o.status = j.at("status").get<std::string>();
  o.fit_theta = TrialDouble(j.at("fit_theta"));
  o.fit_psi = TrialDouble(j.at("fit_psi"));
  o.rms_to_noise = TrialDouble(j.at("rms_to_noise"));
  o.white = j.at("white").get<bool>();
  o.uncorrelated = j.at("uncorrelated").get<bool>();
  o.consistent = j.at("consistent").get<bool>();
  o.relative_error = ParameterVectorFromJson(j.at("relative_error"));
  o.error = ParameterVectorFromJson(j.at("error"));
  return o;
}

// One (row, model) of summary.csv and of the Markdown table.
struct Entry {
  const Row* row;
  std::size_t model;
  const Cell& cell() const { return row->cells[model]; }
};

std::vector<Entry> Entries(const std::vector<Row>& rows, std::size_t models) {
  std::vector<Entry> entries;
  for (const Row& r : rows) {
    for (std::size_t m = 0; m < models; ++m) entries.push_back({&r, m});
  }
  return entries;
}

void WriteSummary(const CommonOptions& common, const Context& context, const std::vector<Row>& rows) {
  const std::size_t oe = context.pipelines.size() - 1;
  auto number = [](double Cell::*field) {
    return [field](const Entry& e) { return CsvNumber(e.cell().*field); };
  };
  Columns<Entry> columns{
      {"sigma_rad", [](const Entry& e) { return CsvNumber(e.row->sigma); }},
      {"variant", [](const Entry& e) { return std::string(kVariants[e.row->variant]); }},
      {"model", [&context](const Entry& e) { return context.keys[e.model]; }},
      {"trials", [](const Entry& e) { return std::to_string(e.cell().trials); }},
      {"validated", [](const Entry& e) { return std::to_string(e.cell().validated); }},
      {"fit_percent_theta", number(&Cell::fit_theta)},
      {"fit_percent_psi", number(&Cell::fit_psi)},
      {"misfit_percent", number(&Cell::misfit)},
      {"residual_rms_to_noise", number(&Cell::rms_to_noise)},
      {"whiteness_passed", number(&Cell::white)},
      {"input_correlation_passed", number(&Cell::uncorrelated)},
      {"consistent", number(&Cell::consistent)},
      {"worst_relative_rmse", [](const Entry& e) { return CsvNumber(e.cell().worst_relative_rmse()); }}};
  AddParameterColumns<Entry>(&columns, "relative_rmse_", [](const Entry& e) { return e.cell().relative_rmse; },
                             CsvNumber);
  AddParameterColumns<Entry>(
      &columns, "rmse_to_crlb_",
      [oe](const Entry& e) {
        return e.model == oe ? e.cell().efficiency : ParameterVector::Constant(std::nan(""));
      },
      CsvNumber);
  WriteText(common.out / "summary.csv", MakeTable(columns, Entries(rows, context.keys.size())).ToCsv());
}

// trials.csv, and the plot's data ranking.csv (one row per validated (trial, variant, pipeline)).
void WriteTrials(const CommonOptions& common, const Context& context,
                 const StudyResults<SeedOutcomes>& results) {
  Table trial_csv;
  trial_csv.header = {"sigma_rad", "seed", "variant", "model", "status", "validated", "fit_percent_theta",
                      "fit_percent_psi", "residual_rms_to_noise", "whiteness_passed", "input_correlation_passed",
                      "consistent", "worst_relative_error"};
  Table plot;
  plot.header = {"worst_relative_error_percent", "misfit_percent", "model_index", "sigma_index", "variant"};
  for (std::size_t i = 0; i < results.points.size(); ++i) {
    const GridPoint& t = results.points[i];
    for (int variant = 0; variant < 2; ++variant) {
      for (std::size_t m = 0; m < context.keys.size(); ++m) {
        const Outcome& o = results.results[i][static_cast<std::size_t>(variant)][m];
        trial_csv.rows.push_back({CsvNumber(t.sigma_rad), std::to_string(t.seed), kVariants[variant],
                                  context.keys[m], o.status, o.validated ? "1" : "0", CsvNumber(o.fit_theta),
                                  CsvNumber(o.fit_psi), CsvNumber(o.rms_to_noise), o.white ? "1" : "0",
                                  o.uncorrelated ? "1" : "0", o.consistent ? "1" : "0",
                                  CsvNumber(o.worst_relative_error())});
        if (o.validated && m < context.pipelines.size() && std::isfinite(o.worst_relative_error())) {
          plot.rows.push_back({CsvNumber(100.0 * o.worst_relative_error()), CsvNumber(std::max(o.misfit(), 1e-6)),
                               std::to_string(m), std::to_string(t.noise), std::to_string(variant)});
        }
      }
    }
  }
  WriteText(common.out / "trials.csv", trial_csv.ToCsv());
  WriteText(common.out / "ranking.csv", plot.ToCsv());
}

// Validation misfit against the worst parameter error, one point per trial; the truth's
// mean misfit (the noise floor) as a dashed line per σ.
void PlotRanking(const CommonOptions& common, const Spec& spec, const Context& context,
                 const std::vector<Row>& rows) {
  const char* colors[] = {"#d62728", "#ff7f0e", "#bcbd22", "#1f77b4", "#9467bd", "#2ca02c", "#17becf", "#8c564b"};
  const std::vector<double>& sigmas = context.sigmas;
  const std::size_t truth = context.pipelines.size();
  std::string marks;
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    marks += fmt::format("{}{} σ = {:g}", s ? ", " : "", s == 0 ? "●" : s == 1 ? "■" : "▲", sigmas[s]);
  }
  std::string script = GnuplotPreamble("ranking", 1600, 650);
  script += fmt::format(
      "set datafile separator ','\nset multiplot layout 1,2 title \"Held-out validation misfit against the "
      "worst parameter error, one point per seed ({} seeds; {:g} s fitting record at {:g} Hz; {})\" font ',13'\n"
      "set logscale xy\nset format x '10^{{%L}}'\nset format y '10^{{%L}}'\n"
      "set xlabel 'worst relative parameter error max_i |p̂_i − p_i|/|p_i| (%)'\n"
      "set ylabel '100 − fit % (mean of θ, ψ)'\nset key top left font ',10' box opaque\n",
      common.seeds, spec.duration_s, spec.rate_hz, marks);
  for (int variant = 0; variant < 2; ++variant) {
    script += fmt::format("set title '{}'\n", variant == 0 ? fmt::format("independent record ({:g} s, new phases)",
                                                                          spec.held_out_s)
                                                            : std::string("last 30 % of the record"));
    script += "plot ";
    bool first = true;
    for (std::size_t s = 0; s < sigmas.size(); ++s) {
      const double floor = rows[2 * s + static_cast<std::size_t>(variant)].cells[truth].misfit;
      if (std::isfinite(floor) && floor > 0.0) {
        script += fmt::format("{}{} w l dt 2 lw 2 lc rgb '{}' t 'true model, σ = {:g}'", first ? "" : ", ", floor,
                              s == 0 ? "black" : "#777777", sigmas[s]);
        first = false;
      }
      for (std::size_t m = 0; m < context.pipelines.size(); ++m) {
        script += fmt::format(
            "{}'ranking.csv' u ($3=={} && $4=={} && $5=={} ? $1 : 1/0):2 skip 1 w p pt {} ps 1.2 lc rgb '{}' {}",
            first ? "" : ", ", m, s, variant, s == 0 ? 7 : s == 1 ? 5 : 9, colors[m % 8],
            s == 0 ? fmt::format("t '{}'", context.keys[m]) : std::string("notitle"));
        first = false;
      }
    }
    script += "\n";
  }
  script += "unset multiplot\n";
  RunGnuplot(common.out, "ranking", script);
}

// The validation table, the ranking table and the parameter errors table.
std::string Tables(const Context& context, const std::vector<Row>& rows) {
  const std::size_t oe = context.pipelines.size() - 1, truth = context.pipelines.size();
  const Columns<Entry> validation{
      {"σ (rad)", [](const Entry& e) { return ShortNumber(e.row->sigma); }},
      {"variant", [](const Entry& e) { return std::string(kVariants[e.row->variant]); }},
      {"model", [&context](const Entry& e) { return context.keys[e.model]; }},
      {"validated", [](const Entry& e) { return fmt::format("{}/{}", e.cell().validated, e.cell().trials); }},
      {"fit % θ", [](const Entry& e) { return Fit(e.cell().fit_theta); }},
      {"fit % ψ", [](const Entry& e) { return Fit(e.cell().fit_psi); }},
      {"RMS / noise", [](const Entry& e) { return ShortNumber(e.cell().rms_to_noise); }},
      {"white", [](const Entry& e) { return Fraction(e.cell().white); }},
      {"uncorrelated", [](const Entry& e) { return Fraction(e.cell().uncorrelated); }},
      {"consistent", [](const Entry& e) { return Fraction(e.cell().consistent); }},
      {"worst rel. RMSE",
       [truth](const Entry& e) { return e.model == truth ? "0" : FormatPercent(e.cell().worst_relative_rmse()); }},
      {"output-error RMSE / CRLB (worst)",
       [oe](const Entry& e) { return e.model == oe ? ShortNumber(e.cell().efficiency.maxCoeff()) : std::string(); }}};

  Table md_errors;
  md_errors.header = {"σ (rad)", "variant", "model"};
  for (std::string_view name : kParameterNames) md_errors.header.emplace_back(name);
  Table md_rank;
  md_rank.header = {"σ (rad)", "variant", "order by misfit (best first)", "order by worst error (best first)",
                    "Spearman ρ", "pairs ordered alike per trial"};
  for (const Row& row : rows) {
    for (std::size_t m = 0; m <= oe; ++m) {
      std::vector<std::string> line{ShortNumber(row.sigma), kVariants[row.variant], context.keys[m]};
      for (int k = 0; k < 7; ++k) line.push_back(FormatPercent(row.cells[m].relative_rmse[k]));
      md_errors.rows.push_back(std::move(line));
    }
    std::vector<std::string> line{ShortNumber(row.sigma), kVariants[row.variant], "output-error RMSE / CRLB"};
    for (int k = 0; k < 7; ++k) line.push_back(ShortNumber(row.cells[oe].efficiency[k]));
    md_errors.rows.push_back(std::move(line));

    std::vector<std::size_t> by_misfit(oe + 1), by_error(oe + 1);
    for (std::size_t m = 0; m <= oe; ++m) by_misfit[m] = by_error[m] = m;
    std::stable_sort(by_misfit.begin(), by_misfit.end(),
                     [&](std::size_t a, std::size_t b) { return row.RankedMisfit(a) < row.RankedMisfit(b); });
    std::stable_sort(by_error.begin(), by_error.end(), [&](std::size_t a, std::size_t b) {
      return row.cells[a].worst_relative_rmse() < row.cells[b].worst_relative_rmse();
    });
    auto names = [&](const std::vector<std::size_t>& order) {
      std::string text;
      for (std::size_t i = 0; i < order.size(); ++i) text += (i ? " < " : "") + context.keys[order[i]];
      return text;
    };
    md_rank.rows.push_back({ShortNumber(row.sigma), kVariants[row.variant], names(by_misfit), names(by_error),
                            ShortNumber(row.rho), Fraction(row.concordance)});
  }
  return MakeTable(validation, Entries(rows, context.keys.size())).ToMarkdown() +
         "\n## Does the validation misfit rank the estimators as their errors do?\n\n" +
         "Misfit = 100 − fit % (mean of θ and ψ); a model not validated in every seed ranks last.\n\n" +
         md_rank.ToMarkdown() + "\n## Relative RMS parameter errors\n\n" + md_errors.ToMarkdown();
}

}  // namespace

nlohmann::json SeedOutcomesToJson(const SeedOutcomes& s) {
  nlohmann::json j = nlohmann::json::array();
  for (const std::vector<Outcome>& variant : s) {
    nlohmann::json v = nlohmann::json::array();
    for (const Outcome& o : variant) v.push_back(OutcomeToJson(o));
    j.push_back(v);
  }
  return j;
}

SeedOutcomes SeedOutcomesFromJson(const nlohmann::json& j) {
  SeedOutcomes s;
  for (std::size_t variant = 0; variant < 2; ++variant) {
    for (const nlohmann::json& o : j.at(variant)) s[variant].push_back(OutcomeFromJson(o));
  }
  return s;
}

std::string Fraction(double f) { return std::isfinite(f) ? fmt::format("{:.0f} %", 100.0 * f) : "n/a"; }
std::string Fit(double f) { return std::isfinite(f) ? fmt::format("{:.4f}", f) : "n/a"; }

nlohmann::json Json(const CommonOptions& common, const Spec& spec, const Context& context,
                    const std::vector<Row>& rows) {
  const std::size_t oe = context.pipelines.size() - 1;
  nlohmann::json json;
  json["config"] = CommonConfigJson(common);
  json["config"]["duration_s"] = spec.duration_s;
  json["config"]["held_out_duration_s"] = spec.held_out_s;
  json["config"]["rate_hz"] = spec.rate_hz;
  json["config"]["sigmas_rad"] = spec.sigmas;
  json["config"]["fit_fraction"] = kFitFraction;
  json["config"]["pipelines"] = PipelinesConfigJson(context.pipelines, false);
  for (const Row& row : rows) {
    const std::string variant = kVariants[row.variant];
    json["results"]["ranking"].push_back({{"sigma_rad", row.sigma}, {"variant", variant},
                                          {"spearman_rho", row.rho}, {"pair_concordance", row.concordance}});
    for (std::size_t m = 0; m < context.keys.size(); ++m) {
      const Cell& c = row.cells[m];
      nlohmann::json j{{"sigma_rad", row.sigma},     {"variant", variant},
                       {"model", context.keys[m]},   {"trials", c.trials},
                       {"validated", c.validated},   {"fit_percent_theta", c.fit_theta},
                       {"fit_percent_psi", c.fit_psi}, {"misfit_percent", c.misfit},
                       {"residual_rms_to_noise", c.rms_to_noise}, {"whiteness_passed", c.white},
                       {"input_correlation_passed", c.uncorrelated}, {"consistent", c.consistent}};
      j["relative_rmse"] = ParameterObjectJson(c.relative_rmse);
      if (m == oe) j["rmse_to_crlb"] = ParameterObjectJson(c.efficiency);
      json["results"]["cells"].push_back(j);
    }
  }
  return json;
}

std::string WriteReport(const CommonOptions& common, const Spec& spec, const Context& context,
                        const StudyResults<SeedOutcomes>& results, const std::vector<Row>& rows,
                        const Verdict& verdict) {
  WriteSummary(common, context, rows);
  WriteTrials(common, context, results);
  PlotRanking(common, spec, context, rows);
  std::string markdown = fmt::format(
      "# Held-out validation of every estimator ({})\n\n"
      "Paper gyroscope; fitting record: docs/conventions.md §4 multisine, {:g} s at {:g} Hz; {} seeds per noise "
      "level. Each model is validated (estimators/validation.h: x(t_0) fitted, tests at an overall 1 %) on "
      "**independent** — a {:g} s record of the same multisine frequencies with random phases and new noise — or, "
      "identified on the first 70 % of the record, on its **last 30 %**. `truth` is the true model on the same "
      "held-out records. Fit % and RMS / noise are means over the validated models; white, uncorrelated, consistent "
      "the fraction of all seeds; worst rel. RMSE the largest over the seven parameters of the relative RMS "
      "error.\n\n## Validation beside the parameter errors\n\n",
      common.name, spec.duration_s, spec.rate_hz, common.seeds, spec.held_out_s);
  markdown += Tables(context, rows) + "\n## Pass criterion\n\n" + verdict.ToMarkdown();
  WriteText(common.out / "validation.md", markdown);
  return markdown;
}

}  // namespace hosmid::experiments::validation
