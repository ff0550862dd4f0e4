#include "estimators/extended_regression.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include <fmt/format.h>

#include "estimators/least_squares.h"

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
Parameters ParametersOf(double (&p)[kColumns], const ModelStructure& structure, double friction_velocity,
                        const std::map<std::string, double>& known, const double (&limit)[2]) {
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
  // The limits: fitted to the needed torques (SaturationRows), or the largest commands.
  StructureDefaults defaults;
  defaults.tau1_limit = limit[0];
  defaults.tau2_limit = limit[1];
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

// The regression of one structure: its unknown columns (known values on the torque
// side) and each row's regressors.
class Regression {
 public:
  Regression(const EquationErrorData& w, const ModelStructure& structure, double friction_velocity,
             const std::map<std::string, double>& known)
      : w_(w), friction_velocity_(friction_velocity), gain_(structure.Has(ModelExtension::kGain)) {
    const bool constant = structure.Has(ModelExtension::kOffsets) || structure.Has(ModelExtension::kBias);
    const bool friction = structure.Has(ModelExtension::kFriction);
    const bool lag = structure.Has(ModelExtension::kLag);
    // Values known beforehand (fixed parameters; k1 = k3 = 0 without springs) leave the
    // unknowns: their terms move to the torque side. With the gain group the regression
    // estimates every pitch parameter over g1 and every yaw one over g2 (h split into h/g1
    // and h/g2): a known h, or a known gain, sets the scale afterwards.
    auto given = [&](const char* name) -> std::optional<double> {
      const auto it = known.find(name);
      return it == known.end() ? std::nullopt : std::optional<double>(it->second);
    };
    if (!gain_) value_of_[kH] = given("h");
    value_of_[kJy] = gain_ ? std::nullopt : given("Jy");
    value_of_[kJz] = gain_ ? std::nullopt : given("Jz");
    const char* ks[4] = {"k1", "k2", "k3", "k4"};
    for (int i = 0; i < 4; ++i) value_of_[kK1 + i] = gain_ ? std::nullopt : given(ks[i]);
    if (!structure.springs) value_of_[kK1] = value_of_[kK3] = 0.0;
    for (int c = 0; c < kColumns; ++c) {
      const bool in_model = c < kE1 ? (c != kHYaw || gain_) : (c <= kE2 ? constant : c <= kC2 ? friction : lag);
      if (in_model && !value_of_[c]) unknowns_.push_back(c);
    }
  }

  int columns() const { return static_cast<int>(unknowns_.size()); }

  // Row k's regressors, the known columns' terms moved to the torque side.
  Regressors At(Eigen::Index k) const {
    const EquationErrorData& w = w_;
    Regressors g;
    const double c = std::cos(w.theta[k]);
    const double s = std::sin(w.theta[k]);
    g.value[0][kH] = w.psi_d[k] * c;
    g.value[0][kJy] = w.theta_dd[k] + w.psi_d[k] * w.psi_d[k] * s * c;
    g.value[0][kK1] = w.theta[k];
    g.value[0][kK2] = w.theta_d[k];
    g.value[1][gain_ ? kHYaw : kH] = -w.theta_d[k] * c;
    g.value[1][kJy] = -s * s * w.psi_dd[k] - 2.0 * s * c * w.theta_d[k] * w.psi_d[k];
    g.value[1][kJz] = w.psi_dd[k];
    g.value[1][kK3] = w.psi[k];
    g.value[1][kK4] = w.psi_d[k];
    g.value[0][kE1] = g.value[1][kE2] = 1.0;
    g.value[0][kC1] = std::tanh(w.theta_d[k] / friction_velocity_);
    g.value[1][kC2] = std::tanh(w.psi_d[k] / friction_velocity_);
    g.value[0][kLag] = Rate(w.tau1, k);
    g.value[1][kLag] = Rate(w.tau2, k);
    g.torque[0] = w.tau1[k];
    g.torque[1] = w.tau2[k];
    for (int ch = 0; ch < 2; ++ch) {
      for (int col = 0; col < kColumns; ++col) {
        if (value_of_[col]) g.torque[ch] -= *value_of_[col] * g.value[ch][col];
      }
    }
    return g;
  }

  // Column-scaled least squares over the rows whose `use` flag is set (per channel; all
  // rows when empty), each channel re-weighted by its first-pass residual RMS.
  // With cutoff_hz > 0 every column and the torque side are zero-phase low-passed
  // (exact: the equation is linear in the coefficients) before the rows are left out.
  LeastSquaresSolution Solve(const std::vector<unsigned char> (&use)[2], double max_condition_number,
                             double cutoff_hz) const {
    const int columns = this->columns();
    auto fill = [&](Eigen::Index k, auto& pitch, auto& yaw) {
      const Regressors g = At(k);
      for (int j = 0; j < columns; ++j) {
        pitch[j] = g.value[0][unknowns_[static_cast<std::size_t>(j)]];
        yaw[j] = g.value[1][unknowns_[static_cast<std::size_t>(j)]];
      }
      pitch[columns] = g.torque[0];
      yaw[columns] = g.torque[1];
    };
    // Named references, not a structured binding: clang 14 (the sanitizer and fuzz
    // builds) cannot capture a binding in the lambda below.
    const std::pair<Eigen::MatrixXd, Eigen::MatrixXd> factors = ChannelFactors(w_, columns + 1, cutoff_hz, fill, &use);
    const Eigen::MatrixXd& pitch_factor = factors.first;
    const Eigen::MatrixXd& yaw_factor = factors.second;
    return SolveChannelFactors(pitch_factor, yaw_factor, columns, max_condition_number, 2 * w_.size(), true);
  }

  // The command row k of channel ch needed under coefficients c (the model's torque over
  // the gain): the logged command less the row's equation error.
  double Needed(const Eigen::VectorXd& c, Eigen::Index k, int ch) const {
    const Regressors g = At(k);
    double model = 0.0;
    for (int j = 0; j < columns(); ++j) model += c[j] * g.value[ch][unknowns_[static_cast<std::size_t>(j)]];
    return (ch == 0 ? w_.tau1[k] : w_.tau2[k]) - (g.torque[ch] - model);
  }

  // The coefficients of every candidate column (known values in place).
  void Coefficients(const Eigen::VectorXd& c, double (&p)[kColumns]) const {
    for (int col = 0; col < kColumns; ++col) p[col] = value_of_[col].value_or(0.0);
    for (int j = 0; j < columns(); ++j) p[unknowns_[static_cast<std::size_t>(j)]] = c[j];
  }

 private:
  // dτ/dt by central differences within the row's record (one-sided at its ends).
  double Rate(const Eigen::VectorXd& u, Eigen::Index k) const {
    const EquationErrorData::Piece& piece = w_.PieceOf(k);
    const Eigen::Index a = std::max<Eigen::Index>(k - 1, piece.begin);
    const Eigen::Index b = std::min<Eigen::Index>(k + 1, piece.end - 1);
    return (u[b] - u[a]) / (static_cast<double>(b - a) * piece.sample_time_s);
  }

  const EquationErrorData& w_;
  double friction_velocity_;
  bool gain_;
  std::optional<double> value_of_[kColumns];
  std::vector<int> unknowns_;
};

// ---- Saturation -------------------------------------------------------------------------
// The clipped rows would bias the regression (their applied torque is the limit, not the
// logged command): it is solved on the rows whose commands stay below a threshold within
// kSaturationGuardSamples (the derivative estimates spread a clip's torque step over a few
// samples), first kSaturationFirstThreshold × the channel's largest command — below the
// lowest limit a record is expected to have — then, once a limit is fitted, just below
// it. Each limit is the L of clip(τ, ±L) that best matches the needed commands of every
// row in least squares (FitLimit).
constexpr Eigen::Index kSaturationGuardSamples = 5;
constexpr double kSaturationFirstThreshold = 0.3;
constexpr double kSaturationSecondThreshold = 0.9;  // × the first pass's limit
constexpr int kLimitGridPoints = 200;

// The guard of a prefiltered regression: its zero-phase low-pass (a second-order
// Butterworth section run both ways) spreads a row over about 1 / (2 f_c) on each side.
Eigen::Index GuardSamples(double cutoff_hz, double sample_time_s) {
  if (!(cutoff_hz > 0.0)) return kSaturationGuardSamples;
  const double spread = 0.5 / (cutoff_hz * sample_time_s);
  return std::max(kSaturationGuardSamples, static_cast<Eigen::Index>(std::ceil(std::min(spread, 1e6))));
}

// The rows whose |command| stays ≤ threshold from k − guard to k + guard within its piece.
std::vector<unsigned char> RowsBelow(const EquationErrorData& w, const Eigen::VectorXd& tau, double threshold,
                                     double cutoff_hz) {
  const Eigen::Index n = w.size();
  std::vector<unsigned char> use(static_cast<std::size_t>(n), 0);
  for (const EquationErrorData::Piece& piece : w.pieces) {
    const Eigen::Index guard = GuardSamples(cutoff_hz, piece.sample_time_s);
    for (Eigen::Index k = piece.begin; k < piece.end; ++k) {
      bool below = true;
      const Eigen::Index a = std::max(piece.begin, k - guard);
      const Eigen::Index b = std::min(piece.end - 1, k + guard);
      for (Eigen::Index j = a; j <= b && below; ++j) below = std::abs(tau[j]) <= threshold;
      use[static_cast<std::size_t>(k)] = below ? 1 : 0;
    }
  }
  return use;
}

double Clip(double tau, double limit) { return std::clamp(tau, -limit, limit); }

// argmin over L ∈ (0, peak] of Σ_k (needed_k − clip(τ_k, L))²: a grid of fractions of
// the peak, then a golden-section refinement between the best point's neighbours.
double FitLimit(const Eigen::VectorXd& tau, const std::vector<double>& needed, double peak) {
  auto cost = [&](double limit) {
    double sum = 0.0;
    for (Eigen::Index k = 0; k < tau.size(); ++k) {
      const double e = needed[static_cast<std::size_t>(k)] - Clip(tau[k], limit);
      sum += e * e;
    }
    return sum;
  };
  const double step = peak / kLimitGridPoints;
  int best = kLimitGridPoints;
  double best_cost = cost(peak);
  for (int i = 1; i < kLimitGridPoints; ++i) {
    const double c = cost(i * step);
    if (c < best_cost) {
      best_cost = c;
      best = i;
    }
  }
  double a = std::max(best - 1, 1) * step, b = std::min(best + 1, kLimitGridPoints) * step;
  const double ratio = (std::sqrt(5.0) - 1.0) / 2.0;
  for (int i = 0; i < 40; ++i) {
    const double x1 = b - ratio * (b - a), x2 = a + ratio * (b - a);
    if (cost(x1) < cost(x2)) {
      b = x2;
    } else {
      a = x1;
    }
  }
  return std::min(0.5 * (a + b), peak);
}

// Σ v² of a series of w's rows, zero-phase low-passed within each piece first when
// cutoff_hz > 0.
double FilteredSumOfSquares(const EquationErrorData& w, Eigen::VectorXd v, double cutoff_hz) {
  if (cutoff_hz > 0.0) {
    for (const EquationErrorData::Piece& piece : w.pieces) {
      ZeroPhaseLowPass(cutoff_hz, piece.sample_time_s, v.segment(piece.begin, piece.end - piece.begin));
    }
  }
  return v.squaredNorm();
}

double Peak(const Eigen::VectorXd& tau) { return tau.size() > 0 ? std::max(tau.cwiseAbs().maxCoeff(), 1e-300) : 1.0; }

}  // namespace

