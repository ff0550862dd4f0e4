#include "solvers/hardware_record.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include <fmt/format.h>

#include "solvers/simulator.h"

namespace hosmid {
namespace {

// Jitter draws are clipped at ±kJitterClip σ: with σ ≤ 0.1 T the instants stay ≥ 0.2 T
// apart and in order.
constexpr double kJitterClip = 4.0;
// The delay is at most this many sample periods either way.
constexpr double kMaxDelayPeriods = 10.0;

using Vector2 = Eigen::Vector2d;

// v clipped to ±limit; limit 0 = none.
double Clip(double v, double limit) { return limit > 0.0 ? std::clamp(v, -limit, limit) : v; }

bool Finite(double v) { return std::isfinite(v); }

// The checks of IsValid, one message per field, named by its JSON path.
class Checks {
 public:
  explicit Checks(std::string* why) : why_(why) {}
  bool ok() const { return ok_; }
  void Require(bool condition, const std::string& message) {
    if (ok_ && !condition) {
      ok_ = false;
      if (why_ != nullptr) *why_ = message;
    }
  }
  void Positive(const char* key, double v, const char* unit) {
    Require(v > 0.0 && Finite(v), fmt::format("{} must be a positive number ({}), got {}", key, unit, v));
  }
  void NonNegative(const char* key, double v, const char* unit) {
    Require(v >= 0.0 && Finite(v),
            fmt::format("{} must be a finite number ≥ 0 ({}), got {}", key, unit, v));
  }
  void InRange(const char* key, double v, double low, double high) {
    Require(v >= low && v <= high, fmt::format("{} must be in [{}, {}], got {}", key, low, high, v));
  }
  void IsFinite(const char* key, double v, const char* unit) {
    Require(Finite(v), fmt::format("{} must be a finite number ({}), got {}", key, unit, v));
  }

