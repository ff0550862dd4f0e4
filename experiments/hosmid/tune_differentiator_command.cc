// hosmid tune-differentiator: tunes the Levant differentiator's gains for L = 1 by
// simulation with NLopt (the paper's §IV.C; solvers/differentiator_tuning.h) and prints
// the tuned gains next to the published ones, optionally as JSON.

#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/recording.h"
#include "experiments/hosmid/commands.h"
#include "solvers/differentiator_tuning.h"

namespace hosmid::cli {
namespace {

struct TuneArguments {
  DifferentiatorTuningOptions options;
  std::string output;
};

std::string Join(const std::vector<double>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += fmt::format("{}{:.4g}", i ? ", " : "", v[i]);
  return s;
}

void RunTune(const TuneArguments& a) {
  const DifferentiatorTuningResult r = TuneDifferentiatorGains(a.options);
  std::cout << fmt::format(
      "tuned order {} ({}), L = 1, tau = {:g} s, noise sigma = {:g}, {} signals, {} "
      "evaluations: {}\n",
      a.options.order, ToString(a.options.discretization), a.options.sample_time_s,
      a.options.noise_sigma, a.options.signals, r.evaluations, r.status.message);
  std::cout << fmt::format("  published {:<14} recursive [{}]  non-recursive [{}]\n",
                           ToString(a.options.reference_gains), Join(r.published_recursive),
                           Join(r.published_non_recursive));
  std::cout << fmt::format("  tuned                    recursive [{}]  non-recursive [{}]\n",
                           Join(r.tuned_recursive), Join(r.tuned_non_recursive));
  std::cout << fmt::format("  worst max error z1, z2: published [{}], tuned [{}]; cost {:.4g} "
                           "(1 = published)\n",
                           Join(r.published_errors), Join(r.tuned_errors), r.tuned_cost);
  if (!a.output.empty()) {
    nlohmann::json j;
    j["order"] = a.options.order;
    j["discretization"] = std::string(ToString(a.options.discretization));
    j["sample_time_s"] = a.options.sample_time_s;
    j["noise_sigma"] = a.options.noise_sigma;
    j["published"] = {{"gain_set", std::string(ToString(a.options.reference_gains))},
                      {"recursive", r.published_recursive},
                      {"non_recursive", r.published_non_recursive},
                      {"worst_errors", r.published_errors}};
    j["tuned"] = {{"recursive", r.tuned_recursive},
                  {"non_recursive", r.tuned_non_recursive},
                  {"worst_errors", r.tuned_errors},
                  {"cost", r.tuned_cost}};
    j["evaluations"] = r.evaluations;
    j["message"] = r.status.message;
    WriteFileAtomically(a.output, j.dump(2) + "\n");
    std::cout << fmt::format("  wrote {}\n", a.output);
  }
  if (!r.status.usable()) throw std::runtime_error(r.status.message);
}

}  // namespace

void AddTuneDifferentiatorCommand(CLI::App& app) {
  auto args = std::make_shared<TuneArguments>();
  DifferentiatorTuningOptions& o = args->options;
  CLI::App* cmd = app.add_subcommand(
      "tune-differentiator",
      "Tune Levant differentiator gains for L = 1 by simulation (NLopt), next to the published");
  KeepArgumentsAlive(cmd, args);
  cmd->add_option("--order", o.order, "Differentiator order n (2..7)")
      ->check(CLI::Range(2, 7))->capture_default_str();
  cmd->add_option_function<std::string>(
         "--discretization",
         [&o](const std::string& s) { o.discretization = DiscretizationFromString(s); },
         "euler | taylor (default)")
      ->check(CLI::IsMember({"euler", "taylor"}));
  cmd->add_option_function<std::string>(
         "--gains", [&o](const std::string& s) { o.reference_gains = GainSetFromString(s); },
         "Published set to start from: levant-yu2018 (default) | levant2003")
      ->check(CLI::IsMember({"levant-yu2018", "levant2003"}));
  cmd->add_option("--sample-time", o.sample_time_s, "Sample time of the reference signals, s")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--noise", o.noise_sigma, "1-sigma Gaussian noise for L = 1")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--signals", o.signals, "Number of reference signals")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--duration", o.duration_s, "Length of each reference signal, s")
      ->capture_default_str();
  cmd->add_option("--skip", o.skip_s, "Convergence time excluded from the score, s")
      ->capture_default_str();
  cmd->add_option("--bound-factor", o.bound_factor,
                  "Search within [1/f, f] x the published recursive gains")
      ->capture_default_str();
  cmd->add_option("--max-evaluations", o.max_evaluations, "NLopt evaluation budget")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--seed", o.seed, "Seed of the signals and noise")->capture_default_str();
  cmd->add_option("--output", args->output, "Also write the result as JSON");
  cmd->callback([args] { RunTune(*args); });
}

}  // namespace hosmid::cli
