#ifndef HOSMID_SOLVERS_HARDWARE_RECORD_H_
#define HOSMID_SOLVERS_HARDWARE_RECORD_H_

// Hardware-like records: stand-ins for the logs of a real gimbaled gyroscope (the Quanser
// 3-DOF gyroscope's runs), generated with a known truth for tests and studies
// (docs/model.md, "Hardware-like records").
//
// The generator simulates the rig's actuator, sensors, logger and controller itself —
// independently of the model extensions of the fit (docs/conventions.md §1a: delay, gain,
// saturation), which it is the truth for:
//
//   sample instants  t_k = t_start + k T + T σ_j n_k (n_k ~ N(0, 1), clipped at ±4; the
//                    first row at t_start exactly), each nominal sample but the first and
//                    the last skipped with probability p_miss (no measurement, no command,
//                    no row: the command before it stays on through the gap);
//   logged stamps    t_k rounded to stamp_resolution_s;
//   measured angles  y_k = Q(θ(t_k) + offset + σ n), Q rounding to the encoder quantum;
//   command          c_k: the multisine at t_k, or the step-tracking controller below,
//                    clipped to the logged range ±command_limit (what the log holds, N·m at
//                    the nominal torque constant);
//   applied torque   τa(t) = gain · clip(c_k, ±limit) for t ∈ [t_k + d, t_{k+1} + d)
//                    (zero before the first command acts), d = input_delay: fractional, the
//                    torque switches exactly at t_k + d (negative: the command leads its
//                    row, as on the Quanser logs);
//   truth            the CVODE simulator (solvers/simulator.h) over the merged grid of the
//                    sample instants and the switch instants: the torque profile's rows are
//                    its breakpoints, each interval integrated on its own with its held
//                    torque; one Simulate call per row interval (the closed loop needs
//                    the angles of a row before the commands after it), states read at the
//                    true sample instants.
//
// Closed loop (step tracking). Row by row: the command of row k is computed from the
// measured angles of row k itself when d ≥ 0 (it goes out d after its angle was read),
// else of the latest row at or before t_k + d (the row before when −T < d < 0; the first
// row for commands that act before it), as the sampled-data MIMO PD law
//   c = −Kp (y − r) − Kd (y − y_prev) / (t − t_prev)
// with r the reference of the command's row, (y, t) the measured angles and stamp of the
// row read and (y_prev, t_prev) those of the row before it (ẏ = 0 on the first row). The
// reference steps every step_interval_s through the cycle ψ → psi_step, ψ → 0,
// θ → theta_step, θ → 0 (one gimbal deflected at a time, as in the logs). The default
// gains were chosen for the default gyroscope on its discrete-time linearization (exact
// zero-order hold, the delay, the backward difference), at rest and at θ = 60°: the
// closed loop decays at ≥ 1.8 /s (2.4 /s with the defaults) at 50 and 20 Hz, for d from
// −0.9 T to +0.3 T and gains 1 … 2.2 on τ1. They use the gyroscopic cross-coupling
// (Kp12 ≈ h × 1 /s: a torque on θ moves ψ). Other gyroscopes need their own gains. The
// integrated truth settles within 0.15° of each step, 1 s before the next, at 50 and 20 Hz.
// During a spin-up with h ≲ 0.01 N·m·s the default loop grows at ≤ 0.12 /s (a record at
// rest with zero references stays at rest).
//
// Rotor spin-up (optional): h(t) = h · min(1, (t − t_0) / spin_up_s), held over each row
// interval at its value at the interval's middle (a staircase, one step per row); the
// reaction torque of the spin motor (ḣ along the rotor axis, ∝ sin θ on the yaw gimbal) is
// neglected.
//
// Deterministic for a seed: one std::mt19937_64 draws the sample instants (jitter, then
// the miss, per nominal sample), then the noise of θ and ψ row by row.

#include <cstddef>
#include <cstdint>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/dynamics.h"
#include "core/excitation.h"
#include "core/options_visitor.h"
#include "core/parameters.h"
#include "core/recording.h"

