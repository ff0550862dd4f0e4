#include "solvers/output_sensitivities.h"

#include <cmath>
#include <limits>

#include <ceres/jet.h>

#include "core/check.h"
#include "core/zoh_integrator.h"

namespace hosmid {
namespace {

// Forward-mode sensitivities with N ≥ layout.size() dual parts (the extra ones stay 0).
template <int N>
bool JetTrajectory(const ModelParameters<double>& model, const State4d& x0,
                   const std::vector<double>& t, const std::vector<Eigen::Vector2d>& torque,
                   int substeps, const SensitivityLayout& layout, const SensitivitySink& sink,
                   const PredictorInput* predictor) {
  using Jet = ceres::Jet<double, N>;
  // a + ε_i (the i-th dual part set), CHECKed to exist.
  auto dual = [](double a, int i) {
    HOSMID_CHECK(i >= 0 && i < N);
    Jet j(a);
    if (i >= 0 && i < N) j.v[i] = 1.0;
    return j;
  };
  // Seed the dual parts: column i of the Jacobian is the derivative along e_i.
  const double values[8] = {model.h, model.Jy, model.Jz, model.k1,
                            model.k2, model.k3, model.k4, model.D};
  Jet q[8];
  for (int i = 0; i < 7; ++i) q[i] = dual(values[i], i);
  if (layout.with_inertia_difference) {
    q[7] = dual(values[7], 7);
  } else if (layout.inertia_difference_is_Jy) {
    HOSMID_CHECK(model.D == model.Jy);
    q[7] = q[1];
  } else {
    q[7] = Jet(values[7]);
  }
  ModelParameters<Jet> p{q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7]};
  p.has_bias = model.has_bias;
  p.has_friction = model.has_friction;
  p.has_lag = model.has_lag;
  p.has_offsets = model.has_offsets;
  p.has_delay = model.has_delay;
  p.has_gain = model.has_gain;
  p.has_saturation = model.has_saturation;
  p.friction_velocity = model.friction_velocity;
  ModelParameters<double> values_of = model;
  // The extension parameters: constants, but the columns' (each group's parameters, in
  // the layout's column order) get their dual parts.
  const std::vector<std::size_t> rows = layout.ParameterRows();
  for (std::size_t row = 0; row < kParameterTable.size(); ++row) {
    if (kParameterTable[row].kind == ParameterKind::kExtension) ModelSlot(p, row) = Jet(ModelSlot(values_of, row));
  }
  for (int column = layout.extension_offset(); column < layout.initial_state_offset(); ++column) {
    const std::size_t row = rows[static_cast<std::size_t>(column)];
    HOSMID_CHECK(GroupFlag(values_of, kParameterTable[row].extension));
    ModelSlot(p, row) = dual(ModelSlot(values_of, row), column);
  }
  State<Jet> x;
  for (int i = 0; i < 4; ++i) {
    x[i] = layout.with_initial_state ? dual(x0[i], layout.initial_state_offset() + i)
                                     : Jet(x0[i]);
  }
  PredictorGain<Jet> gain = PredictorGain<Jet>::Constant(Jet(0.0));
  if (predictor != nullptr) {
    Jet intensity[kDisturbanceSize];
    for (int i = 0; i < kDisturbanceSize; ++i) {
      const double value = predictor->disturbance[i];
      intensity[i] = layout.with_disturbance ? dual(value, layout.predictor_offset() + i) : Jet(value);
    }
    gain = SteadyStateKalmanGain(p, intensity[0], intensity[1], predictor->sample_time_s);
  }
  return IntegrateHeldTorques<Jet>(
      p, x, t, torque, substeps,
      [&sink, &p, predictor, &gain](std::size_t k, State<Jet>& state) {
        if (!p.has_offsets && predictor == nullptr) {
          sink(k, state[0].a, state[2].a, state[0].v.data(), state[2].v.data());
          return;
        }
        const Eigen::Matrix<Jet, 2, 1> y = MeasuredAngles(state, p);
        sink(k, y[0].a, y[1].a, y[0].v.data(), y[1].v.data());
        if (predictor == nullptr || (predictor->excluded != nullptr && predictor->excluded[k] != 0)) return;
        CorrectPredictedState(&state, gain, Jet(predictor->measured[2 * k]) - y[0],
                              Jet(predictor->measured[2 * k + 1]) - y[1]);
      },
      [](const State<Jet>& state) {
        for (int i = 0; i < 4; ++i) {
          if (!std::isfinite(state[i].a)) return false;
        }
        return true;
      });
}

}  // namespace

