#include "solvers/output_sensitivities.h"

#include <algorithm>
#include <barrier>
#include <cmath>
#include <limits>

#include <ceres/jet.h>

#include "core/check.h"
#include "core/parallel.h"
#include "core/zoh_integrator.h"

namespace hosmid {
namespace {

// Forward-mode sensitivities of the columns [first, first + N) of the layout (dual part j
// is column first + j; parts beyond layout.size() stay 0; the other columns are constants).
// Each dual part is computed from the values and its own column's parts only, so a column's
// figures do not depend on which other columns ride along.
template <int N>
bool JetTrajectory(const ModelParameters<double>& model, const State4d& x0,
                   const std::vector<double>& t, const std::vector<Eigen::Vector2d>& torque,
                   int substeps, const SensitivityLayout& layout, const SensitivitySink& sink,
                   const PredictorInput* predictor, int first = 0) {
  using Jet = ceres::Jet<double, N>;
  HOSMID_CHECK(first >= 0 && first < std::max(layout.size(), 1));
  // a + ε_i (column i's dual part set when this pass carries it).
  auto dual = [first](double a, int i) {
    HOSMID_CHECK(i >= 0 && i < kMaxSensitivityColumns);
    Jet j(a);
    if (i >= first && i < first + N) j.v[i - first] = 1.0;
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
  result.jacobian.setZero(rows, layout.size());
  result.finite = ComputeOutputSensitivities(model, x0, t, torque, substeps, layout, result.outputs.data(),
                                             result.jacobian.data(), predictor);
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

namespace {

// One half of a split pass: columns [first, first + count) with the smallest Jet that holds them.
bool HalfPass(const ModelParameters<double>& model, const State4d& x0, const std::vector<double>& t,
              const std::vector<Eigen::Vector2d>& torque, int substeps, const SensitivityLayout& layout,
              const SensitivitySink& sink, const PredictorInput* predictor, int first, int count) {
  if (count <= 6) return JetTrajectory<6>(model, x0, t, torque, substeps, layout, sink, predictor, first);
  if (count <= 8) return JetTrajectory<8>(model, x0, t, torque, substeps, layout, sink, predictor, first);
  if (count <= 12) return JetTrajectory<12>(model, x0, t, torque, substeps, layout, sink, predictor, first);
  return JetTrajectory<16>(model, x0, t, torque, substeps, layout, sink, predictor, first);
}

}  // namespace

bool ChunkOutputSensitivities(const ModelParameters<double>& model, const State4d& x0,
                              const std::vector<double>& t, const std::vector<Eigen::Vector2d>& torque, int substeps,
                              const SensitivityLayout& layout, const SensitivityChunkSink& sink,
                              const PredictorInput* predictor) {
  HOSMID_CHECK(t.size() == torque.size());
  HOSMID_CHECK(!layout.with_disturbance || predictor != nullptr);
  HOSMID_CHECK(substeps >= 1);
  const int m = layout.size();
  const auto width = static_cast<std::size_t>(m);
  const std::size_t n = t.size();
  constexpr std::size_t kChunk = kSensitivityChunkSamples;
  // Two chunk slots: one being filled while the other is handed to the sink.
  std::vector<double> rows(2 * 2 * kChunk * width), outputs(2 * 2 * kChunk);
  auto rows_of = [&](std::size_t c) { return rows.data() + (c % 2) * 2 * kChunk * width; };
  auto outputs_of = [&](std::size_t c) { return outputs.data() + (c % 2) * 2 * kChunk; };
  auto hand_over_last = [&] {
    if (n % kChunk != 0) sink(n - n % kChunk, n % kChunk, outputs_of(n / kChunk), rows_of(n / kChunk));
  };
  if (!SplitsOutputSensitivities(m)) {
    const bool finite = StreamOutputSensitivities(
        model, x0, t, torque, substeps, layout,
        [&](std::size_t k, double theta, double psi, const double* dtheta, const double* dpsi) {
          const std::size_t c = k / kChunk, i = k % kChunk;
          outputs_of(c)[2 * i] = theta;
          outputs_of(c)[2 * i + 1] = psi;
          std::copy_n(dtheta, width, rows_of(c) + 2 * i * width);
          std::copy_n(dpsi, width, rows_of(c) + (2 * i + 1) * width);
          if (i + 1 == kChunk) sink(c * kChunk, kChunk, outputs_of(c), rows_of(c));
        },
        predictor);
    if (finite) hand_over_last();
    return finite;
  }
  // Two passes side by side: columns [0, half) with the outputs, and [half, m). Both write
  // their columns of a chunk into its slot and meet at its end; then the first hands it to
  // the sink while the second fills the next slot (which the sink is done with: the first
  // fills its columns of a chunk only after handing over the one before). A pass that ends
  // (the last sample, a divergence, an exception) leaves the meeting, so the other never
  // waits for it.
  const int half = (m + 1) / 2;
  std::barrier<> meet(2);
  bool finite[2] = {true, true};
  ParallelFor(2, [&](std::size_t part) {
    const int first = part == 0 ? 0 : half;
    const int count = part == 0 ? half : m - half;
    const SensitivitySink write = [&, first, count, part](std::size_t k, double theta, double psi,
                                                         const double* dtheta, const double* dpsi) {
      const std::size_t c = k / kChunk, i = k % kChunk;
      if (part == 0) {
        outputs_of(c)[2 * i] = theta;
        outputs_of(c)[2 * i + 1] = psi;
      }
      std::copy_n(dtheta, count, rows_of(c) + 2 * i * width + static_cast<std::size_t>(first));
      std::copy_n(dpsi, count, rows_of(c) + (2 * i + 1) * width + static_cast<std::size_t>(first));
      if (i + 1 == kChunk) {
        meet.arrive_and_wait();
        if (part == 0) sink(c * kChunk, kChunk, outputs_of(c), rows_of(c));
      }
    };
    try {
      finite[part] = HalfPass(model, x0, t, torque, substeps, layout, write, predictor, first, count);
    } catch (...) {
      meet.arrive_and_drop();
      throw;
    }
    meet.arrive_and_drop();
  });
  if (!finite[0] || !finite[1]) return false;
  hand_over_last();  // both passes have written it (ParallelFor has joined them)
  return true;
}

bool ComputeOutputSensitivities(const ModelParameters<double>& model, const State4d& x0,
                                const std::vector<double>& t, const std::vector<Eigen::Vector2d>& torque,
                                int substeps, const SensitivityLayout& layout, double* outputs, double* jacobian,
                                const PredictorInput* predictor) {
  const auto width = static_cast<std::size_t>(layout.size());
  return ChunkOutputSensitivities(
      model, x0, t, torque, substeps, layout,
      [&](std::size_t first, std::size_t count, const double* chunk_outputs, const double* chunk_rows) {
        std::copy_n(chunk_outputs, 2 * count, outputs + 2 * first);
        std::copy_n(chunk_rows, 2 * count * width, jacobian + 2 * first * width);
      },
      predictor);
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