 private:
  std::string* why_;
  bool ok_ = true;
};

void CheckSampling(const HardwareRecordOptions::Sampling& s, Checks& c) {
  c.Positive("sampling.rate_hz", s.rate_hz, "Hz");
  c.Positive("sampling.duration_s", s.duration_s, "s");
  c.IsFinite("sampling.start_s", s.start_s, "s");
  if (!c.ok()) return;
  const double rows = s.duration_s * s.rate_hz + 1.0;
  c.Require(rows >= 2.5 && rows <= static_cast<double>(kMaxRecordingRows) + 0.5,
            fmt::format("sampling.duration_s × sampling.rate_hz gives {:.6g} rows; 2 … {} are "
                        "allowed",
                        rows, kMaxRecordingRows));
  c.InRange("sampling.jitter_fraction", s.jitter_fraction, 0.0, 0.1);
  c.InRange("sampling.missed_sample_probability", s.missed_sample_probability, 0.0, 0.5);
  c.NonNegative("sampling.stamp_resolution_s", s.stamp_resolution_s, "s");
  c.Require(s.stamp_resolution_s <= 0.1 / s.rate_hz,
            fmt::format("sampling.stamp_resolution_s must be at most a tenth of the sample "
                        "period ({} s), got {}",
                        0.1 / s.rate_hz, s.stamp_resolution_s));
}

void CheckActuator(const HardwareRecordOptions::Actuator& a, double rate_hz, Checks& c) {
  c.IsFinite("actuator.input_delay", a.input_delay, "s");
  c.Require(std::abs(a.input_delay) * rate_hz <= kMaxDelayPeriods,
            fmt::format("actuator.input_delay must be within ±{} sample periods (±{} s), got {}",
                        kMaxDelayPeriods, kMaxDelayPeriods / rate_hz, a.input_delay));
  c.Positive("actuator.tau1_gain", a.tau1_gain, "N·m per N·m of command");
  c.Positive("actuator.tau2_gain", a.tau2_gain, "N·m per N·m of command");
  c.NonNegative("actuator.tau1_limit", a.tau1_limit, "N·m, 0 = none");
  c.NonNegative("actuator.tau2_limit", a.tau2_limit, "N·m, 0 = none");
  c.NonNegative("actuator.tau1_command_limit", a.tau1_command_limit, "N·m, 0 = none");
  c.NonNegative("actuator.tau2_command_limit", a.tau2_command_limit, "N·m, 0 = none");
}

void CheckExcitation(const HardwareRecordOptions& o, Checks& c) {
  const HardwareRecordOptions::StepTracking& s = o.step_tracking;
  c.Positive("step_tracking.step_interval_s", s.step_interval_s, "s");
  c.IsFinite("step_tracking.theta_step", s.theta_step, "rad");
  c.IsFinite("step_tracking.psi_step", s.psi_step, "rad");
  const double gains[8] = {s.kp11, s.kp12, s.kp21, s.kp22, s.kd11, s.kd12, s.kd21, s.kd22};
  for (double g : gains) c.Require(Finite(g), fmt::format("step_tracking: the gains must be finite, got {}", g));
  c.IsFinite("multisine.scale", o.multisine.scale, "dimensionless");
}

}  // namespace

Parameters QuanserLikeParameters() {
  Parameters p;
  p.h = 0.116;
  p.Jy = 0.0037;
  p.Jz = 0.0229;
  p.k1 = 0.0;
  p.k2 = 1e-3;
  p.k3 = 0.0;
  p.k4 = 3e-3;
  return p;
}

bool HardwareRecordOptions::IsValid(std::string* why) const {
  Checks c(why);
  std::string reason;
  c.Require(parameters.IsValid(&reason), "parameters: " + reason);
  // The actuator extensions of the model: the generator simulates its actuator itself.
  for (const ParameterInfo& info : kParameterTable) {
    const bool of_actuator = info.extension == ModelExtension::kLag ||
                          info.extension == ModelExtension::kDelay ||
                          info.extension == ModelExtension::kGain ||
                          info.extension == ModelExtension::kSaturation;
    if (info.kind != ParameterKind::kExtension || !of_actuator) continue;
    c.Require(!(parameters.*info.optional).has_value(),
              fmt::format("parameters: {} is not simulated through the model in a hardware "
                          "record: its actuator is simulated here ({})",
                          info.name,
                          info.extension == ModelExtension::kLag
                              ? "no lag"
                              : fmt::format("set actuator.{}", info.name)));
  }
  c.Require(initial_state.allFinite(), "initial_state must be finite");
  CheckSampling(sampling, c);
  if (c.ok()) CheckActuator(actuator, sampling.rate_hz, c);
  c.NonNegative("sensor.quantum", sensor.quantum, "rad, 0 = none");
  c.NonNegative("sensor.noise_sigma", sensor.noise_sigma, "rad");
  CheckExcitation(*this, c);
  c.NonNegative("rotor.spin_up_s", rotor.spin_up_s, "s, 0 = off");
  c.Positive("quanser_log.blue_torque_constant", quanser_log.blue_torque_constant, "N·m/V");
  c.Positive("quanser_log.red_torque_constant", quanser_log.red_torque_constant, "N·m/V");
  c.Positive("quanser_log.disk_inertia", quanser_log.disk_inertia, "kg·m²");
  c.Require(seed >= 0, fmt::format("seed must be ≥ 0, got {}", seed));
  return c.ok();
}

Eigen::Vector2d StepReference(const HardwareRecordOptions& options, double t) {
  const HardwareRecordOptions::StepTracking& s = options.step_tracking;
  const double steps = std::floor((t - options.sampling.start_s) / s.step_interval_s);
  Vector2 r = Vector2::Zero();
  if (!(steps >= 1.0)) return r;
  // The cycle ψ → psi_step, ψ → 0, θ → theta_step, θ → 0.
  const int phase = static_cast<int>(std::fmod(steps - 1.0, 4.0));
  if (phase == 0) r[1] = s.psi_step;
  if (phase == 2) r[0] = s.theta_step;
  return r;
}

namespace {

// The record built row by row: the sample instants first, then for each row its
// measurement, the commands that switch before the next row, and the truth over the
// interval to it.
class Generator {
 public:
  explicit Generator(const HardwareRecordOptions& o)
      : o_(o), model_(ToModel(o.parameters)), generator_(static_cast<std::uint64_t>(o.seed)) {}

