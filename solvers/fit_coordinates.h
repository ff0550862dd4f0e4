#ifndef HOSMID_SOLVERS_FIT_COORDINATES_H_
#define HOSMID_SOLVERS_FIT_COORDINATES_H_

// The coordinates of the output-error fit (solvers/output_error_fit.h) and its start in
// them: internal to the fit, kept apart so that the fit's file holds the Ceres problem
// and its stages only. No third-party solver header here.

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/dynamics.h"
#include "core/model_structure.h"
#include "core/parameters.h"
#include "core/predictor.h"
#include "solvers/output_error_fit.h"
#include "solvers/output_sensitivities.h"

namespace hosmid {

// The fitted coordinates z and their map to the physical q of SensitivityLayout order:
//   q_i = exp(z_i) for h, Jy, Jz (and D, actuator_lag),
//   q_i = s_i z_i for the others (z_i ≥ 0 for k1..k4 and the Coulomb torques),
//   x_i(t_0) = c_i z_i,
//   q_i = exp(z_i) for the predictor's disturbance intensities (core/predictor.h).
// The scales make the Jacobian columns comparable (so that ceres::Covariance's rank
// test is not fooled by units): a relative change of a parameter moves the outputs by
// about the motion amplitude a; so do an angle offset of a and a rate offset of a ω_n
// (an initial rate excites the nutation with amplitude θ̇0/ω_n); a bias or Coulomb
// torque of k̄ a (k̄ the mean spring and damping constant) moves them about as much.
struct Coordinates {
  SensitivityLayout layout;
  std::vector<std::string> names;   // layout.ColumnNames()
  Eigen::VectorXd scale;            // s_i, c_i of the linear coordinates (1 for the logarithmic)
  std::vector<bool> logarithmic;
  std::vector<bool> nonnegative;    // z_i ≥ 0
  // The model's fixed part: flags and friction velocity of the fitted structure.
  ModelParameters<double> base{};

  int size() const { return layout.size(); }
  bool IsLogarithmic(int i) const { return logarithmic[static_cast<std::size_t>(i)]; }
  // The column of a parameter name, −1 if it is not one.
  int Column(std::string_view name) const {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) return static_cast<int>(i);
    }
    return -1;
  }

  Eigen::VectorXd ToZ(const Parameters& p, const State4d& x0,
                      const Eigen::Vector2d& disturbance = Eigen::Vector2d::Ones()) const {
    Eigen::VectorXd z(size());
    const int state = layout.initial_state_offset();
    const int predictor = layout.predictor_offset();
    for (int i = 0; i < size(); ++i) {
      const double q = i < state       ? (names[i] == "D" ? p.inertia_difference() : *FindParameter(p, names[i]))
                       : i < predictor ? x0[i - state]
                                       : disturbance[i - predictor];
      z[i] = IsLogarithmic(i) ? std::log(q) : q / scale[i];
    }
    return z;
  }
  // Physical q (layout order) and dq/dz (diagonal).
  void ToPhysical(const double* z, Eigen::VectorXd* q, Eigen::VectorXd* dq_dz) const {
    q->resize(size());
    dq_dz->resize(size());
    for (int i = 0; i < size(); ++i) {
      if (IsLogarithmic(i)) {
        (*q)[i] = std::exp(z[i]);
        (*dq_dz)[i] = (*q)[i];
      } else {
        (*q)[i] = scale[i] * z[i];
        (*dq_dz)[i] = scale[i];
      }
    }
  }
  ModelParameters<double> Model(const Eigen::VectorXd& q) const {
    ModelParameters<double> m = base;
    const std::vector<std::size_t> rows = layout.ParameterRows();
    for (std::size_t i = 0; i < rows.size(); ++i) ModelSlot(m, rows[i]) = q[static_cast<Eigen::Index>(i)];
    if (!layout.with_inertia_difference) m.D = q[1];
    return m;
  }
  State4d InitialState(const Eigen::VectorXd& q) const {
    return q.segment<4>(layout.initial_state_offset());
  }
  // The predictor's disturbance intensities q1, q2 of q (zero without them).
  Eigen::Vector2d Disturbance(const Eigen::VectorXd& q) const {
    if (!layout.with_disturbance) return Eigen::Vector2d::Zero();
    return q.segment<kDisturbanceSize>(layout.predictor_offset());
  }
  Parameters ToParameters(const Eigen::VectorXd& q) const {
    Parameters p;
    p.friction_velocity = base.friction_velocity;
    for (int i = 0; i < layout.initial_state_offset(); ++i) SetParameter(&p, names[i], q[i]);
    return p;
  }
};

// k1..k4 start: a negative equation-error value is lifted to this fraction of the largest
// |k| (or of h, in N·m·s/rad, if all vanish) so that the bound z ≥ 0 holds; every k's
// coordinate scale s_i is at least that much (0 stays 0: a fit's k at its bound).
inline constexpr double kSpringFloorFraction = 1e-2;
// Motion amplitude a of the state scales c_i when the angles do not move at all, rad.
inline constexpr double kStillMotionScaleRad = 1e-3;

// actuator_lag start when the start has none, in sample times: a quarter sample, well
// inside the range a 3 kHz record resolves.
inline constexpr double kDefaultLagStartSamples = 0.25;

// The start in the fitted coordinates: p0 (springs lifted, D as the options say, the
// fitted extensions set), z0, the fixed columns and the z bounds.
struct StartPoint {
  Coordinates coordinates;
  Parameters parameters;  // p0
  Eigen::VectorXd z;      // z0
  std::vector<int> fixed;                  // columns held at z0
  std::vector<std::pair<int, double>> lower, upper;  // z bounds by column

  // Free columns, increasing.
  std::vector<int> FreeColumns() const {
    std::vector<int> free;
    for (int i = 0; i < coordinates.size(); ++i) {
      if (std::find(fixed.begin(), fixed.end(), i) == fixed.end()) free.push_back(i);
    }
    return free;
  }
};

/// Motion amplitude a: record.motion_scale_rad if given, else the largest excursion of the measured angles of the record's
/// samples from its first, rad (kStillMotionScaleRad if they never move).
double MotionAmplitude(const FitRecord& record);

/// The fixed columns and the bounds of the options, in z, and the start clamped into
/// them; throws std::invalid_argument naming a parameter that is not fitted or a bound
/// that is empty or not positive where the coordinate is logarithmic.
void ApplyFixedAndBounds(const OutputErrorFitOptions& options, StartPoint* s);

/// The start of a record's fit: coordinates, scales, p0 (springs lifted, D as the options
/// say, the fitted extensions set), z0, the fixed columns and the bounds.
StartPoint MakeStartPoint(const FitRecord& record, const Parameters& start, const OutputErrorFitOptions& options);

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_FIT_COORDINATES_H_