bool InertiasAgree(const Parameters& a, const Parameters& b) {
  auto agree = [](double x, double y) {
    return std::abs(x - y) <= kPrefilterAgreement * std::max(std::abs(x), std::abs(y));
  };
  return agree(a.Jy, b.Jy) && agree(a.Jz, b.Jz);
}

ExtendedRegressionResult SolveExtendedRegression(const EquationErrorData& w, const ModelStructure& structure,
                                                 double friction_velocity, double max_condition_number,
                                                 const std::map<std::string, double>& known,
                                                 double prefilter_cutoff_hz) {
  ExtendedRegressionResult r;
  if (prefilter_cutoff_hz > 0.0 && !(prefilter_cutoff_hz * w.sample_time_s < 0.5)) {
    r.status = Status(StatusCode::kInvalidData,
                      fmt::format("the extended regression's prefilter cutoff {} Hz is above the Nyquist frequency {} Hz",
                                  prefilter_cutoff_hz, 0.5 / w.sample_time_s));
    return r;
  }
  const Regression regression(w, structure, friction_velocity, known);
  const int columns = regression.columns();
  const Eigen::Index n = w.size();
  if (n < columns + 2) {
    r.status = Status(StatusCode::kInvalidData, fmt::format("extended regression needs more than {} samples", columns));
    return r;
  }
  const Eigen::VectorXd* tau[2] = {&w.tau1, &w.tau2};
  const char* limit_names[2] = {"tau1_limit", "tau2_limit"};
  const double peak[2] = {Peak(w.tau1), Peak(w.tau2)};
  // Without saturation the limits are the largest commands (nothing clipped); with it,
  // a known limit, or one fitted in the passes below.
  double limit[2] = {peak[0], peak[1]};
  bool fit_limit[2] = {false, false};
  const bool saturation = structure.Has(ModelExtension::kSaturation);
  for (int ch = 0; ch < 2; ++ch) {
    const auto it = known.find(limit_names[ch]);
    if (saturation && it != known.end()) limit[ch] = it->second;
    fit_limit[ch] = saturation && it == known.end();
  }
  std::vector<unsigned char> use[2];
  // Enough rows below a threshold to solve on (else all rows: the limit stays the peak).
  auto rows_below = [&](int ch, double threshold) {
    std::vector<unsigned char> rows = RowsBelow(w, *tau[ch], threshold, prefilter_cutoff_hz);
    const auto count = static_cast<Eigen::Index>(std::count(rows.begin(), rows.end(), 1));
    if (count < std::max<Eigen::Index>(2 * (columns + 2), n / 20)) rows.clear();
    return rows;
  };
  for (int ch = 0; ch < 2; ++ch) {
    if (saturation) use[ch] = rows_below(ch, fit_limit[ch] ? kSaturationFirstThreshold * peak[ch] : limit[ch]);
  }
  LeastSquaresSolution ls = regression.Solve(use, max_condition_number, prefilter_cutoff_hz);
  for (int pass = 0; pass < 2 && (fit_limit[0] || fit_limit[1]) && ls.usable(); ++pass) {
    for (int ch = 0; ch < 2; ++ch) {
      if (!fit_limit[ch] || use[ch].empty()) continue;
      std::vector<double> needed(static_cast<std::size_t>(n));
      for (Eigen::Index k = 0; k < n; ++k) needed[static_cast<std::size_t>(k)] = regression.Needed(ls.coefficients, k, ch);
      limit[ch] = FitLimit(*tau[ch], needed, peak[ch]);
    }
    if (pass == 1) break;
    // The second pass on the rows below the fitted limits (more of the record).
    for (int ch = 0; ch < 2; ++ch) {
      if (fit_limit[ch] && !use[ch].empty()) {
        use[ch] = rows_below(ch, std::max(kSaturationSecondThreshold * limit[ch], kSaturationFirstThreshold * peak[ch]));
      }
    }
    ls = regression.Solve(use, max_condition_number, prefilter_cutoff_hz);
  }
  r.condition_number = ls.condition_number;
  if (!ls.usable()) {
    r.status = Status(StatusCode::kIllConditioned,
                      fmt::format("the extended regressor ({}) is singular (condition number {:.3g})",
                                  structure.ToString(), ls.condition_number));
    return r;
  }
  double p[kColumns] = {};
  regression.Coefficients(ls.coefficients, p);
  Parameters& q = r.parameters;
  q = ParametersOf(p, structure, friction_velocity, known, limit);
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
  // The equation errors of every row in torque units, the clipped commands applied (with
  // a prefilter, filtered as the regression's rows were).
  const double gains[2] = {q.tau1_gain.value_or(1.0), q.tau2_gain.value_or(1.0)};
  for (int ch = 0; ch < 2; ++ch) {
    Eigen::VectorXd e(n);
    for (Eigen::Index k = 0; k < n; ++k) {
      e[k] = gains[ch] * (regression.Needed(ls.coefficients, k, ch) - Clip((*tau[ch])[k], limit[ch]));
    }
    r.residual_sum_squares[ch] = FilteredSumOfSquares(w, std::move(e), prefilter_cutoff_hz);
    r.torque_sum_squares[ch] = FilteredSumOfSquares(w, *tau[ch], prefilter_cutoff_hz);
  }
  r.rows = n;
  r.unknowns = columns + (fit_limit[0] ? 1 : 0) + (fit_limit[1] ? 1 : 0);
  r.status = Status::Success();
  return r;
}

}  // namespace hosmid
