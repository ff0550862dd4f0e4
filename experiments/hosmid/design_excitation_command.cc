// hosmid design-excitation: torques that shrink the Cramér–Rao bound under peak-torque
// and peak-angle limits (docs/excitation_design.md, docs/conventions.md §5).
//
//   hosmid design-excitation --output TORQUES.csv [--params paper|FILE.json]
//     [--duration S] [--rate HZ] [--max-torque NM] [--max-angle-deg DEG]
//     [--min-frequency HZ] [--max-frequency HZ] [--criterion minimax|d-optimal]
//     [--prior-spread FRACTION] [--report FILE.json] [--assess-at paper|FILE.json]
//     [--evaluations N] [--frequencies N] [--spacing S] [--fade S] [--design-rate HZ]
//     [--seed N] [--verbose]
//
// Without --max-torque / --max-angle-deg the limits are the default multisine's own peak
// torque and peak angle on the same grid (so the design is compared at equal limits).
// Every option is checked before anything runs; a bad one throws std::invalid_argument
// naming the option (one stderr line, exit 1, no file written). TORQUES.csv (t, tau1,
// tau2) is read by `hosmid simulate --excitation`.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/dynamics.h"
#include "core/excitation.h"
#include "core/parameters.h"
#include "core/recording.h"
#include "experiments/hosmid/commands.h"
#include "experiments/hosmid/number_options.h"
#include "solvers/excitation_design.h"
#include "solvers/simulator.h"
#include "solvers/solver_logging.h"

namespace hosmid::cli {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

struct DesignArguments {
  std::string output;
  std::string params = "paper";
  std::string duration_s = "10";
  std::string rate_hz = "3000";
  std::string max_torque_nm;   // "" = the default multisine's peak torque
  std::string max_angle_deg;   // "" = the default multisine's peak angle
  std::string max_frequency_hz;  // "" = 1.5 × the nutation frequency
  std::string design_rate_hz;    // "" = min(rate, max(1000, 4 × max frequency))
  std::string criterion = "minimax";
  std::string prior_spread = "0";
  std::string report;
  std::string assess_at;  // "" = only the prior; else 'paper' or a parameters JSON
  std::string evaluations = std::to_string(ExcitationDesignOptions{}.max_evaluations);
  std::string frequencies = "6";
  std::string min_frequency_hz;  // "" = 0.5 × the nutation frequency
  std::string spacing_s = "0";
  std::string fade_s = "0.5";
  std::string seed = "1";
  bool verbose = false;  // --verbose: the solvers' own messages and reports on stderr
};

int Count(const std::string& option, const std::string& text, int low, int high) {
  int value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size() || value < low ||
      value > high) {
    throw std::invalid_argument(
        fmt::format("{} must be an integer from {} to {}, got '{}'", option, low, high, text));
  }
  return value;
}

std::filesystem::path OutputFile(const std::string& option, const std::string& text) {
  const std::filesystem::path path(text);
  if (path.empty() || std::filesystem::is_directory(path)) {
    throw std::invalid_argument(fmt::format("{} must name a file, got '{}'", option, text));
  }
  const std::filesystem::path folder =
      path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  if (!std::filesystem::is_directory(folder)) {
    throw std::invalid_argument(
        fmt::format("{}: the folder '{}' does not exist", option, folder.string()));
  }
  return path;
}

// Why a parameter tends to limit the bound (docs/excitation_design.md, "What limits").
std::string WhyLimiting(int parameter) {
  switch (parameter) {
    case 0: return "h is carried by the gyroscopic coupling of every motion";
    case 1:
    case 2:
      return "the inertias are carried by the nutation (h/sqrt(Jy Jz)), which torques near "
             "the nutation frequency ring; the peak-angle limit caps how hard";
    case 3:
    case 5:
      return "the springs need large quasi-static angles, which the peak-angle limit caps";
    case 4:
    case 6:
      return "damping enters the slow gyroscopic motion as psi ~ -(k/h) theta, so its "
             "information is capped by the peak angle";
    default: return "";
  }
}

