#include "solvers/simulator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <stdexcept>

#include <cvodes/cvodes.h>
#include <fmt/format.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "core/noise.h"
#include "core/zoh_integrator.h"
#include "core/taylor_expansion.h"
#include "solvers/solver_logging.h"

namespace hosmid {
namespace {

// Largest phase ω·(segment length) of the fastest motion over one Taylor segment, rad.
constexpr double kMaxSegmentPhase = 0.5;

// The interval being integrated: its held torque and the Taylor polynomial p_k.
struct RhsData {
  ModelParameters<double> model;
  double tau1 = 0.0;
  double tau2 = 0.0;
  // Lag extension: the applied torque at the start of the interval, and the start of the
  // current segment within the interval, s.
  Eigen::Vector2d applied_at_interval_start = Eigen::Vector2d::Zero();
  double segment_start_s = 0.0;
  TaylorExpansion<double> polynomial;
  std::int64_t evaluations = 0;

  // The applied torque at local time s of the current segment, N·m.
  Eigen::Vector2d Applied(double s) const {
    const Eigen::Vector2d command(tau1, tau2);
    if (!model.has_lag) return command;
    return LaggedTorque<double>(applied_at_interval_start, command, segment_start_s + s, model);
  }
};

// ė = f(p_k(s) + e, u(s)) − p_k'(s), s = t − t_k (see simulator.h); u(s) is the held
// torque, or with the lag extension the applied τa(s).
int Rhs(sunrealtype s, N_Vector y, N_Vector ydot, void* user_data) {
  auto* data = static_cast<RhsData*>(user_data);
  ++data->evaluations;
  const double* e = N_VGetArrayPointer(y);
  double* e_d = N_VGetArrayPointer(ydot);
  State4d p, p_d;
  data->polynomial.Evaluate(s, &p, &p_d);
  const State4d x(p[0] + e[0], p[1] + e[1], p[2] + e[2], p[3] + e[3]);
  const Eigen::Vector2d u = data->Applied(s);
  const State4d f = StateDerivative(x, u[0], u[1], data->model);
  for (int i = 0; i < 4; ++i) e_d[i] = f[i] - p_d[i];
  return 0;
}

// The Taylor polynomial p_k of a segment starting at `state`: exact for the nominal
// model; with extensions, the nominal model's under the net torque frozen at the segment
// start (bias, friction at the current rates, τa), which CVODE's deviation corrects.
TaylorExpansion<double> SegmentPolynomial(const State4d& state, const RhsData& data, int order) {
  const ModelParameters<double>& m = data.model;
  if (!(m.has_bias || m.has_friction || m.has_lag)) {
    return ExpandSolution<double>(state, data.tau1, data.tau2, m, order);
  }
  const Eigen::Vector2d u = data.Applied(0.0);
  const Eigen::Vector2d net = NetTorques<double>(state[1], state[3], u[0], u[1], m);
  return ExpandSolution<double>(state, net[0], net[1], NominalPart(m), order);
}

// CVODE's name of a return flag (the library mallocs the string).
std::string FlagName(int flag) {
  char* name = CVodeGetReturnFlagName(flag);
  std::string copy = name != nullptr ? name : "unknown";
  std::free(name);
  return copy;
}

// CVODE's error and warning messages (SUNDIALS 6 prints them on stderr unless a handler
// is set): on stderr only when the solvers are verbose (solvers/solver_logging.h). The
// errors reach the caller anyway: Check and the CVode return code turn them into
// exceptions.
void CvodeMessage(int error_code, const char* module, const char* function, char* message, void*) {
  if (!SolverVerbose()) return;
  const std::string line = fmt::format("[{} {}] {}: {}\n", module, error_code == CV_WARNING ? "WARNING" : "ERROR",
                                       function, message);
  std::fputs(line.c_str(), stderr);
}

void Check(int flag, const char* call) {
  if (flag < 0) {
    throw std::runtime_error(
        fmt::format("CVODE {} failed with code {} ({})", call, flag, FlagName(flag)));
  }
}

// RAII owners of the SUNDIALS objects.
struct ContextDeleter {
  void operator()(SUNContext* c) const {
    SUNContext_Free(c);
    delete c;
  }
};
struct VectorDeleter {
  void operator()(_generic_N_Vector* v) const { N_VDestroy(v); }
};
struct CvodeDeleter {
  void operator()(void* mem) const { CVodeFree(&mem); }
};
struct SolverDeleter {
  void operator()(_generic_SUNNonlinearSolver* s) const { SUNNonlinSolFree(s); }
};

// Switch times closer than this fraction of the median step to a sample time are taken as
// at that sample (CVODE refuses intervals near its roundoff).
constexpr double kSwitchMergeFraction = 1e-9;

// The actuator extensions (delay, gain, saturation; docs/model.md) as a torque profile of
// the plant: the commands as the actuator applies them (ActuatorCommand), each acting
// from its row's time + the delay, on the union of the sample times and the switch times.
// `sample_index[k]` receives the profile index of sample k.
TorqueProfile AppliedProfile(const ModelParameters<double>& m, const TorqueProfile& u,
                             std::vector<std::size_t>* sample_index) {
  const std::size_t n = u.size();
  const double delay = m.has_delay ? m.input_delay : 0.0;
  const double merge = kSwitchMergeFraction * (u.t.back() - u.t.front()) / static_cast<double>(n - 1);
  TorqueProfile out;
  sample_index->assign(n, 0);
  std::size_t next_switch = 0;  // the next row whose switch time t_j + d is ahead
  std::size_t acting = 0;       // the row whose command acts
  auto push = [&](double time) {
    const Eigen::Vector2d c = ActuatorCommand<double>(u.tau1[acting], u.tau2[acting], m);
    out.t.push_back(time);
    out.tau1.push_back(c[0]);
    out.tau2.push_back(c[1]);
  };
  while (next_switch < n && u.t[next_switch] + delay <= u.t[0] + merge) acting = next_switch++;
  for (std::size_t k = 0; k < n; ++k) {
    // Switches that fall on this sample (within the merge distance) act from it.
    while (next_switch < n && u.t[next_switch] + delay <= u.t[k] + merge) acting = next_switch++;
    sample_index->at(k) = out.t.size();
    push(u.t[k]);
    if (k + 1 == n) break;
    while (next_switch < n && u.t[next_switch] + delay < u.t[k + 1] - merge) {
      acting = next_switch++;
      push(u.t[acting] + delay);
    }
  }
  return out;
}

// Simulate with the actuator extensions (simulator.h): the plant under the torques the
// actuator applies (AppliedProfile), read at the sample times, then the noise.
SimulationResult SimulateActuator(const Parameters& p, const ModelParameters<double>& model, const TorqueProfile& u,
                                  const SimulationOptions& options) {
  const std::size_t n = u.size();
  Parameters plant = p;
  plant.input_delay.reset();
  plant.tau1_gain.reset();
  plant.tau2_gain.reset();
  plant.tau1_limit.reset();
  plant.tau2_limit.reset();
  std::vector<std::size_t> sample_index;
  const TorqueProfile applied = AppliedProfile(model, u, &sample_index);
  SimulationOptions noiseless = options;
  noiseless.noise_sigma_rad = 0.0;
  noiseless.quantization_step_rad = 0.0;
  const SimulationResult fine = Simulate(plant, applied, noiseless);
  SimulationResult result;
  result.recording.t = u.t;
  result.recording.tau1 = u.tau1;
  result.recording.tau2 = u.tau2;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = sample_index[k];
    result.recording.theta.push_back(fine.recording.theta[i]);
    result.recording.psi.push_back(fine.recording.psi[i]);
    result.states.push_back(fine.states[i]);
    result.accelerations.push_back(fine.accelerations[i]);
  }
  result.cvode_steps = fine.cvode_steps;
  result.rhs_evaluations = fine.rhs_evaluations;
  std::mt19937_64 generator(options.seed);
  AddGaussianNoise(options.noise_sigma_rad, &generator, &result.recording.theta);
  AddGaussianNoise(options.noise_sigma_rad, &generator, &result.recording.psi);
  Quantize(options.quantization_step_rad, &result.recording.theta);
  Quantize(options.quantization_step_rad, &result.recording.psi);
  return result;
}

}  // namespace

