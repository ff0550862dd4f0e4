#ifndef HOSMID_CORE_ROTOR_MOMENTUM_H_
#define HOSMID_CORE_ROTOR_MOMENTUM_H_

// The rotor's spin momentum from a logged rotor speed (identify --rotor-inertia;
// docs/model.md, "h from a rotor"): h = J_rotor Ω, held fixed in the fit.
//
// The model takes h constant (docs/conventions.md §1: the rotor spins at a constant
// rate). A rotor that spins up during the log (the Quanser runs: 0 → 200 rpm in the
// first ~2 s) has a smaller h there, so those rows are left out: the running speed
// Ω_run is the median of Ω over the second half of each record; its spin-up ends at
// the first row whose speed is within kSpinUpTolerance of Ω_run, and the record starts
// there (a record need not start at rest). Ω is the median over the rows kept, of all
// records together (one gyroscope, one h); its spread (5th–95th percentile) is
// reported.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "core/recording.h"

namespace hosmid {

/// The spin-up ends when |Ω − Ω_run| ≤ kSpinUpTolerance Ω_run.
inline constexpr double kSpinUpTolerance = 0.05;

struct RotorMomentum {
  double inertia_kg_m2 = 0.0;     // J_rotor, kg·m²
  double speed_rad_s = 0.0;       // Ω, the median after the spin-up, rad/s
  double h = 0.0;                 // J_rotor Ω, N·m·s
  double speed_p5_rad_s = 0.0;    // 5th and 95th percentiles of Ω after the spin-up
  double speed_p95_rad_s = 0.0;
  std::vector<std::size_t> spin_up_rows;  // per record: the rows left out at its start
  std::vector<double> spin_up_end_s;      // per record: the time of its first row kept, s

  /// "h = 0.00554 kg·m² × 20.913 rad/s (199.7 rpm; 5-95 %: 199.7-200.3 rpm) = 0.11586 N·m·s, fixed; spin-up
  /// left out: 48 rows".
  std::string Describe() const;
  /// {"inertia_kg_m2", "speed_rad_s", "speed_rpm", "h", "speed_p5_rad_s", "speed_p95_rad_s",
  ///  "spin_up_rows": [...], "spin_up_end_s": [...]}.
  std::string ToJson() const;
};

/// Measures h from the rotor column of `records` (Recording::rotor_speed_rad_s). Throws
/// std::invalid_argument: an inertia that is not a positive finite number, a record
/// without a rotor column ("… map a rotor column, e.g. 'rotor=7:rpm'"), a rotor that does
/// not spin forward (median speed ≤ 0: the model's h is positive; flip signs in the map).
RotorMomentum MeasureRotorMomentum(std::span<const Recording> records, double inertia_kg_m2);

/// identify's --rotor-inertia: MeasureRotorMomentum on *records, then each record without
/// its spin-up rows (SliceRecording).
RotorMomentum LeaveOutSpinUp(std::vector<Recording>* records, double inertia_kg_m2);

}  // namespace hosmid

#endif  // HOSMID_CORE_ROTOR_MOMENTUM_H_