  HardwareRecord Run() {
    DrawSampleInstants();
    const std::size_t n = r_.sample_times_s.size();
    Recording& rec = r_.recording;
    for (auto* column : {&rec.theta, &rec.psi, &rec.tau1, &rec.tau2, &r_.theta_reference,
                         &r_.psi_reference, &r_.rotor_momentum}) {
      column->assign(n, 0.0);
    }
    r_.states.resize(n);
    // The schedules: known before the run (a command may lead the row it is logged in).
    for (std::size_t k = 0; k < n; ++k) {
      const double t = r_.sample_times_s[k];
      r_.rotor_momentum[k] = RotorMomentum(t);
      if (o_.excitation == HardwareExcitation::kStepTracking) {
        const Vector2 reference = StepReference(o_, t);
        r_.theta_reference[k] = reference[0];
        r_.psi_reference[k] = reference[1];
      }
    }
    if (o_.excitation == HardwareExcitation::kMultisine) {
      multisine_ = MultisineExcitation(r_.sample_times_s);
    }
    const double d = o_.actuator.input_delay;
    if (d > 0.0) AppendApplied(r_.sample_times_s.front(), Vector2::Zero());
    State4d x = o_.initial_state;
    for (std::size_t k = 0; k < n; ++k) {
      r_.states[k] = x;
      Measure(k, x);
      if (k + 1 == n) break;
      x = Advance(k, x);
    }
    // Commands that act after the last row (d ≥ 0): logged, and listed as switches.
    for (; next_command_ < n; ++next_command_) {
      const Vector2 a = IssueCommand(next_command_, d >= 0.0 ? next_command_ : n - 1);
      AppendApplied(SwitchTime(next_command_), a);
    }
    return std::move(r_);
  }

 private:
  double SwitchTime(std::size_t j) const { return r_.sample_times_s[j] + o_.actuator.input_delay; }

  // The nominal grid, jittered, with the missed samples dropped; the logged stamps.
  void DrawSampleInstants() {
    const HardwareRecordOptions::Sampling& s = o_.sampling;
    const std::vector<double> grid = UniformTimeGrid(s.duration_s, s.rate_hz, s.start_s);
    const double period = 1.0 / s.rate_hz;
    std::normal_distribution<double> normal(0.0, 1.0);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    for (std::size_t k = 0; k < grid.size(); ++k) {
      const double jitter = std::clamp(normal(generator_), -kJitterClip, kJitterClip);
      const bool missed = uniform(generator_) < s.missed_sample_probability;
      if (missed && k > 0 && k + 1 < grid.size()) {
        ++r_.missed_samples;
        continue;
      }
      const double t = k > 0 ? grid[k] + s.jitter_fraction * period * jitter : grid[k];
      r_.sample_times_s.push_back(t);
      const double resolution = s.stamp_resolution_s;
      r_.recording.t.push_back(resolution > 0.0 ? resolution * std::round(t / resolution) : t);
    }
  }

  // The logged angles of row k: the measured angles (offsets included), noise, quantum.
  void Measure(std::size_t k, const State4d& x) {
    const Vector2 y = MeasuredAngles<double>(x, model_);
    double measured[2] = {y[0], y[1]};
    const double sigma = o_.sensor.noise_sigma;
    const double q = o_.sensor.quantum;
    std::normal_distribution<double> normal(0.0, 1.0);
    for (double& v : measured) {
      if (sigma > 0.0) v += sigma * normal(generator_);
      if (q > 0.0) v = q * std::round(v / q);
    }
    r_.recording.theta[k] = measured[0];
    r_.recording.psi[k] = measured[1];
  }

  // h(t) of the spin-up ramp, N·m·s.
  double RotorMomentum(double t) const {
    const double h = o_.parameters.h;
    if (o_.rotor.spin_up_s <= 0.0) return h;
    return h * std::min(1.0, (t - r_.sample_times_s.front()) / o_.rotor.spin_up_s);
  }

