#include "experiments/hosmid/simulate_hardware.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "core/recording.h"
#include "solvers/hardware_record.h"
#include "solvers/quanser_log.h"

namespace hosmid::cli {
namespace {

HardwareRecordOptions Options(const HardwareRequest& request) {
  HardwareRecordOptions options;
  if (request.hardware != "quanser") {
    try {
      options = ReadHardwareRecordOptionsJson(request.hardware);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("--hardware: {}", e.what()));
    }
  }
  if (request.parameters) options.parameters = *request.parameters;
  if (request.seed) {
    if (*request.seed > static_cast<std::uint64_t>(std::numeric_limits<int>::max())) {
      throw std::invalid_argument(fmt::format(
          "--seed must be at most {} with --hardware, got {}", std::numeric_limits<int>::max(), *request.seed));
    }
    options.seed = static_cast<int>(*request.seed);
  }
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(fmt::format("--hardware: {}", why));
  return options;
}

// Rows whose command exceeds the amplifier's limit, per channel.
std::size_t Saturated(const std::vector<double>& commands, double limit) {
  if (limit <= 0.0) return 0;
  return static_cast<std::size_t>(std::count_if(commands.begin(), commands.end(),
                                                [limit](double c) { return std::abs(c) > limit; }));
}

void PrintSummary(const HardwareRequest& request, const HardwareRecordOptions& o,
                  const HardwareRecord& r, double elapsed_ms) {
  constexpr double kDegree = std::numbers::pi / 180.0;
  double max_theta = 0.0, max_psi = 0.0;
  for (const State4d& x : r.states) {
    max_theta = std::max(max_theta, std::abs(x[0]));
    max_psi = std::max(max_psi, std::abs(x[2]));
  }
  const Recording& rec = r.recording;
  std::cout << fmt::format(
      "generated {} rows ({} missed) over {:.6g} s at {:.6g} Hz from t = {:.6g} s, {}, seed {}\n"
      "  actuator: delay {:.6g} s ({:.3g} samples), gains {:.6g} / {:.6g}, commands beyond the "
      "limits in {} / {} rows\n"
      "  max |theta| {:.4g} deg, max |psi| {:.4g} deg; CVODE {} steps, {:.1f} ms\n"
      "  wrote {} ({})\n",
      rec.size(), r.missed_samples, rec.t.back() - rec.t.front(), o.sampling.rate_hz, rec.t.front(),
      o.excitation == HardwareExcitation::kStepTracking ? "step tracking" : "multisine", o.seed,
      o.actuator.input_delay, o.actuator.input_delay * o.sampling.rate_hz, o.actuator.tau1_gain,
      o.actuator.tau2_gain, Saturated(rec.tau1, o.actuator.tau1_limit),
      Saturated(rec.tau2, o.actuator.tau2_limit), max_theta / kDegree, max_psi / kDegree,
      r.cvode_steps, elapsed_ms, request.output.string(),
      request.format == RecordFormat::kQuanser ? "Quanser layout" : "recording CSV");
}

}  // namespace

RecordFormat RecordFormatFromString(const std::string& text) {
  if (text == "csv") return RecordFormat::kCsv;
  if (text == "quanser") return RecordFormat::kQuanser;
  throw std::invalid_argument(fmt::format("--format must be csv or quanser, got '{}'", text));
}

void RunSimulateHardware(const HardwareRequest& request) {
  const HardwareRecordOptions options = Options(request);
  const auto started = std::chrono::steady_clock::now();
  const HardwareRecord record = Generate(options);
  const double elapsed_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  if (request.format == RecordFormat::kQuanser) {
    WriteQuanserLog(request.output, record, options.quanser_log);
  } else {
    // Not through WriteRecordingCsv: the stamps are jittered and have gaps, which the
    // uniform-record check refuses (core/recording.h).
    const Recording& rec = record.recording;
    WriteCsvColumns(request.output, {"t", "theta", "psi", "tau1", "tau2"},
                    {&rec.t, &rec.theta, &rec.psi, &rec.tau1, &rec.tau2});
  }
  PrintSummary(request, options, record, elapsed_ms);
}

}  // namespace hosmid::cli