namespace hosmid {

/// The Quanser 3-DOF gyroscope's torque constants and disk, N·m per volt of command and
/// kg·m² (the values the logs' author used; ±13 %).
inline constexpr double kQuanserBlueTorqueConstant = 0.030272;  // inner gimbal (θ), N·m/V
inline constexpr double kQuanserRedTorqueConstant = 0.045408;   // outer gimbal (ψ), N·m/V
inline constexpr double kQuanserDiskInertia = 5.54e-3;          // rotor, kg·m²

/// A spring-free gyroscope like the Quanser 3-DOF at 200 rpm: h = 5.54e-3 kg·m² × 20.94
/// rad/s = 0.116 N·m·s, Jy = 0.0037, Jz = 0.0229 kg·m², k1 = k3 = 0, light viscous
/// friction k2 = 1e-3, k4 = 3e-3 N·m·s/rad (chosen: the rig's bearings and slip rings; a
/// 60° step then settles on the default loop in about 2 s).
Parameters QuanserLikeParameters();

/// What drives the record.
enum class HardwareExcitation {
  kStepTracking,  // closed loop: the PD law tracks steps between 0 and ±60° (the logs)
  kMultisine,     // open loop: scale × MultisineExcitation (core/excitation.h) as command
};

struct HardwareRecordOptions {
  struct Sampling {
    // Nominal log rate 1/T, Hz (the logs: 50 or 20).
    double rate_hz = 50.0;
    // Span of the nominal grid, s: rows at t_start + k T, k = 0 … round(duration · rate).
    double duration_s = 60.0;
    // Nominal time of the first row, s.
    double start_s = 0.0;
    // 1σ of each instant's offset from its nominal grid point, fraction of T (clipped at
    // ±4σ; the first row is not jittered; intervals then vary by √2 σ: 0.017 gives
    // NR002's 0.024 T); 0 … 0.1.
    double jitter_fraction = 0.017;
    // Probability that a nominal sample other than the first and the last is skipped
    // (NR002: 31 in 9359); 0 … 0.5.
    double missed_sample_probability = 0.003;
    // Logged stamps are rounded to a multiple of this, s (µs stamps); 0 = exact.
    double stamp_resolution_s = 1e-6;
  };
  struct Actuator {
    // d: the command of row k acts from t_k + d, s (docs/conventions.md §1a `input_delay`;
    // negative: it leads its row; −0.5 T at 50 Hz). Within ±10 T.
    double input_delay = -0.01;
    // Applied torque = gain × clipped command (§1a `tau1_gain`, `tau2_gain`); > 0.
    double tau1_gain = 1.8;
    double tau2_gain = 1.0;
    // The amplifier's limits on the command before the gain, N·m (§1a `tau1_limit`,
    // `tau2_limit`; 5 V × the torque constants; 0 = none).
    double tau1_limit = 5.0 * kQuanserBlueTorqueConstant;
    double tau2_limit = 5.0 * kQuanserRedTorqueConstant;
    // The logged range: commands are clipped to ±this before they are logged, N·m
    // (10 V × the torque constants; 0 = none).
    double tau1_command_limit = 10.0 * kQuanserBlueTorqueConstant;
    double tau2_command_limit = 10.0 * kQuanserRedTorqueConstant;
  };
  struct Sensor {
    // Encoder quantum of θ and ψ, rad (0.09°); 0 = none. Applied after the noise.
    double quantum = 0.09 * std::numbers::pi / 180.0;
    // 1σ of Gaussian noise added to θ and ψ before the quantization, rad.
    double noise_sigma = 0.0;
  };
  struct StepTracking {
    // Time between reference steps, s; the first at start_s + step_interval_s.
    double step_interval_s = 5.0;
    // Step heights, rad: θ to +60°, ψ to −60° (the red gimbal to +60° in the raw log).
    double theta_step = std::numbers::pi / 3.0;
    double psi_step = -std::numbers::pi / 3.0;
    // Kp (N·m/rad) and Kd (N·m·s/rad) of c = −Kp (y − r) − Kd ẏ, row-major [θ, ψ].
    double kp11 = 0.10, kp12 = 0.12, kp21 = -0.14, kp22 = 0.16;
    double kd11 = 0.017, kd12 = -0.04, kd21 = 0.038, kd22 = 0.10;
  };
  struct Multisine {
    // Command = scale × MultisineExcitation at the sample instants (peaks 0.05 N·m at 5,
    // ±25° on the default gyroscope). Open loop and spring-free, the gimbals drift: from
    // about 8 on they wander through whole turns. At 5 the amplifier's limits are not
    // reached (lower them to see them).
    double scale = 5.0;
  };
  struct Rotor {
    // h ramps linearly from 0 over this many seconds from the first row, s (0 = off).
    double spin_up_s = 0.0;
  };
  // The raw Quanser layout's units (WriteQuanserLog, solvers/quanser_log.h); Generate
  // does not read them (the limits above are in N·m already).
  struct QuanserLog {
    double blue_torque_constant = kQuanserBlueTorqueConstant;  // θ channel, N·m/V
    double red_torque_constant = kQuanserRedTorqueConstant;    // ψ channel, N·m/V
    double disk_inertia = kQuanserDiskInertia;                 // rotor, kg·m² (rpm = h / I)
  };

