#ifndef HOSMID_SOLVERS_EXCITATION_DICTIONARY_H_
#define HOSMID_SOLVERS_EXCITATION_DICTIONARY_H_

// The small-angle design problem of solvers/excitation_design.h as a smooth function of the
// torque coefficients, with its gradient (docs/excitation_design.md, "The dictionary").
//
// Torques. Per channel c, a sum of shifted atoms a(s), s = t − t_0 − jΔ, j = 0, 1, …:
//   level:  a(s) = 1 on [0, Δ)                                   (slews, parking)
//   burst:  a(s) = sin²(π s / 2Δ) · sin(2π f s) or · cos(2π f s) on [0, 2Δ)  (nutation band)
// τ_c(t) = Σ_atoms Σ_j c_{atom, j} a(t − t_0 − jΔ). Only shifts whose support lies inside
// the record between the fades are used; the fades are a torque envelope,
// |τ_c(t_k)| ≤ τ_max w(t_k) (w the raised-cosine window of excitation_design.h).
//
// Linearity. At small angles the model is linear and time invariant, and so are its
// output sensitivities S_k = ∂y_k/∂p: the response to atom shift j is the response to
// shift 0 delayed by jΔ (Δ a whole number of design-grid samples). One sensitivity pass
// per atom (at a tiny amplitude, so that the nonlinear RK4 model of
// solvers/output_sensitivities.h is linear to 1e-10) gives every shift; the response to a
// coefficient vector is a sum of convolutions, done by FFT. x(t_0) is a nuisance: the
// columns ∂y/∂x(t_0) (the free response, independent of the torques) are projected out,
// which is the Schur complement of the bound's Fisher matrix.
//
// Objective (scale invariant, so no constraint is needed):
//   J(c) = log smax_v C_v(c) + log M(c),
// C_v the criterion for parameter vector v (minimax: smax_i √(F⁻¹)_ii / |p_i|;
// d-optimal: det(relative F⁻¹)^{1/14}), M(c) = smax over the angle samples |θ_k|/θ_max,
// |ψ_k|/θ_max (of the prior) and the torque samples |τ_k|/(τ_max w_k). smax is a p-norm
// (larger p: closer to max); F(sc) = s²F(c) makes J(sc) = J(c), and at the end c is scaled
// so that the exact max of the ratios is 1.

#include <complex>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "core/parameters.h"

namespace hosmid {

/// Raised-cosine window on [0, length]: 0 → 1 over [0, fade], 1, then 1 → 0 over the last
/// fade (s, length, fade in s).
double FadeWindow(double s, double length, double fade);

/// minimax: the worst relative CRLB std; d-optimal: log det of the relative covariance
/// (docs/excitation_design.md, "Criterion and limits").
enum class DesignCriterion { kMinimax, kDOptimal };

struct ExcitationDictionaryOptions {
  double spacing_s = 0.05;                // Δ, s (rounded to whole design-grid samples)
  std::vector<double> burst_frequencies_hz;  // f of the burst atoms (sin and cos each)
  double fade_s = 0.5;                    // raised-cosine envelope at each end, s
  double max_torque_nm = 0.01;
  double max_angle_rad = 0.02;
};

class ExcitationDictionary {
 public:
  /// Sensitivity passes for every atom and every vector of `vectors` (the first is the
  /// prior) on the design grid `grid` (uniform). The torque limit is checked on
  /// `torque_grid` (the record's own samples, same start and end; the bursts peak between
  /// coarse samples). Friction, offsets and biases of the vectors are left out (not
  /// linear); the lag is kept.
  ExcitationDictionary(const std::vector<Parameters>& vectors, const std::vector<double>& grid,
                       const std::vector<double>& torque_grid,
                       const ExcitationDictionaryOptions& options);
  ~ExcitationDictionary();
  ExcitationDictionary(const ExcitationDictionary&) = delete;
  ExcitationDictionary& operator=(const ExcitationDictionary&) = delete;

  int size() const { return coefficients_; }
  double spacing_s() const { return spacing_s_; }
  int shifts() const { return shifts_; }

  struct Smoothing {
    double criterion_power = 32.0;  // p-norm over parameters and vectors
    double limit_power = 128.0;     // p-norm over the limit ratios
  };
  struct Exact {
    double criterion = 0.0;    // max_v C_v(c) with the exact max (minimax) at c
    double peak_ratio = 0.0;   // exact max of the limit ratios at c
    bool regular = false;
    // The exact scale-invariant value: the criterion at the scale where the largest ratio is 1.
    double at_limits() const { return criterion * peak_ratio; }
  };
  /// J(c) and, if gradient != nullptr, ∂J/∂c; if exact != nullptr, the exact values at c.
  /// +inf if F is singular.
  double Objective(const Eigen::VectorXd& c, DesignCriterion criterion, const Smoothing& smoothing,
                   Eigen::VectorXd* gradient, Exact* exact = nullptr) const;
  Exact Evaluate(const Eigen::VectorXd& c, DesignCriterion criterion) const;

