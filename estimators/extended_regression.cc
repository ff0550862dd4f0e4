#include "estimators/extended_regression.h"

#include <cmath>
#include <optional>
#include <vector>

#include <fmt/format.h>

#include "estimators/least_squares.h"
#include "solvers/row_block_qr.h"

namespace hosmid {
namespace {

// The regression's candidate unknowns, each with its regressors in the pitch and yaw rows.
enum Column : int {
  kH,        // h (both channels), or with the gain group h/g1 (pitch)
  kHYaw,     // with the gain group: h/g2 (yaw)
  kJy,
  kJz,
  kK1,
  kK2,
  kK3,
  kK4,
  kE1,       // e1 = −k1 θ_off − b1 (offsets or bias)
  kE2,
  kC1,       // Coulomb
  kC2,
  kLag,      // T_a
  kColumns,
};

// Each candidate column's regressor of sample k in the pitch [0] and yaw [1] rows.
struct Regressors {
  double value[2][kColumns] = {};
  double torque[2] = {};
};

// The parameters of the regression's coefficients p (the candidate columns; known values
// in place): with the gain group the pitch ones scaled by g1, the yaw ones by g2; the
// offsets or biases from the constants, Coulomb torques clamped at 0.
Parameters ParametersOf(double (&p)[kColumns], const EquationErrorData& w, const ModelStructure& structure,
                        double friction_velocity, const std::map<std::string, double>& known) {
  const bool constant = structure.Has(ModelExtension::kOffsets) || structure.Has(ModelExtension::kBias);
  const bool gain = structure.Has(ModelExtension::kGain);
  // The gains' scale: pitch parameters are over g1, yaw ones over g2; with h known
  // g_i = h / (h/g_i), with a gain known h = g1 (h/g1) (or g2 (h/g2)).
  double g1 = 1.0, g2 = 1.0;
  if (gain) {
    auto given = [&](const char* name) -> std::optional<double> {
      const auto it = known.find(name);
      return it == known.end() ? std::nullopt : std::optional<double>(it->second);
    };
    const std::optional<double> h = given("h"), tau1_gain = given("tau1_gain"), tau2_gain = given("tau2_gain");
    const double h_value = h ? *h : tau1_gain ? *tau1_gain * p[kH] : tau2_gain ? *tau2_gain * p[kHYaw] : p[kH];
    g1 = h_value / p[kH];
    g2 = h_value / p[kHYaw];
    p[kH] = h_value;
  }
  Parameters q;
  q.h = p[kH];
  q.Jy = g1 * p[kJy];
  q.Jz = g2 * p[kJz];
  q.k1 = g1 * p[kK1];
  q.k2 = g1 * p[kK2];
  q.k3 = g2 * p[kK3];
  q.k4 = g2 * p[kK4];
  q.friction_velocity = friction_velocity;
  // The limits, not in the regression: the largest commands (nothing clipped).
  StructureDefaults defaults;
  defaults.tau1_limit = w.tau1.size() > 0 ? std::max(w.tau1.cwiseAbs().maxCoeff(), 1e-300) : 1.0;
  defaults.tau2_limit = w.tau2.size() > 0 ? std::max(w.tau2.cwiseAbs().maxCoeff(), 1e-300) : 1.0;
  q = WithStructure(q, structure, defaults);
  if (gain) {
    q.tau1_gain = g1;
    q.tau2_gain = g2;
  }
  if (constant) {
    const double e1 = g1 * p[kE1], e2 = g2 * p[kE2];
    if (structure.Has(ModelExtension::kOffsets)) {
      q.theta_offset = q.k1 > 0.0 ? -e1 / q.k1 : 0.0;
      q.psi_offset = q.k3 > 0.0 ? -e2 / q.k3 : 0.0;
    } else {
      q.tau1_bias = -e1;
      q.tau2_bias = -e2;
    }
  }
  if (structure.Has(ModelExtension::kFriction)) {
    q.coulomb1 = std::max(g1 * p[kC1], 0.0);
    q.coulomb2 = std::max(g2 * p[kC2], 0.0);
  }
  if (structure.Has(ModelExtension::kLag)) q.actuator_lag = p[kLag];
  return q;
}

}  // namespace

ExtendedRegressionResult SolveExtendedRegression(const EquationErrorData& w, const ModelStructure& structure,
                                                 double friction_velocity, double max_condition_number,
                                                 const std::map<std::string, double>& known) {
  ExtendedRegressionResult r;
  const Eigen::Index n = w.size();
  const bool constant = structure.Has(ModelExtension::kOffsets) || structure.Has(ModelExtension::kBias);
  const bool friction = structure.Has(ModelExtension::kFriction);
  const bool lag = structure.Has(ModelExtension::kLag);
  const bool gain = structure.Has(ModelExtension::kGain);
  // Values known beforehand (fixed parameters; k1 = k3 = 0 without springs) leave the
  // unknowns: their terms move to the torque side. With the gain group the regression
  // estimates every pitch parameter over g1 and every yaw one over g2 (h split into h/g1
  // and h/g2): a known h, or a known gain, sets the scale afterwards.
  std::optional<double> value_of[kColumns];
  auto given = [&](const char* name) -> std::optional<double> {
    const auto it = known.find(name);
    return it == known.end() ? std::nullopt : std::optional<double>(it->second);
  };
  if (!gain) value_of[kH] = given("h");
  value_of[kJy] = gain ? std::nullopt : given("Jy");
  value_of[kJz] = gain ? std::nullopt : given("Jz");
  const char* ks[4] = {"k1", "k2", "k3", "k4"};
  for (int i = 0; i < 4; ++i) value_of[kK1 + i] = gain ? std::nullopt : given(ks[i]);
  if (!structure.springs) value_of[kK1] = value_of[kK3] = 0.0;
  std::vector<int> unknowns;
  for (int c = 0; c < kColumns; ++c) {
    const bool in_model = c < kE1 ? (c != kHYaw || gain) : (c <= kE2 ? constant : c <= kC2 ? friction : lag);
    if (in_model && !value_of[c]) unknowns.push_back(c);
  }
  const int columns = static_cast<int>(unknowns.size());
  if (n < columns + 2) {
    r.status = Status(StatusCode::kInvalidData, fmt::format("extended regression needs more than {} samples", columns));
    return r;
  }
  // dτ/dt by central differences within the row's record (one-sided at its ends).
  auto rate = [&](const Eigen::VectorXd& u, Eigen::Index k) {
    const EquationErrorData::Piece& piece = w.PieceOf(k);
    const Eigen::Index a = std::max<Eigen::Index>(k - 1, piece.begin), b = std::min<Eigen::Index>(k + 1, piece.end - 1);
    return (u[b] - u[a]) / (static_cast<double>(b - a) * piece.sample_time_s);
  };
  auto regressors = [&](Eigen::Index k) {
    Regressors g;
    const double c = std::cos(w.theta[k]);
    const double s = std::sin(w.theta[k]);
    g.value[0][kH] = w.psi_d[k] * c;
    g.value[0][kJy] = w.theta_dd[k] + w.psi_d[k] * w.psi_d[k] * s * c;
    g.value[0][kK1] = w.theta[k];
    g.value[0][kK2] = w.theta_d[k];
    g.value[1][gain ? kHYaw : kH] = -w.theta_d[k] * c;
    g.value[1][kJy] = -s * s * w.psi_dd[k] - 2.0 * s * c * w.theta_d[k] * w.psi_d[k];
    g.value[1][kJz] = w.psi_dd[k];
    g.value[1][kK3] = w.psi[k];
    g.value[1][kK4] = w.psi_d[k];
    g.value[0][kE1] = g.value[1][kE2] = 1.0;
    g.value[0][kC1] = std::tanh(w.theta_d[k] / friction_velocity);
    g.value[1][kC2] = std::tanh(w.psi_d[k] / friction_velocity);
    g.value[0][kLag] = rate(w.tau1, k);
    g.value[1][kLag] = rate(w.tau2, k);
    g.torque[0] = w.tau1[k];
    g.torque[1] = w.tau2[k];
    for (int ch = 0; ch < 2; ++ch) {
      for (int col = 0; col < kColumns; ++col) {
        if (value_of[col]) g.torque[ch] -= *value_of[col] * g.value[ch][col];
      }
    }
    return g;
  };
  auto fill = [&](Eigen::Index k, auto& pitch, auto& yaw) {
    const Regressors g = regressors(k);
    for (int j = 0; j < columns; ++j) {
      pitch[j] = g.value[0][unknowns[static_cast<std::size_t>(j)]];
      yaw[j] = g.value[1][unknowns[static_cast<std::size_t>(j)]];
    }
    pitch[columns] = g.torque[0];
    yaw[columns] = g.torque[1];
  };
  // Named references, not a structured binding: clang 14 (the sanitizer and fuzz
  // builds) cannot capture a binding in the lambda below.
  const std::pair<Eigen::MatrixXd, Eigen::MatrixXd> factors = ChannelFactors(w, columns + 1, 0.0, fill);
  const Eigen::MatrixXd& pitch_factor = factors.first;
  const Eigen::MatrixXd& yaw_factor = factors.second;
  auto solve = [&](double pitch_weight, double yaw_weight) {
    RowBlockQr both(columns + 1);
    both.AddRows(pitch_weight * pitch_factor);
    both.AddRows(yaw_weight * yaw_factor);
    return FirstSolution(SolveScaledLeastSquaresFromFactor(both.R(), columns, max_condition_number), 2 * n);
  };
  LeastSquaresSolution ls = solve(1.0, 1.0);
  if (ls.coefficients.allFinite() && ls.coefficients.size() == columns) {
    const double rms_pitch = ResidualNormFromFactor(pitch_factor, ls.coefficients);
    const double rms_yaw = ResidualNormFromFactor(yaw_factor, ls.coefficients);
    if (rms_pitch > 0.0 && rms_yaw > 0.0 && std::isfinite(rms_pitch) && std::isfinite(rms_yaw)) {
      ls = solve(1.0 / rms_pitch, 1.0 / rms_yaw);
    }
  }
  r.condition_number = ls.condition_number;
  if (!ls.usable()) {
    r.status = Status(StatusCode::kIllConditioned,
                      fmt::format("the extended regressor ({}) is singular (condition number {:.3g})",
                                  structure.ToString(), ls.condition_number));
    return r;
  }
  double p[kColumns] = {};
  for (int c = 0; c < kColumns; ++c) p[c] = value_of[c].value_or(0.0);
  for (int j = 0; j < columns; ++j) p[unknowns[static_cast<std::size_t>(j)]] = ls.coefficients[j];
  Parameters& q = r.parameters;
  q = ParametersOf(p, w, structure, friction_velocity, known);
  std::string why;
  if (!q.IsValid(&why)) {
    // An unphysical extension (a negative lag from noise) is not a reason to give up the
    // start: clamp it; unphysical h, J are.
    if (q.actuator_lag && *q.actuator_lag < 0.0) q.actuator_lag = 0.0;
    if (!q.IsValid(&why)) {
      r.status = Status(StatusCode::kInsufficientExcitation,
                        "the extended regression gives unphysical parameters: " + why);
      return r;
    }
  }
  r.status = Status::Success();
  return r;
}

}  // namespace hosmid