nlohmann::json AssessmentJson(const ExcitationAssessment& a) {
  nlohmann::json j;
  nlohmann::json crlb;
  for (int i = 0; i < 7; ++i) crlb[std::string(kParameterNames[i])] = a.relative_crlb[i];
  j["relative_crlb_per_rad"] = crlb;
  j["worst_relative_crlb_per_rad"] = a.worst_relative_crlb;
  j["worst_parameter"] = a.worst_parameter >= 0 ? std::string(kParameterNames[a.worst_parameter]) : "";
  j["log_det_relative_covariance_per_rad2"] = a.log_det_relative_covariance;
  j["peak_torque_nm"] = {a.peak_torque_nm[0], a.peak_torque_nm[1]};
  j["peak_angle_deg"] = {a.peak_angle_rad[0] / kDegree, a.peak_angle_rad[1] / kDegree};
  j["regular"] = a.regular;
  return j;
}

// A run's checked request: every option is checked before anything runs.
struct DesignRequest {
  std::filesystem::path output;
  std::optional<std::filesystem::path> report;
  ExcitationDesignOptions options;
  Parameters prior;
  std::optional<Parameters> assess_at;
  // --max-torque, --max-angle-deg (rad) when given; the default multisine's otherwise.
  std::optional<double> max_torque_nm, max_angle_rad;
};

// The options that need no model: files, record grid, fades, given limits, criterion, robust
// prior spread, search budget and start.
void ParseModelFreeOptions(const DesignArguments& a, DesignRequest* request) {
  ExcitationDesignOptions& o = request->options;
  request->output = OutputFile("--output", a.output);
  if (!a.report.empty()) request->report = OutputFile("--report", a.report);
  o.duration_s = Positive("--duration", a.duration_s, "s");
  o.rate_hz = Positive("--rate", a.rate_hz, "Hz");
  o.fade_s = Positive("--fade", a.fade_s, "s");
  if (!(o.duration_s > 2.0 * o.fade_s)) {
    throw std::invalid_argument(fmt::format(
        "--duration {} s must exceed the fade-in plus fade-out (2 x --fade = {} s)", a.duration_s,
        2.0 * o.fade_s));
  }
  if (!a.max_torque_nm.empty()) request->max_torque_nm = Positive("--max-torque", a.max_torque_nm, "N·m");
  if (!a.max_angle_deg.empty()) {
    request->max_angle_rad = Positive("--max-angle-deg", a.max_angle_deg, "deg") * kDegree;
  }
  try {
    o.criterion = ParseDesignCriterion(a.criterion);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("--criterion: {}", e.what()));
  }
  const std::optional<double> spread = ParseNumber(a.prior_spread);
  if (!spread || *spread < 0.0 || *spread >= 0.9) {
    throw std::invalid_argument(
        fmt::format("--prior-spread must be a fraction in [0, 0.9), got '{}'", a.prior_spread));
  }
  o.prior_spread = *spread;
  o.max_evaluations = Count("--evaluations", a.evaluations, 1, 1000000);
  o.frequencies = Count("--frequencies", a.frequencies, 1, 64);
  const std::optional<double> spacing = ParseNumber(a.spacing_s);
  if (!spacing || !(*spacing >= 0.0)) {
    throw std::invalid_argument(
        fmt::format("--spacing must be 0 (automatic) or a positive time in s, got '{}'", a.spacing_s));
  }
  o.spacing_s = *spacing;
  o.seed = static_cast<std::uint64_t>(Count("--seed", a.seed, 0, 1 << 30));
}

// The prior (--params) and --assess-at, then what defaults to the prior's nutation
// frequency: the burst band and the rate of the search grid.
void ParsePriorOptions(const DesignArguments& a, DesignRequest* request) {
  ExcitationDesignOptions& o = request->options;
  auto read_parameters = [](const std::string& option, const std::string& text) {
    try {
      return text == "paper" ? Parameters::Paper() : ReadParametersJson(text);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("{}: {}", option, e.what()));
    }
  };
  request->prior = read_parameters("--params", a.params);
  if (!a.assess_at.empty()) request->assess_at = read_parameters("--assess-at", a.assess_at);
  const double nutation_hz = NutationFrequency(request->prior) / (2.0 * std::numbers::pi);
  o.max_frequency_hz = a.max_frequency_hz.empty()
                           ? 1.5 * nutation_hz
                           : Positive("--max-frequency", a.max_frequency_hz, "Hz");
  o.min_frequency_hz = a.min_frequency_hz.empty()
                           ? std::min(0.5 * nutation_hz, 0.5 * o.max_frequency_hz)
                           : Positive("--min-frequency", a.min_frequency_hz, "Hz");
  o.design_rate_hz = a.design_rate_hz.empty()
                         ? std::min(o.rate_hz, std::max(1000.0, 4.0 * o.max_frequency_hz))
                         : Positive("--design-rate", a.design_rate_hz, "Hz");
}

