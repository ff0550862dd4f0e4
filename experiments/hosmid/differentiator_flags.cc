#include "experiments/hosmid/differentiator_flags.h"

#include <string>
#include <vector>

#include <fmt/format.h>

namespace hosmid::cli {

void AddDifferentiatorFlags(CLI::App* command, DifferentiatorOptions* options) {
  const std::vector<std::string> names = KnownDifferentiatorNames();
  command->add_option("--differentiator", options->name,
                      fmt::format("Differentiator: {} (auto: per channel levant at the automatic "
                                  "order at the sampling floor, else the tuned kalman filter)",
                                  fmt::join(names, " | ")))
      ->check(CLI::IsMember(names))
      ->capture_default_str();
  command
      ->add_option_function<std::string>(
          "--order",
          [options](const std::string& s) {
            options->order = s == "auto" ? kAutomaticOrder
                             : s == "best" ? kBestOrder
                                           : std::stoi(s);
          },
          fmt::format("HOSM differentiator order n (2..7): estimates f .. f^(n); auto = chosen "
                      "from the record's noise and derivative bounds; best = the order and "
                      "filtering order closest to the record's RTS-smoothed derivatives (about "
                      "10x slower); rts-smoother, kalman: the model order (2..5, auto = tuned "
                      "to the record) (default: {})",
                      options->order == kAutomaticOrder ? std::string("auto")
                      : options->order == kBestOrder    ? std::string("best")
                                                        : std::to_string(options->order)))
      ->check(CLI::IsMember({"auto", "best", "2", "3", "4", "5", "6", "7"}));
  command
      ->add_option_function<std::string>(
          "--discretization",
          [options](const std::string& s) { options->discretization = DiscretizationFromString(s); },
          "euler (the paper's) | taylor (Livne-Levant, default)")
      ->check(CLI::IsMember({"euler", "taylor"}));
  command
      ->add_option("--lipschitz", options->lipschitz,
                   "L >= sup|f^(n+1)|, rad/s^(n+1); default: automatic from the record")
      ->check(CLI::PositiveNumber);
  command->add_option("--lipschitz-safety", options->lipschitz_safety_factor,
                      "Automatic L: factor on the estimated bound of f^(n+1)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command->add_flag_function(
      "--no-lipschitz-refinement",
      [options](std::int64_t) { options->refine_lipschitz = false; },
      "Automatic L: use factor x bound, without the forward-backward agreement search");
  command
      ->add_option_function<std::string>(
          "--lipschitz-profile",
          [options](const std::string& s) {
            options->lipschitz_profile = LipschitzProfileUseFromString(s);
          },
          "Automatic L: time-varying L(t) auto (default: when the local bound varies > 10x) "
          "| on | off (one constant L)")
      ->check(CLI::IsMember({"auto", "on", "off"}));
  command
      ->add_option_function<std::string>(
          "--mode",
          [options](const std::string& s) { options->mode = DifferentiationModeFromString(s); },
          "causal | forward-backward (offline, non-causal) | offline (the best of "
          "forward-backward HOSM, savitzky-golay and rts-smoother for the record, chosen "
          "without the truth); default: causal, but offline for identify (there --differentiator "
          "or --order without --mode selects that differentiator, forward-backward for HOSM)")
      ->check(CLI::IsMember({"causal", "forward-backward", "offline"}));
  command->add_option("--filtering-order", options->filtering_order,
                      "Filtering order n_f of the filtering differentiator (n + n_f <= 7)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command
      ->add_option_function<std::string>(
          "--gains", [options](const std::string& s) { options->gain_set = GainSetFromString(s); },
          "levant-yu2018 (default) | levant2003 | user (then --user-gains)")
      ->check(CLI::IsMember({"levant-yu2018", "levant2003", "user"}));
  command
      ->add_option("--user-gains", options->user_gains,
                   "Non-recursive gains lambda~0,...,lambda~N for L = 1 (with --gains user)")
      ->delimiter(',');
  command->add_option("--sg-window", options->savitzky_golay_window,
                      "Savitzky-Golay window, samples (odd; 0 = automatic)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  command->add_option("--sg-order", options->savitzky_golay_polynomial_order,
                      "Savitzky-Golay polynomial order (>= 2)")
      ->check(CLI::Range(2, 12))
      ->capture_default_str();
  command->add_option("--process-noise-factor", options->process_noise_factor,
                      "rts-smoother, kalman at an explicit --order: factor on the process "
                      "noise q = B^2 tau of the record's own model")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command->add_option("--skip", options->skip_s,
                      "Minimum time excluded from the start of the valid window, s")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

}  // namespace hosmid::cli
