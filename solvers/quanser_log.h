#ifndef HOSMID_SOLVERS_QUANSER_LOG_H_
#define HOSMID_SOLVERS_QUANSER_LOG_H_

// The raw layout of the Quanser 3-DOF gyroscope's logs (github.com/AtomskCanti/
// Control-Gyro-with-RL, the author's notebooks), written from a hardware-like record
// (solvers/hardware_record.h) so that the loading path of the real logs can be tested on
// a stand-in: tab-separated, 16 columns, no header, every number printed as C's "%f"
// (six decimals, "-0.000000" for a tiny negative as the logs print them, "0.000000" for
// zero), one row per sample, '\n' line ends. 0-based columns:
//
//   0, 1   0 (unused in the logs)
//   2      outer (red) gimbal angle, deg = −ψ
//   3      red rate, rpm (deg/s ÷ 6): the backward difference of column 2 over the stamps
//          (0 on the first row; the logs' own rate is filtered)
//   4      inner (blue) gimbal angle, deg = θ
//   5      blue rate, rpm, as column 3
//   6      disk angle, deg: the trapezoidal integral of column 7 over the stamps, from 0
//   7      disk speed, rpm = h / disk_inertia · 60 / 2π
//   8      0.001387 (constant in every log; its meaning is not known)
//   9      red command, V = −τ2 / red_torque_constant
//   10     blue command, V = τ1 / blue_torque_constant
//   11     time stamp, µs (the record's t × 1e6, rounded to an integer)
//   12, 13 red and blue references, deg (−ψ_ref, θ_ref; 0 in open loop)
//   14, 15 columns 12 and 13 of the row before (the logs' one-row-late copies)
//
// Reading it back: θ = col4 · π/180, ψ = −col2 · π/180, τ1 = col10 · K_blue,
// τ2 = −col9 · K_red, t = col11 · 1e-6.

#include <filesystem>
#include <string>

#include "solvers/hardware_record.h"

namespace hosmid {

/// The 16 columns of `record` in the Quanser layout, as text.
std::string FormatQuanserLog(const HardwareRecord& record,
                             const HardwareRecordOptions::QuanserLog& layout);

/// FormatQuanserLog written to `path` atomically (core/recording.h WriteFileAtomically).
/// Throws std::invalid_argument on a record whose columns differ in length or have fewer
/// than 2 rows, std::runtime_error on I/O failure.
void WriteQuanserLog(const std::filesystem::path& path, const HardwareRecord& record,
                     const HardwareRecordOptions::QuanserLog& layout);

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_QUANSER_LOG_H_