  /// The torques of c on any grid starting at the design grid's t_0 (the atoms are
  /// functions of time).
  void Torques(const Eigen::VectorXd& c, const std::vector<double>& t, std::vector<double>* tau1,
               std::vector<double>* tau2) const;

  /// A start: full-torque bang-bang levels switching every `slew_s` (from the centre of
  /// the angle box to a corner in slew_s / 2, then corner to corner) with the yaw
  /// channel a quarter slew behind, plus bursts of relative size `burst` with phases from
  /// `seed`.
  Eigen::VectorXd Start(double slew_s, double burst, unsigned seed) const;

 private:
  struct Atom {
    int channel;           // 0: τ1, 1: τ2
    int length;            // samples of support
    int first_shift;       // allowed shifts [first_shift, last_shift]
    int last_shift;
    int offset;            // index of (atom, first_shift) in c
    double frequency_hz;   // 0 for a level
    bool cosine;
    std::vector<double> samples;  // a(o dt), o = 0 … length − 1
  };
  double AtomValue(const Atom& atom, double s) const;
  // function(channel, coefficient index, a(s − jΔ)) for every atom shift nonzero at s = t − t_0.
  template <typename Function>
  void ForEachAtom(double s, const Function& function) const;
  struct Work;
  struct Forward;
  // J(c) (smoothing != nullptr) or its exact value (nullptr), ∂J/∂c, the exact values:
  // TrainSpectra, Responses and LimitRatios forward, ResponseAdjoints and
  // CoefficientGradient back.
  double Evaluate(const Eigen::VectorXd& c, DesignCriterion criterion, const Smoothing* smoothing,
                  Eigen::VectorXd* gradient, Exact* exact) const;
  // The spectra of the coefficient trains of c (per atom, its shifts' coefficients every
  // Δ) into work_->trains.
  void TrainSpectra(const Eigen::VectorXd& c) const;
  // Per vector, from the trains: the prior's angles, the relative sensitivities with the
  // x(t_0) columns projected out, F⁻¹ and C_v. False if some F is singular.
  bool Responses(DesignCriterion criterion, const Smoothing* smoothing, Forward* forward) const;
  // The limit ratios: the prior's angles / θ_max, then per channel τ_k / (τ_max w_k) on the
  // torque grid (0 where no torque is allowed).
  Eigen::VectorXd LimitRatios(const Eigen::VectorXd& c, const Eigen::VectorXd& angles) const;
  // ∂J/∂(responses) from the weights of the smoothed maxima, as spectra per atom
  // (correlated with each atom's responses) into work_->back.
  void ResponseAdjoints(DesignCriterion criterion, const Smoothing& smoothing, const Forward& forward,
                        const Eigen::VectorXd& vector_weights, const Eigen::VectorXd& limit_weights) const;
  // ∂J/∂c: the torque ratios' part Tᵀ ∂J/∂τ plus work_->back at each atom's shifts.
  void CoefficientGradient(const Eigen::VectorXd& limit_weights, Eigen::VectorXd* gradient) const;

  ExcitationDictionaryOptions options_;
  std::vector<double> grid_;
  double t0_ = 0.0;
  double dt_ = 0.0;
  int samples_ = 0;       // N
  int fft_length_ = 0;    // L ≥ 2N, 2^a 3^b 5^c
  int stride_ = 0;        // Δ / dt
  double spacing_s_ = 0.0;
  int shifts_ = 0;
  int coefficients_ = 0;
  std::vector<Atom> atoms_;
  // Torque samples on the torque grid per channel, τ = T c, and τ_max w(t) there.
  Eigen::SparseMatrix<double, Eigen::RowMajor> torque_matrix_[2];
  Eigen::VectorXd torque_envelope_;
  // Per vector v: |p_i| (relative scaling), the orthonormal x(t_0) columns (2N × 4), and per
  // atom the spectra of its 16 response sequences (θ, ψ, then ∂θ/∂p_i, ∂ψ/∂p_i).
  struct Vector {
    Eigen::Matrix<double, 7, 1> scale;
    Eigen::MatrixXd initial_state_basis;
    std::vector<std::vector<std::vector<std::complex<double>>>> spectra;  // [atom][sequence]
  };
  std::vector<Vector> vectors_;
  // The FFT plans and buffers, reused across evaluations (so one dictionary is not to be
  // evaluated from two threads at once).
  std::unique_ptr<Work> work_;
};

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_EXCITATION_DICTIONARY_H_
