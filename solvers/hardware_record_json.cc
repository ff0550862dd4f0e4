// The field lists of HardwareRecordOptions (solvers/hardware_record.h) and its JSON
// through them (core/options_json.h: each key optional, unknown keys rejected with their
// path and the known keys, values type-checked).

#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "core/file_checks.h"
#include "core/options_json.h"
#include "solvers/hardware_record.h"

namespace hosmid {

void Fields(OptionsVisitor& v, HardwareRecordOptions::Sampling& o) {
  v.Number("rate_hz", o.rate_hz);
  v.Number("duration_s", o.duration_s);
  v.Number("start_s", o.start_s);
  v.Number("jitter_fraction", o.jitter_fraction);
  v.Number("missed_sample_probability", o.missed_sample_probability);
  v.Number("stamp_resolution_s", o.stamp_resolution_s);
}

void Fields(OptionsVisitor& v, HardwareRecordOptions::Actuator& o) {
  v.Number("input_delay", o.input_delay);
  v.Number("tau1_gain", o.tau1_gain);
  v.Number("tau2_gain", o.tau2_gain);
  v.Number("tau1_limit", o.tau1_limit);
  v.Number("tau2_limit", o.tau2_limit);
  v.Number("tau1_command_limit", o.tau1_command_limit);
  v.Number("tau2_command_limit", o.tau2_command_limit);
}

void Fields(OptionsVisitor& v, HardwareRecordOptions::Sensor& o) {
  v.Number("quantum", o.quantum);
  v.Number("noise_sigma", o.noise_sigma);
}

void Fields(OptionsVisitor& v, HardwareRecordOptions::StepTracking& o) {
  v.Number("step_interval_s", o.step_interval_s);
  v.Number("theta_step", o.theta_step);
  v.Number("psi_step", o.psi_step);
  v.Number("kp11", o.kp11);
  v.Number("kp12", o.kp12);
  v.Number("kp21", o.kp21);
  v.Number("kp22", o.kp22);
  v.Number("kd11", o.kd11);
  v.Number("kd12", o.kd12);
  v.Number("kd21", o.kd21);
  v.Number("kd22", o.kd22);
}

void Fields(OptionsVisitor& v, HardwareRecordOptions::Multisine& o) { v.Number("scale", o.scale); }

void Fields(OptionsVisitor& v, HardwareRecordOptions::Rotor& o) { v.Number("spin_up_s", o.spin_up_s); }

void Fields(OptionsVisitor& v, HardwareRecordOptions::QuanserLog& o) {
  v.Number("blue_torque_constant", o.blue_torque_constant);
  v.Number("red_torque_constant", o.red_torque_constant);
  v.Number("disk_inertia", o.disk_inertia);
}

void Fields(OptionsVisitor& v, HardwareRecordOptions& o) {
  v.Nested("parameters", [&o](OptionsVisitor& n) {
    n.Number("h", o.parameters.h);
    n.Number("Jy", o.parameters.Jy);
    n.Number("Jz", o.parameters.Jz);
    n.Number("k1", o.parameters.k1);
    n.Number("k2", o.parameters.k2);
    n.Number("k3", o.parameters.k3);
    n.Number("k4", o.parameters.k4);
  });
  v.Nested("initial_state", [&o](OptionsVisitor& n) {
    n.Number("theta", o.initial_state[0]);
    n.Number("theta_rate", o.initial_state[1]);
    n.Number("psi", o.initial_state[2]);
    n.Number("psi_rate", o.initial_state[3]);
  });
  v.Object("sampling", o.sampling);
  v.Object("actuator", o.actuator);
  v.Object("sensor", o.sensor);
  v.Enum("excitation", o.excitation,
         EnumNames<HardwareExcitation>{{"step-tracking", HardwareExcitation::kStepTracking},
                                       {"multisine", HardwareExcitation::kMultisine}});
  v.Object("step_tracking", o.step_tracking);
  v.Object("multisine", o.multisine);
  v.Object("rotor", o.rotor);
  v.Object("quanser_log", o.quanser_log);
  v.Integer("seed", o.seed);
}

HardwareRecordOptions HardwareRecordOptionsFromJson(std::string_view json_text) {
  HardwareRecordOptions options;
  ReadOptionsJson(json_text, [&options](OptionsVisitor& v) { Fields(v, options); },
                  "hardware record options");
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("invalid hardware record options: " + why);
  return options;
}

HardwareRecordOptions ReadHardwareRecordOptionsJson(const std::string& path) {
  const std::string text = ReadSmallTextFile(path, "hardware options file");
  try {
    return HardwareRecordOptionsFromJson(text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{}: {}", path, e.what()));
  }
}

std::string HardwareRecordOptionsToJson(const HardwareRecordOptions& options) {
  HardwareRecordOptions copy = options;
  return OptionsToJson([&copy](OptionsVisitor& v) { Fields(v, copy); });
}

}  // namespace hosmid
