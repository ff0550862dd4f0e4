#include "solvers/quanser_log.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "core/recording.h"

namespace hosmid {
namespace {

constexpr double kDegreesPerRadian = 180.0 / std::numbers::pi;
// deg/s per rpm.
constexpr double kDegreesPerSecondPerRpm = 6.0;
// Column 8 of every log.
constexpr double kConstantColumn = 0.001387;

void CheckLengths(const HardwareRecord& r) {
  const Recording& rec = r.recording;
  const std::size_t n = rec.size();
  const std::size_t lengths[] = {rec.theta.size(), rec.psi.size(), rec.tau1.size(),
                                 rec.tau2.size(), r.theta_reference.size(),
                                 r.psi_reference.size(), r.rotor_momentum.size()};
  for (std::size_t length : lengths) {
    if (length != n) throw std::invalid_argument("Quanser log: the record's columns differ in length");
  }
  if (n < 2) throw std::invalid_argument("Quanser log: the record needs at least 2 rows");
}

}  // namespace

std::string FormatQuanserLog(const HardwareRecord& record,
                             const HardwareRecordOptions::QuanserLog& layout) {
  CheckLengths(record);
  const Recording& rec = record.recording;
  const double rpm_per_momentum = 60.0 / (2.0 * std::numbers::pi * layout.disk_inertia);
  std::string out;
  out.reserve(rec.size() * 180);
  double disk_angle = 0.0;
  for (std::size_t k = 0; k < rec.size(); ++k) {
    const double red = -rec.psi[k] * kDegreesPerRadian;
    const double blue = rec.theta[k] * kDegreesPerRadian;
    const double disk_rpm = record.rotor_momentum[k] * rpm_per_momentum;
    double red_rpm = 0.0, blue_rpm = 0.0;
    if (k > 0) {
      const double dt = rec.t[k] - rec.t[k - 1];
      red_rpm = (red + rec.psi[k - 1] * kDegreesPerRadian) / dt / kDegreesPerSecondPerRpm;
      blue_rpm = (blue - rec.theta[k - 1] * kDegreesPerRadian) / dt / kDegreesPerSecondPerRpm;
      disk_angle += 0.5 * (disk_rpm + record.rotor_momentum[k - 1] * rpm_per_momentum) *
                    kDegreesPerSecondPerRpm * dt;
    }
    const std::size_t before = k > 0 ? k - 1 : 0;
    const double columns[16] = {0.0,
                                0.0,
                                red,
                                red_rpm,
                                blue,
                                blue_rpm,
                                disk_angle,
                                disk_rpm,
                                kConstantColumn,
                                -rec.tau2[k] / layout.red_torque_constant,
                                rec.tau1[k] / layout.blue_torque_constant,
                                static_cast<double>(std::llround(rec.t[k] * 1e6)),
                                -record.psi_reference[k] * kDegreesPerRadian,
                                record.theta_reference[k] * kDegreesPerRadian,
                                -record.psi_reference[before] * kDegreesPerRadian,
                                record.theta_reference[before] * kDegreesPerRadian};
    for (int c = 0; c < 16; ++c) {
      // + 0.0: an exact zero prints "0.000000" (a tiny negative "-0.000000", as in the logs).
      out += fmt::format("{:.6f}", columns[c] + 0.0);
      out += c + 1 < 16 ? '\t' : '\n';
    }
  }
  return out;
}

void WriteQuanserLog(const std::filesystem::path& path, const HardwareRecord& record,
                     const HardwareRecordOptions::QuanserLog& layout) {
  WriteFileAtomically(path, FormatQuanserLog(record, layout));
}

}  // namespace hosmid