// The limits: as given, else the default multisine's own on the record grid (peak torque,
// and peak angle on CVODE), so that the design is compared at equal limits.
void SetLimits(DesignRequest* request) {
  ExcitationDesignOptions& o = request->options;
  std::vector<double> grid;
  try {
    grid = UniformTimeGrid(o.duration_s, o.rate_hz);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("--duration, --rate: {}", e.what()));
  }
  std::optional<double>& max_torque = request->max_torque_nm;
  std::optional<double>& max_angle = request->max_angle_rad;
  if (!max_torque || !max_angle) {
    const TorqueProfile u = MultisineExcitation(grid);
    const SimulationResult sim = Simulate(request->prior, u, SimulationOptions{});
    double torque = 0.0, angle = 0.0;
    for (std::size_t k = 0; k < u.size(); ++k) {
      torque = std::max({torque, std::abs(u.tau1[k]), std::abs(u.tau2[k])});
      angle = std::max({angle, std::abs(sim.states[k][0]), std::abs(sim.states[k][2])});
    }
    if (!max_torque) max_torque = torque;
    if (!max_angle) max_angle = angle;
  }
  o.max_torque_nm = *max_torque;
  o.max_angle_rad = *max_angle;
}

DesignRequest CheckedRequest(const DesignArguments& a) {
  DesignRequest request;
  ParseModelFreeOptions(a, &request);
  ParsePriorOptions(a, &request);
  SetLimits(&request);
  std::string why;
  if (!request.options.IsValid(&why)) throw std::invalid_argument(why);
  return request;
}

// The search, its settings and progress on stderr (hosmid's own lines); throws if it failed.
ExcitationDesignResult Design(const Parameters& p, const ExcitationDesignOptions& o) {
  std::cerr << fmt::format(
      "designing {} s at {:g} Hz (search at {:g} Hz): {} criterion, {} frequencies {:g}–{:g} Hz, "
      "max torque {:.4g} N·m, max angle {:.4g} deg, budget {} evaluations\n",
      o.duration_s, o.rate_hz, o.design_rate_hz, DesignCriterionName(o.criterion), o.frequencies,
      o.min_frequency_hz, o.max_frequency_hz, o.max_torque_nm, o.max_angle_rad / kDegree,
      o.max_evaluations);
  const int every = std::max(1, o.max_evaluations / 10);
  ExcitationDesignResult r = DesignExcitation(p, o, [every](int evaluation, double best) {
    if (evaluation % every == 0) {
      std::cerr << fmt::format("  evaluation {}: best criterion {:.6g}\n", evaluation, best);
    }
  });
  if (r.status.code == StatusCode::kFailure) {
    throw std::runtime_error(fmt::format("design failed: {}", r.status.message));
  }
  return r;
}

// The report JSON: the options, the design and the scaled default multisine, the search.
nlohmann::json ReportJson(const DesignArguments& a, const ExcitationDesignOptions& o,
                          const ExcitationDesignResult& r) {
  const ExcitationAssessment& d = r.design;
  const ExcitationAssessment& m = r.reference_assessment;
  nlohmann::json j;
  j["command"] = "design-excitation";
  j["unit"] = "relative CRLB standard deviations per unit measurement noise (sigma = 1 rad): "
              "multiply by sigma in rad";
  j["options"] = {{"params", a.params},
                  {"duration_s", o.duration_s},
                  {"rate_hz", o.rate_hz},
                  {"design_rate_hz", o.design_rate_hz},
                  {"max_torque_nm", o.max_torque_nm},
                  {"max_angle_deg", o.max_angle_rad / kDegree},
                  {"min_frequency_hz", o.min_frequency_hz},
                  {"max_frequency_hz", o.max_frequency_hz},
                  {"frequencies", o.frequencies},
                  {"fade_s", o.fade_s},
                  {"criterion", DesignCriterionName(o.criterion)},
                  {"prior_spread", o.prior_spread},
                  {"robust_vectors", o.prior_spread > 0.0 ? o.robust_vectors : 0},
                  {"evaluations", o.max_evaluations},
                  {"seed", o.seed}};
  j["design"] = AssessmentJson(d);
  j["scaled_default_multisine"] = AssessmentJson(m);
  j["gain_worst_relative_crlb"] = m.worst_relative_crlb / d.worst_relative_crlb;
  j["limiting_parameter"] = d.worst_parameter >= 0 ? std::string(kParameterNames[d.worst_parameter]) : "";
  j["limiting_reason"] = WhyLimiting(d.worst_parameter);
  j["frequencies_hz"] = r.frequencies_hz;
  j["segments"] = r.segments;
  j["spacing_s"] = r.spacing_s;
  j["coefficients"] = r.coefficients;
  j["slew_time_s"] = r.slew_time_s;
  j["angle_scale"] = r.angle_scale;
  j["search"] = {{"status", r.status.message},
                 {"evaluations", r.evaluations},
                 {"criterion", r.design_criterion},
                 {"scaled_default_criterion", r.reference_criterion}};
  j["design_time_s"] = r.seconds;
  return j;
}

