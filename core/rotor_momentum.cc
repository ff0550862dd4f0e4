#include "core/rotor_momentum.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace hosmid {
namespace {

constexpr double kRpmPerRadPerSecond = 60.0 / (2.0 * std::numbers::pi);

// The q-quantile of v (nearest rank), v not empty.
double Quantile(std::vector<double> v, double q) {
  const auto rank = static_cast<std::ptrdiff_t>(std::lround(q * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + rank, v.end());
  return v[static_cast<std::size_t>(rank)];
}

}  // namespace

RotorMomentum MeasureRotorMomentum(std::span<const Recording> records, double inertia_kg_m2) {
  if (!(inertia_kg_m2 > 0.0) || !std::isfinite(inertia_kg_m2)) {
    throw std::invalid_argument(
        fmt::format("rotor inertia must be a positive number (kg·m²), got {}", inertia_kg_m2));
  }
  RotorMomentum out;
  out.inertia_kg_m2 = inertia_kg_m2;
  std::vector<double> running;
  for (std::size_t r = 0; r < records.size(); ++r) {
    const Recording& record = records[r];
    const std::vector<double>& speed = record.rotor_speed_rad_s;
    if (speed.empty() || speed.size() != record.size()) {
      throw std::invalid_argument(fmt::format(
          "record {}: the rotor inertia needs the rotor's speed: map a rotor column, e.g. 'rotor=7:rpm'", r + 1));
    }
    const std::vector<double> second_half(speed.begin() + static_cast<std::ptrdiff_t>(speed.size() / 2), speed.end());
    const double run = Quantile(second_half, 0.5);
    if (!(run > 0.0)) {
      throw std::invalid_argument(fmt::format(
          "record {}: the rotor does not spin forward (median speed {:.4g} rad/s over its second half); the "
          "model's h is positive: flip the signs in the column map so that it does",
          r + 1, run));
    }
    std::size_t first = 0;
    while (first < speed.size() && std::abs(speed[first] - run) > kSpinUpTolerance * run) ++first;
    out.spin_up_rows.push_back(first);
    out.spin_up_end_s.push_back(record.t[std::min(first, record.size() - 1)]);
    running.insert(running.end(), speed.begin() + static_cast<std::ptrdiff_t>(first), speed.end());
  }
  if (running.empty()) throw std::invalid_argument("rotor inertia: no record given");
  out.speed_rad_s = Quantile(running, 0.5);
  out.speed_p5_rad_s = Quantile(running, 0.05);
  out.speed_p95_rad_s = Quantile(running, 0.95);
  out.h = inertia_kg_m2 * out.speed_rad_s;
  return out;
}

RotorMomentum LeaveOutSpinUp(std::vector<Recording>* records, double inertia_kg_m2) {
  const RotorMomentum rotor = MeasureRotorMomentum(*records, inertia_kg_m2);
  for (std::size_t r = 0; r < records->size(); ++r) {
    Recording& record = (*records)[r];
    if (rotor.spin_up_rows[r] > 0) record = SliceRecording(record, rotor.spin_up_rows[r], record.size());
  }
  return rotor;
}

std::string RotorMomentum::Describe() const {
  std::string rows;
  for (std::size_t r = 0; r < spin_up_rows.size(); ++r) {
    rows += fmt::format("{}{}", r == 0 ? "" : ", ", spin_up_rows[r]);
  }
  return fmt::format(
      "h = {:.4g} kg·m² × {:.5g} rad/s ({:.5g} rpm; 5-95 %: {:.5g}-{:.5g} rpm) = {:.5g} N·m·s, fixed; spin-up "
      "left out: {} rows",
      inertia_kg_m2, speed_rad_s, speed_rad_s * kRpmPerRadPerSecond, speed_p5_rad_s * kRpmPerRadPerSecond,
      speed_p95_rad_s * kRpmPerRadPerSecond, h, rows);
}

std::string RotorMomentum::ToJson() const {
  const nlohmann::json object = {{"inertia_kg_m2", inertia_kg_m2},
                                 {"speed_rad_s", speed_rad_s},
                                 {"speed_rpm", speed_rad_s * kRpmPerRadPerSecond},
                                 {"h", h},
                                 {"speed_p5_rad_s", speed_p5_rad_s},
                                 {"speed_p95_rad_s", speed_p95_rad_s},
                                 {"spin_up_rows", spin_up_rows},
                                 {"spin_up_end_s", spin_up_end_s}};
  return object.dump();
}

}  // namespace hosmid
