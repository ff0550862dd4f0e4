#include "solvers/simulator.h"

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>

#include <cvodes/cvodes.h>
#include <fmt/format.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "core/noise.h"

namespace hosmid {
namespace {

struct RhsData {
  ModelParameters<double> model;
  double tau1 = 0.0;
  double tau2 = 0.0;
};

int Rhs(sunrealtype /*t*/, N_Vector y, N_Vector ydot, void* user_data) {
  const auto* data = static_cast<const RhsData*>(user_data);
  const double* x = N_VGetArrayPointer(y);
  double* xdot = N_VGetArrayPointer(ydot);
  const State4d state(x[0], x[1], x[2], x[3]);
  const State4d d = StateDerivative(state, data->tau1, data->tau2, data->model);
  for (int i = 0; i < 4; ++i) xdot[i] = d[i];
  return 0;
}

void Check(int flag, const char* call) {
  if (flag < 0) {
    throw std::runtime_error(fmt::format("CVODE {} failed with code {} ({})", call, flag,
                                         CVodeGetReturnFlagName(flag)));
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

  RhsData data{ToModel(p), u.tau1[0], u.tau2[0]};
  std::unique_ptr<SUNContext, ContextDeleter> context(new SUNContext);
  Check(SUNContext_Create(nullptr, context.get()), "SUNContext_Create");
  std::unique_ptr<_generic_N_Vector, VectorDeleter> y(N_VNew_Serial(4, *context));
  if (!y) throw std::runtime_error("CVODE: cannot allocate the state vector");
  double* x = N_VGetArrayPointer(y.get());
  for (int i = 0; i < 4; ++i) x[i] = options.initial_state[i];

  // Adams–Moulton with fixed-point iteration: the system is not stiff (its fastest
  // mode is the nutation, h/√(Jy Jz) ≈ 554 rad/s, lightly damped).
  std::unique_ptr<void, CvodeDeleter> cvode(CVodeCreate(CV_ADAMS, *context));
  if (!cvode) throw std::runtime_error("CVODE: CVodeCreate failed");
  Check(CVodeInit(cvode.get(), Rhs, u.t[0], y.get()), "CVodeInit");
  Check(CVodeSStolerances(cvode.get(), options.relative_tolerance, options.absolute_tolerance),
        "CVodeSStolerances");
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

  State4d state = options.initial_state;
  for (std::size_t k = 0; k < n; ++k) {
    data.tau1 = u.tau1[k];
    data.tau2 = u.tau2[k];
    result.states[k] = state;
    result.accelerations[k] = Accelerations(state, data.tau1, data.tau2, data.model);
    rec.theta[k] = state[0];
    rec.psi[k] = state[2];
    if (k + 1 == n) break;
    // Restart at the torque discontinuity: the multistep history must not straddle it.
    if (k > 0) Check(CVodeReInit(cvode.get(), u.t[k], y.get()), "CVodeReInit");
    Check(CVodeSetStopTime(cvode.get(), u.t[k + 1]), "CVodeSetStopTime");
    sunrealtype reached = u.t[k];
    Check(CVode(cvode.get(), u.t[k + 1], y.get(), &reached, CV_NORMAL), "CVode");
    for (int i = 0; i < 4; ++i) state[i] = x[i];
    if (!state.allFinite()) {
      throw std::runtime_error(fmt::format("simulation diverged at t = {} s", u.t[k + 1]));
    }
  }

  std::mt19937_64 generator(options.seed);
  AddGaussianNoise(options.noise_sigma_rad, &generator, &rec.theta);
  AddGaussianNoise(options.noise_sigma_rad, &generator, &rec.psi);
  Quantize(options.quantization_step_rad, &rec.theta);
  Quantize(options.quantization_step_rad, &rec.psi);
  return result;
}

}  // namespace hosmid