  // The gyroscope; springs, friction and the bias and offset extensions are simulated;
  // the actuator extensions (lag, delay, gain, saturation) are refused: the actuator is
  // simulated here, from the options below.
  Parameters parameters = QuanserLikeParameters();
  // x(t_0) = [θ, θ̇, ψ, ψ̇] at the first sample instant, rad and rad/s.
  Eigen::Vector4d initial_state = Eigen::Vector4d::Zero();
  Sampling sampling;
  Actuator actuator;
  Sensor sensor;
  HardwareExcitation excitation = HardwareExcitation::kStepTracking;
  StepTracking step_tracking;
  Multisine multisine;
  Rotor rotor;
  QuanserLog quanser_log;
  // Seed of the one std::mt19937_64; ≥ 0.
  int seed = 1;

  bool IsValid(std::string* why) const;
};

/// A generated record: what a user of hosmid reads from the log, and the truth.
struct HardwareRecord {
  // As logged, after unit conversion at the nominal torque constants: t = the stamps (s;
  // jittered, rounded, missed samples absent), θ, ψ (rad, noisy and quantized), τ1, τ2 =
  // the logged commands (N·m, gain 1, before the amplifier's limits). Not uniform in t, so
  // Recording::Validate refuses it unless jitter and misses are off.
  Recording recording;
  // The true instants of the rows, s (the stamps before rounding).
  std::vector<double> sample_times_s;
  // The true x(t_k) at sample_times_s.
  std::vector<State4d> states;
  // The applied torque τa, N·m, held from applied.t[i] until applied.t[i + 1]: every
  // switch in time order, the command of row k from t_k + d (limits and gain applied),
  // after a first row of zero torque at t_0 when d > 0.
  TorqueProfile applied;
  // The references of the rows (rad; zero in open loop).
  std::vector<double> theta_reference;
  std::vector<double> psi_reference;
  // h at each row, N·m·s (the spin-up ramp's value).
  std::vector<double> rotor_momentum;
  // Nominal samples skipped.
  std::size_t missed_samples = 0;
  // Summed CVODE steps of the truth.
  std::int64_t cvode_steps = 0;
};

/// Generates the record of `options`. Throws std::invalid_argument naming the option on
/// invalid options, std::runtime_error if the truth simulation fails (diverges).
HardwareRecord Generate(const HardwareRecordOptions& options);

/// The reference [θ_ref, ψ_ref] of the step tracking at time t, rad (the schedule of
/// HardwareRecordOptions::StepTracking, steps at start_s + n · step_interval_s).
Eigen::Vector2d StepReference(const HardwareRecordOptions& options, double t);

// ---- JSON keys: one field list per struct (core/options_visitor.h) --------------------

/// "parameters": the seven (D = Jy; a parameters file with D or extensions goes through
/// `hosmid simulate --params`); "initial_state": theta, theta_rate, psi, psi_rate; then
/// "sampling", "actuator", "sensor", "excitation" ("step-tracking" | "multisine"),
/// "step_tracking", "multisine", "rotor", "quanser_log" with the fields' names, and "seed".
void Fields(OptionsVisitor& v, HardwareRecordOptions& o);
void Fields(OptionsVisitor& v, HardwareRecordOptions::Sampling& o);
void Fields(OptionsVisitor& v, HardwareRecordOptions::Actuator& o);
void Fields(OptionsVisitor& v, HardwareRecordOptions::Sensor& o);
void Fields(OptionsVisitor& v, HardwareRecordOptions::StepTracking& o);
void Fields(OptionsVisitor& v, HardwareRecordOptions::Multisine& o);
void Fields(OptionsVisitor& v, HardwareRecordOptions::Rotor& o);
void Fields(OptionsVisitor& v, HardwareRecordOptions::QuanserLog& o);

/// Options from a JSON object with the keys of Fields(), each optional (missing ones keep
/// their defaults). Throws std::invalid_argument on malformed JSON, an unknown key (its
/// path and the known keys), a value of the wrong type, an unknown excitation, or
/// options that are not valid (IsValid's reason).
HardwareRecordOptions HardwareRecordOptionsFromJson(std::string_view json_text);
/// The same from a file; the file name is prefixed to any error.
HardwareRecordOptions ReadHardwareRecordOptionsJson(const std::string& path);
/// Every field, as accepted by HardwareRecordOptionsFromJson (round trip).
std::string HardwareRecordOptionsToJson(const HardwareRecordOptions& options);

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_HARDWARE_RECORD_H_