bool SimulationOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (!(relative_tolerance > 0.0 && relative_tolerance < 1e-3)) {
    return fail(fmt::format("relative_tolerance must be in (0, 1e-3), got {}", relative_tolerance));
  }
  if (!(absolute_tolerance > 0.0 && std::isfinite(absolute_tolerance))) {
    return fail(fmt::format("absolute_tolerance must be positive, got {}", absolute_tolerance));
  }
  if (taylor_order < 0 || taylor_order > kMaxTaylorOrder) {
    return fail(fmt::format("taylor_order must be in [0, {}], got {}", kMaxTaylorOrder,
                            taylor_order));
  }
  if (!initial_state.allFinite()) return fail("initial_state must be finite");
  if (!(noise_sigma_rad >= 0.0 && std::isfinite(noise_sigma_rad))) {
    return fail(fmt::format("noise sigma must be finite and >= 0, got {}", noise_sigma_rad));
  }
  if (!(quantization_step_rad >= 0.0 && std::isfinite(quantization_step_rad))) {
    return fail(fmt::format("quantization step must be finite and >= 0, got {}",
                            quantization_step_rad));
  }
  return true;
}

SimulationResult Simulate(const Parameters& p, const TorqueProfile& u,
                          const SimulationOptions& options) {
  p.Validate();
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("simulation options: " + why);
  const std::size_t n = u.size();
  if (n < 2 || u.tau1.size() != n || u.tau2.size() != n) {
    throw std::invalid_argument("torque profile needs >= 2 samples and equal-length columns");
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(u.tau1[k]) || !std::isfinite(u.tau2[k]) || !std::isfinite(u.t[k])) {
      throw std::invalid_argument(fmt::format("torque profile row {} is not finite", k + 1));
    }
    if (k > 0 && !(u.t[k] > u.t[k - 1])) {
      throw std::invalid_argument(
          fmt::format("torque profile row {}: time is not strictly increasing", k + 1));
    }
  }

  RhsData data;
  data.model = ToModel(p);
  if (data.model.has_delay || data.model.has_gain || data.model.has_saturation) {
    return SimulateActuator(p, data.model, u, options);
  }
  std::unique_ptr<SUNContext, ContextDeleter> context(new SUNContext);
  Check(SUNContext_Create(nullptr, context.get()), "SUNContext_Create");
  // e: the deviation from the interval's Taylor polynomial; weights: the vector of
  // absolute tolerances rtol·|x(t_k)| + atol.
  std::unique_ptr<_generic_N_Vector, VectorDeleter> y(N_VNew_Serial(4, *context));
  std::unique_ptr<_generic_N_Vector, VectorDeleter> weights(N_VNew_Serial(4, *context));
  if (!y || !weights) throw std::runtime_error("CVODE: cannot allocate the state vectors");
  double* e = N_VGetArrayPointer(y.get());
  double* w = N_VGetArrayPointer(weights.get());
  for (int i = 0; i < 4; ++i) {
    e[i] = 0.0;
    w[i] = options.absolute_tolerance;
  }

  // Adams–Moulton with fixed-point iteration: the system is not stiff (its fastest
  // mode is the nutation, h/√(Jy Jz) ≈ 554 rad/s, lightly damped).
  std::unique_ptr<void, CvodeDeleter> cvode(CVodeCreate(CV_ADAMS, *context));
  if (!cvode) throw std::runtime_error("CVODE: CVodeCreate failed");
  Check(CVodeSetErrHandlerFn(cvode.get(), CvodeMessage, nullptr), "CVodeSetErrHandlerFn");
  Check(CVodeInit(cvode.get(), Rhs, 0.0, y.get()), "CVodeInit");
  Check(CVodeSVtolerances(cvode.get(), options.relative_tolerance, weights.get()),
        "CVodeSVtolerances");
  Check(CVodeSetUserData(cvode.get(), &data), "CVodeSetUserData");
  Check(CVodeSetMaxNumSteps(cvode.get(), 100000), "CVodeSetMaxNumSteps");
  std::unique_ptr<_generic_SUNNonlinearSolver, SolverDeleter> solver(
      SUNNonlinSol_FixedPoint(y.get(), 0, *context));
  if (!solver) throw std::runtime_error("CVODE: cannot create the fixed-point solver");
  Check(CVodeSetNonlinearSolver(cvode.get(), solver.get()), "CVodeSetNonlinearSolver");

  SimulationResult result;
  Recording& rec = result.recording;
  rec.t = u.t;
  rec.tau1 = u.tau1;
  rec.tau2 = u.tau2;
  rec.theta.resize(n);
  rec.psi.resize(n);
  result.states.resize(n);
  result.accelerations.resize(n);

  // Upper bound of the nutation frequency h / √(Jy (Jz − D sin²θ)) over θ, rad/s.
  const double nutation_bound =
      p.h / std::sqrt(p.Jy * std::max(p.Jz - std::max(data.model.D, 0.0), 0.1 * p.Jz));
  State4d state = options.initial_state;
  // Lag extension: τa(t_0) = the first command.
  Eigen::Vector2d applied(u.tau1[0], u.tau2[0]);
  for (std::size_t k = 0; k < n; ++k) {
    data.tau1 = u.tau1[k];
    data.tau2 = u.tau2[k];
    data.applied_at_interval_start = applied;
    data.segment_start_s = 0.0;
    const Eigen::Vector2d applied_now = data.Applied(0.0);
    result.states[k] = state;
    result.accelerations[k] = Accelerations(state, applied_now[0], applied_now[1], data.model);
    const Eigen::Vector2d measured = MeasuredAngles<double>(state, data.model);
    rec.theta[k] = measured[0];
    rec.psi[k] = measured[1];
    if (k + 1 == n) break;
    // Interval [t_k, t_{k+1}), restarted because the torque jumps at t_k: the multistep
    // history must not straddle it. The interval is cut into m equal segments short
    // enough for the Taylor polynomial (ω Δt / m ≤ kMaxSegmentPhase, ω the fastest
    // time scale: the nutation plus the gimbal rates); m = 1 at the usual kHz rates.
    const double dt = u.t[k + 1] - u.t[k];
    const double omega = nutation_bound + std::abs(state[1]) + std::abs(state[3]);
    const double segments = std::max(1.0, std::ceil(omega * dt / kMaxSegmentPhase));
    if (!(segments < 1e6)) {
      throw std::runtime_error(fmt::format(
          "simulation diverged at t = {} s (gimbal rates {} and {} rad/s)", u.t[k], state[1],
          state[3]));
    }
    const int m = static_cast<int>(segments);
    const double segment = dt / m;
    for (int j = 0; j < m; ++j) {
      // Local time s ∈ [0, segment]; the last segment ends exactly at t_{k+1}.
      data.segment_start_s = segment * j;
      data.polynomial = SegmentPolynomial(state, data, options.taylor_order);
      for (int i = 0; i < 4; ++i) {
        e[i] = 0.0;
        w[i] = options.relative_tolerance * std::abs(state[i]) + options.absolute_tolerance;
      }
      Check(CVodeReInit(cvode.get(), 0.0, y.get()), "CVodeReInit");
      Check(CVodeSVtolerances(cvode.get(), options.relative_tolerance, weights.get()),
            "CVodeSVtolerances");
      // With a Taylor polynomial the deviation is O(s^{Q+1}): try the whole segment first
      // (CVODE's error test shrinks the step if needed). Without one, CVODE estimates h0.
      Check(CVodeSetInitStep(cvode.get(), options.taylor_order > 0 ? segment : 0.0),
            "CVodeSetInitStep");
      Check(CVodeSetStopTime(cvode.get(), segment), "CVodeSetStopTime");
      sunrealtype reached = 0.0;
      const int flag = CVode(cvode.get(), segment, y.get(), &reached, CV_NORMAL);
      if (flag < 0) {
        throw std::runtime_error(fmt::format("CVODE failed with code {} ({}) in [{}, {}] s",
                                             flag, FlagName(flag), u.t[k], u.t[k + 1]));
      }
      long steps = 0;
      Check(CVodeGetNumSteps(cvode.get(), &steps), "CVodeGetNumSteps");
      result.cvode_steps += steps;
      State4d p_end, p_end_d;
      data.polynomial.Evaluate(segment, &p_end, &p_end_d);
      for (int i = 0; i < 4; ++i) state[i] = p_end[i] + e[i];
    }
    if (!state.allFinite()) {
      throw std::runtime_error(fmt::format("simulation diverged at t = {} s", u.t[k + 1]));
    }
    if (data.model.has_lag) {
      data.segment_start_s = 0.0;
      applied = LaggedTorque<double>(applied, Eigen::Vector2d(data.tau1, data.tau2), dt, data.model);
    }
  }
  result.rhs_evaluations = data.evaluations;

  std::mt19937_64 generator(options.seed);
  AddGaussianNoise(options.noise_sigma_rad, &generator, &rec.theta);
  AddGaussianNoise(options.noise_sigma_rad, &generator, &rec.psi);
  Quantize(options.quantization_step_rad, &rec.theta);
  Quantize(options.quantization_step_rad, &rec.psi);
  return result;
}

}  // namespace hosmid