OutputTrajectory ComputeOutputTrajectory(const ModelParameters<double>& model,
                                         const State4d& x0, const std::vector<double>& t,
                                         const std::vector<Eigen::Vector2d>& torque,
                                         int substeps, const SensitivityLayout& layout,
                                         bool with_jacobian, const PredictorInput* predictor) {
  HOSMID_CHECK(t.size() == torque.size());
  HOSMID_CHECK(substeps >= 1);
  const std::size_t n = t.size();
  OutputTrajectory result;
  result.outputs.setConstant(static_cast<Eigen::Index>(2 * n),
                             std::numeric_limits<double>::quiet_NaN());
  if (!with_jacobian) {
    const PredictorGain<double> gain =
        predictor != nullptr ? SteadyStateKalmanGain(model, predictor->disturbance[0], predictor->disturbance[1],
                                                     predictor->sample_time_s)
                             : PredictorGain<double>::Zero();
    result.finite = IntegrateHeldTorques<double>(
        model, x0, t, torque, substeps,
        [&result, &model, &gain, predictor](std::size_t k, State4d& x) {
          const Eigen::Vector2d y = MeasuredAngles<double>(x, model);
          result.outputs[static_cast<Eigen::Index>(2 * k)] = y[0];
          result.outputs[static_cast<Eigen::Index>(2 * k + 1)] = y[1];
          if (predictor == nullptr || (predictor->excluded != nullptr && predictor->excluded[k] != 0)) return;
          CorrectPredictedState(&x, gain, predictor->measured[2 * k] - y[0], predictor->measured[2 * k + 1] - y[1]);
        },
        [](const State4d& x) { return x.allFinite(); });
    return result;
  }

  const auto rows = static_cast<Eigen::Index>(2 * n);
  const int columns = layout.size();
  result.jacobian.setZero(rows, columns);
  result.finite = StreamOutputSensitivities(
      model, x0, t, torque, substeps, layout,
      [&result, columns](std::size_t k, double theta, double psi, const double* dtheta,
                         const double* dpsi) {
        const auto row = static_cast<Eigen::Index>(2 * k);
        result.outputs[row] = theta;
        result.outputs[row + 1] = psi;
        result.jacobian.row(row) = Eigen::Map<const Eigen::RowVectorXd>(dtheta, columns);
        result.jacobian.row(row + 1) = Eigen::Map<const Eigen::RowVectorXd>(dpsi, columns);
      },
      predictor);
  return result;
}

bool StreamOutputSensitivities(const ModelParameters<double>& model, const State4d& x0,
                               const std::vector<double>& t,
                               const std::vector<Eigen::Vector2d>& torque, int substeps,
                               const SensitivityLayout& layout, const SensitivitySink& sink,
                               const PredictorInput* predictor) {
  HOSMID_CHECK(t.size() == torque.size());
  HOSMID_CHECK(!layout.with_disturbance || predictor != nullptr);
  HOSMID_CHECK(substeps >= 1);
  // Even dual-part counts: measured faster than odd ones (Eigen packs pairs of doubles),
  // e.g. 80 ms for N = 12 against 93 ms for N = 11 per Jet pass over 10 s at 3 kHz.
  if (layout.size() <= 8) return JetTrajectory<8>(model, x0, t, torque, substeps, layout, sink, predictor);
  if (layout.size() <= 12) return JetTrajectory<12>(model, x0, t, torque, substeps, layout, sink, predictor);
  if (layout.size() <= 16) return JetTrajectory<16>(model, x0, t, torque, substeps, layout, sink, predictor);
  if (layout.size() <= 20) return JetTrajectory<20>(model, x0, t, torque, substeps, layout, sink, predictor);
  if (layout.size() <= 24) return JetTrajectory<24>(model, x0, t, torque, substeps, layout, sink, predictor);
  HOSMID_CHECK(layout.size() <= kMaxSensitivityColumns);
  return JetTrajectory<26>(model, x0, t, torque, substeps, layout, sink, predictor);
}

std::vector<std::size_t> SensitivityLayout::ParameterRows() const {
  std::vector<std::size_t> rows;
  for (std::size_t row = 0; row < kParameterTable.size(); ++row) {
    const ParameterInfo& info = kParameterTable[row];
    const bool column = info.kind == ParameterKind::kCore ||
                        (info.kind == ParameterKind::kInertiaDifference && with_inertia_difference) ||
                        (info.kind == ParameterKind::kExtension && extensions.Has(info.extension));
    if (column) rows.push_back(row);
  }
  return rows;
}

std::vector<std::string> SensitivityLayout::ColumnNames() const {
  std::vector<std::string> names;
  for (std::size_t row : ParameterRows()) names.emplace_back(kParameterTable[row].name);
  if (with_initial_state) {
    for (const char* n : {"theta0", "theta_rate0", "psi0", "psi_rate0"}) names.emplace_back(n);
  }
  if (with_disturbance) {
    for (const char* n : kDisturbanceNames) names.emplace_back(n);
  }
  return names;
}

}  // namespace hosmid