// The design and the multisine scaled at the prior, both evaluated at other parameters
// (e.g. the truth of a simulation study): the bound and the limits reached there, into
// the report (j["assessed_at"]); returns the summary's line.
std::string AssessAt(const std::string& name, const Parameters& at_parameters, const ExcitationDesignResult& r,
                     nlohmann::json* j) {
  const ExcitationAssessment at = AssessExcitation(at_parameters, r.torques);
  const ExcitationAssessment reference_at = AssessExcitation(at_parameters, r.reference);
  (*j)["assessed_at"] = {{"params", name},
                         {"design", AssessmentJson(at)},
                         {"scaled_default_multisine", AssessmentJson(reference_at)},
                         {"gain_worst_relative_crlb", reference_at.worst_relative_crlb / at.worst_relative_crlb}};
  return fmt::format(
      "  at {}: worst {:.4g} ({}) vs {:.4g}: {:.2f}x lower; peak angle theta {:.4g}, psi {:.4g} "
      "deg\n",
      name, at.worst_relative_crlb, kParameterNames[std::max(0, at.worst_parameter)],
      reference_at.worst_relative_crlb, reference_at.worst_relative_crlb / at.worst_relative_crlb,
      at.peak_angle_rad[0] / kDegree, at.peak_angle_rad[1] / kDegree);
}

// The summary on stdout: the bound of the design against the scaled default multisine.
void PrintSummary(const DesignRequest& request, const ExcitationDesignResult& r, const std::string& assessed_line) {
  const ExcitationDesignOptions& o = request.options;
  const ExcitationAssessment& d = r.design;
  const ExcitationAssessment& m = r.reference_assessment;
  std::string line;
  for (int i = 0; i < 7; ++i) {
    line += fmt::format(" {} {:.3g}/{:.3g}", kParameterNames[i], d.relative_crlb[i],
                        m.relative_crlb[i]);
  }
  std::cout << fmt::format(
      "designed {} samples in {:.1f} s ({} evaluations, {})\n"
      "  relative CRLB per rad of noise, design/scaled default multisine:{}\n"
      "  worst {:.4g} ({}) vs {:.4g} ({}): {:.2f}x lower\n"
      "  peak torque {:.4g}, {:.4g} N·m; peak angle theta {:.4g}, psi {:.4g} deg (limits {:.4g} "
      "N·m, {:.4g} deg)\n"
      "{}"
      "  wrote {}{}\n",
      r.torques.size(), r.seconds, r.evaluations, r.status.message, line, d.worst_relative_crlb,
      kParameterNames[std::max(0, d.worst_parameter)], m.worst_relative_crlb,
      kParameterNames[std::max(0, m.worst_parameter)], m.worst_relative_crlb / d.worst_relative_crlb,
      d.peak_torque_nm[0], d.peak_torque_nm[1], d.peak_angle_rad[0] / kDegree,
      d.peak_angle_rad[1] / kDegree, o.max_torque_nm, o.max_angle_rad / kDegree, assessed_line,
      request.output.string(),
      request.report ? ", " + request.report->string() : std::string());
}