  // The command of row j from the measured angles of row m (≤ j), logged in row j; returns
  // the torque it applies (limits, then gain).
  Vector2 IssueCommand(std::size_t j, std::size_t m) {
    Vector2 c;
    if (o_.excitation == HardwareExcitation::kMultisine) {
      c << o_.multisine.scale * multisine_.tau1[j], o_.multisine.scale * multisine_.tau2[j];
    } else {
      c = TrackingCommand(j, m);
    }
    const HardwareRecordOptions::Actuator& a = o_.actuator;
    c[0] = Clip(c[0], a.tau1_command_limit) + 0.0;  // + 0.0: no −0 in the log
    c[1] = Clip(c[1], a.tau2_command_limit) + 0.0;
    r_.recording.tau1[j] = c[0];
    r_.recording.tau2[j] = c[1];
    return Vector2(a.tau1_gain * Clip(c[0], a.tau1_limit), a.tau2_gain * Clip(c[1], a.tau2_limit));
  }

  // c = −Kp (y_m − r_j) − Kd (y_m − y_{m−1}) / (stamp_m − stamp_{m−1}).
  Vector2 TrackingCommand(std::size_t j, std::size_t m) const {
    const HardwareRecordOptions::StepTracking& s = o_.step_tracking;
    const Recording& rec = r_.recording;
    const Vector2 y(rec.theta[m], rec.psi[m]);
    const Vector2 error = y - Vector2(r_.theta_reference[j], r_.psi_reference[j]);
    Vector2 rate = Vector2::Zero();
    if (m > 0) {
      rate = (y - Vector2(rec.theta[m - 1], rec.psi[m - 1])) / (rec.t[m] - rec.t[m - 1]);
    }
    Eigen::Matrix2d kp, kd;
    kp << s.kp11, s.kp12, s.kp21, s.kp22;
    kd << s.kd11, s.kd12, s.kd21, s.kd22;
    return -kp * error - kd * rate;
  }

  void AppendApplied(double t, const Vector2& a) {
    r_.applied.t.push_back(t);
    r_.applied.tau1.push_back(a[0]);
    r_.applied.tau2.push_back(a[1]);
  }

  // x(t_{k+1}) from x(t_k): the commands that switch before t_{k+1} are issued (those
  // before t_0 act from t_0), and the truth runs over t_k, the switch instants, t_{k+1}.
  State4d Advance(std::size_t k, const State4d& x) {
    const std::vector<double>& t = r_.sample_times_s;
    const std::size_t n = t.size();
    const bool delay_leads = o_.actuator.input_delay < 0.0;
    TorqueProfile u;
    u.t.push_back(t[k]);
    u.tau1.push_back(applied_[0]);
    u.tau2.push_back(applied_[1]);
    for (; next_command_ < n && SwitchTime(next_command_) < t[k + 1]; ++next_command_) {
      const std::size_t j = next_command_;
      // The latest row measured when command j goes out: row j itself (d ≥ 0), else row k.
      applied_ = IssueCommand(j, delay_leads ? k : j);
      const double s = SwitchTime(j);
      AppendApplied(s, applied_);
      if (s <= t[k]) {
        u.tau1.back() = applied_[0];
        u.tau2.back() = applied_[1];
      } else {
        u.t.push_back(s);
        u.tau1.push_back(applied_[0]);
        u.tau2.push_back(applied_[1]);
      }
    }
    u.t.push_back(t[k + 1]);
    u.tau1.push_back(applied_[0]);
    u.tau2.push_back(applied_[1]);
    Parameters p = o_.parameters;
    p.h = RotorMomentum(0.5 * (t[k] + t[k + 1]));
    SimulationOptions options;
    options.initial_state = x;
    const SimulationResult result = Simulate(p, u, options);
    r_.cvode_steps += result.cvode_steps;
    return result.states.back();
  }

  const HardwareRecordOptions& o_;
  const ModelParameters<double> model_;
  std::mt19937_64 generator_;
  HardwareRecord r_;
  TorqueProfile multisine_;
  // The next command to issue, and the torque applied since the last switch.
  std::size_t next_command_ = 0;
  Vector2 applied_ = Vector2::Zero();
};

}  // namespace

HardwareRecord Generate(const HardwareRecordOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("hardware record options: " + why);
  return Generator(options).Run();
}

}  // namespace hosmid