void RunDesign(const DesignArguments& a) {
  // 1. Check every option before doing anything.
  const DesignRequest request = CheckedRequest(a);
  const ExcitationDesignOptions& o = request.options;

  // 2. Design.
  const ExcitationDesignResult r = Design(request.prior, o);

  // 3. Write (the report first: the torques file is the one a caller waits for).
  nlohmann::json j = ReportJson(a, o, r);
  std::string assessed_line;
  if (request.assess_at) assessed_line = AssessAt(a.assess_at, *request.assess_at, r, &j);
  const ExcitationAssessment& d = r.design;
  const ExcitationAssessment& m = r.reference_assessment;
  if (!(d.worst_relative_crlb < m.worst_relative_crlb)) {
    // A small budget leaves the start's full-torque levels in the fades, which set the scale.
    std::cerr << fmt::format(
        "hosmid: warning: the design's worst bound ({:.4g}) is not below the scaled default "
        "multisine's ({:.4g}); raise --evaluations (now {})\n",
        d.worst_relative_crlb, m.worst_relative_crlb, o.max_evaluations);
  }
  if (request.report) WriteFileAtomically(*request.report, j.dump(2) + "\n");
  WriteCsvColumns(request.output, {"t", "tau1", "tau2"}, {&r.torques.t, &r.torques.tau1, &r.torques.tau2});
  PrintSummary(request, r, assessed_line);
}

}  // namespace

void AddDesignExcitationCommand(CLI::App& app) {
  auto args = std::make_shared<DesignArguments>();
  CLI::App* cmd = app.add_subcommand(
      "design-excitation", "Design torques that minimize the Cramér–Rao bound under limits");
  KeepArgumentsAlive(cmd, args);
  cmd->add_option("--output", args->output, "Torque CSV to write (t, tau1, tau2)")->required();
  cmd->add_option("--params", args->params, "Prior parameters: 'paper' (Eq. 35) or a JSON file")
      ->capture_default_str();
  cmd->add_option("--duration", args->duration_s, "Record length, s")->capture_default_str();
  cmd->add_option("--rate", args->rate_hz, "Sample rate, Hz")->capture_default_str();
  cmd->add_option("--max-torque", args->max_torque_nm,
                  "Peak |tau1|, |tau2|, N·m (default: the default multisine's)");
  cmd->add_option("--max-angle-deg", args->max_angle_deg,
                  "Peak |theta|, |psi| on the nonlinear response, deg (default: the default "
                  "multisine's)");
  cmd->add_option("--max-frequency", args->max_frequency_hz,
                  "Highest burst frequency, Hz (default: 1.5 x the nutation frequency)");
  cmd->add_option("--min-frequency", args->min_frequency_hz,
                  "Lowest burst frequency, Hz (default: 0.5 x the nutation frequency)");
  cmd->add_option("--criterion", args->criterion, "minimax | d-optimal")->capture_default_str();
  cmd->add_option("--prior-spread", args->prior_spread,
                  "Robust design: worst case over the prior and vectors at (1 +- FRACTION) x "
                  "prior (0 = the prior only)")
      ->capture_default_str();
  cmd->add_option("--report", args->report, "Report JSON to write");
  cmd->add_option("--assess-at", args->assess_at,
                  "Also evaluate the design and the scaled multisine at these parameters "
                  "('paper' or a JSON file), e.g. the truth when --params is a guess");
  cmd->add_option("--evaluations", args->evaluations,
                  "Budget of criterion + gradient evaluations (three L-BFGS stages)")
      ->capture_default_str();
  cmd->add_option("--frequencies", args->frequencies,
                  "Burst frequencies per channel, evenly spaced from --min-frequency to "
                  "--max-frequency")
      ->capture_default_str();
  cmd->add_option("--spacing", args->spacing_s,
                  "Atom spacing, s: torque levels this long, bursts twice as long (0 = "
                  "max(slew time / 20, 2.5 / min frequency), slew time 2 theta_max h / tau_max)")
      ->capture_default_str();
  cmd->add_option("--fade", args->fade_s, "Raised-cosine fade-in and fade-out, s each")
      ->capture_default_str();
  cmd->add_option("--design-rate", args->design_rate_hz,
                  "Rate of the grid the search evaluates the criterion on, Hz (default: "
                  "min(rate, max(1000, 4 x max frequency)))");
  cmd->add_option("--seed", args->seed, "Seed of the robust parameter vectors and of the start's burst phases")
      ->capture_default_str();
  cmd->add_flag("--verbose", args->verbose,
                "Show the solvers' own output on stderr: NLopt's result per L-BFGS stage, CVODE's messages "
                "(default: quiet)");
  cmd->callback([args] {
    SetSolverVerbose(args->verbose);
    RunDesign(*args);
  });
}

}  // namespace hosmid::cli
