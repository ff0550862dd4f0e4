#include "solvers/excitation_dictionary.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <fmt/format.h>
#include <unsupported/Eigen/FFT>

#include "core/check.h"
#include "core/dynamics.h"
#include "core/parallel.h"
#include "core/zoh_integrator.h"
#include "solvers/output_sensitivities.h"

namespace hosmid {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Torque is allowed where the raised-cosine envelope is at least this (the first and last
// ≈ 15 % of each fade carry no torque).
constexpr double kMinimumEnvelope = 0.05;
// Atom amplitude of the sensitivity passes, × max torque: small enough that the RK4 model
// is linear (relative nonlinearity ~ θ² ≈ 1e-10), large enough for no round-off.
constexpr double kPassAmplitude = 1e-3;
constexpr int kSequences = 16;  // θ, ψ, ∂θ/∂p_i, ∂ψ/∂p_i (i = 0 … 6)

using Spectrum = std::vector<std::complex<double>>;

// out[b] += x[b] · r[b] (conjugate: x[b] · r̄[b]) for b < bins, in real arithmetic:
// std::complex's operator* guards against NaN results (C99 Annex G) with a branch and a
// library call per product, which keeps these loops — most of a design's time — scalar.
// (The standard lets a complex<double> array be read as its interleaved real and imaginary
// parts.)
void AddProducts(std::complex<double>* out, const std::complex<double>* x, const std::complex<double>* r, int bins,
                 bool conjugate) {
  double* o = reinterpret_cast<double*>(out);
  const double* a = reinterpret_cast<const double*>(x);
  const double* c = reinterpret_cast<const double*>(r);
  const double sign = conjugate ? -1.0 : 1.0;
  for (int b = 0; b < bins; ++b) {
    const double ar = a[2 * b], ai = a[2 * b + 1], cr = c[2 * b], ci = sign * c[2 * b + 1];
    o[2 * b] += ar * cr - ai * ci;
    o[2 * b + 1] += ar * ci + ai * cr;
  }
}

// The shortest FFT length ≥ n whose only prime factors are 2, 3 and 5 and that is a
// multiple of 4: Eigen's KissFFT computes a real transform as a complex one of half the
// length, and an odd half has no radix-2 or radix-4 stage (the 10 s record's 2N = 60 002
// gave 60 750 = 2·3⁵·5³, whose forward and inverse ran 1.7–2.5× slower than 61 440's).
int FftLength(int n) {
  for (int length = std::max(4, n);; ++length) {
    int m = length;
    if (m % 4 != 0) continue;
    for (int f : {2, 3, 5}) {
      while (m % f == 0) m /= f;
    }
    if (m == 1) return length;
  }
}

// The nominal (linear) part of p: friction, offsets and biases off, the lag kept.
Parameters Linear(const Parameters& p) {
  Parameters q = p;
  q.theta_offset = q.psi_offset = std::nullopt;
  q.tau1_bias = q.tau2_bias = std::nullopt;
  q.coulomb1 = q.coulomb2 = std::nullopt;
  return q;
}

// p-norm of |x| / max |x| times max |x| (overflow-safe) and, if weights != nullptr,
// ∂ log(norm) / ∂ x_k.
double SmoothMax(const Eigen::Ref<const Eigen::VectorXd>& x, double power, Eigen::VectorXd* weights) {
  const double largest = x.cwiseAbs().maxCoeff();
  if (!(largest > 0.0)) {
    if (weights != nullptr) weights->setZero(x.size());
    return 0.0;
  }
  const Eigen::ArrayXd r = x.cwiseAbs().array() / largest;
  const Eigen::ArrayXd rp = r.pow(power);
  const double sum = rp.sum();
  if (weights != nullptr) {
    // ∂ log(largest · sum^{1/p}) / ∂x_k = sign(x_k) r_k^{p−1} / (largest · sum).
    *weights = (x.array().sign() * rp / (r.max(1e-300)) / (largest * sum)).matrix();
  }
  return largest * std::pow(sum, 1.0 / power);
}

// ∂ log C_v / ∂F (7 × 7) from F⁻¹ (`inverse`):
//   minimax: C_v = smax_i √v_i, ∂ log C_v/∂v_i = β_i / (2 v_i), ∂v_i/∂F = −F⁻¹e_i e_iᵀF⁻¹;
//   d-optimal: log C_v = −log det F / 14, ∂/∂F = −F⁻¹ / 14.
// With J's ∂J/∂(log C_v) = C_v · (smax weight of v) and F = SᵀS, ∂J/∂S = 2 S G (then back
// through the projection, symmetric, and the scaling).
Eigen::Matrix<double, 7, 7> CriterionGradient(DesignCriterion criterion, double criterion_power,
                                             const Eigen::Matrix<double, 7, 7>& inverse) {
  Eigen::Matrix<double, 7, 7> g;
  if (criterion == DesignCriterion::kMinimax) {
    const Eigen::Matrix<double, 7, 1> stds = inverse.diagonal().cwiseSqrt();
    Eigen::VectorXd beta;  // ∂ log smax / ∂ std_i
    SmoothMax(stds, criterion_power, &beta);
    g.setZero();
    for (int i = 0; i < 7; ++i) {
      // ∂ log C/∂ std_i · ∂ std_i/∂v_i = β_i / (2 std_i)
      const double coefficient = beta[i] / (2.0 * stds[i]);
      g.noalias() -= coefficient * inverse.col(i) * inverse.col(i).transpose();
    }
  } else {
    g = -inverse / 14.0;
  }
  return g;
}

}  // namespace

double FadeWindow(double s, double length, double fade) {
  auto rise = [fade](double x) {
    if (x <= 0.0) return 0.0;
    if (x >= fade) return 1.0;
    return 0.5 * (1.0 - std::cos(std::numbers::pi * x / fade));
  };
  return rise(s) * rise(length - s);
}

// Two lanes: the 16 sequences of Responses and ResponseAdjoints are split between two
// threads (sequence q to lane q mod 2), each lane with its own FFT (an Eigen::FFT builds
// its plans on first use: not to be shared between threads) and buffers. Each sequence is
// computed as on one thread, and the adjoints are summed over the sequences in their order,
// so the objective and its gradient are the one-thread ones bit for bit.
constexpr int kLanes = 2;

struct ExcitationDictionary::Work {
  Eigen::FFT<double> fft;
  std::vector<double> padded;
  std::vector<Spectrum> trains, back;

  Eigen::FFT<double> lane_fft[kLanes];
  std::vector<double> lane_padded[kLanes];
  Spectrum lane_sum[kLanes];
  std::vector<Spectrum> sequence_w;  // ResponseAdjoints: per sequence, its FFT
  Work() {
    fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
    for (Eigen::FFT<double>& f : lane_fft) f.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  }
};

ExcitationDictionary::~ExcitationDictionary() = default;

template <typename Function>
void ExcitationDictionary::ForEachAtom(double s, const Function& function) const {
  const int last = static_cast<int>(std::floor(s / spacing_s_ + 1e-9));
  for (const Atom& atom : atoms_) {
    const int span = atom.length / stride_;  // 1 (level) or 2 (burst) spacings
    for (int j = std::max(atom.first_shift, last - span + 1); j <= std::min(atom.last_shift, last); ++j) {
      const double value = AtomValue(atom, s - j * spacing_s_);
      if (value != 0.0) function(atom.channel, atom.offset + j - atom.first_shift, value);
    }
  }
}


ExcitationDictionary::ExcitationDictionary(const std::vector<Parameters>& vectors,
                                           const std::vector<double>& grid,
                                           const std::vector<double>& torque_grid,
                                           const ExcitationDictionaryOptions& options)
    : options_(options), grid_(grid), work_(std::make_unique<Work>()) {
  HOSMID_CHECK(!vectors.empty());
  if (grid.size() < 8) throw std::invalid_argument("excitation dictionary: grid too short");
  samples_ = static_cast<int>(grid.size());
  t0_ = grid.front();
  dt_ = (grid.back() - grid.front()) / (samples_ - 1);
  stride_ = std::max(1, static_cast<int>(std::lround(options.spacing_s / dt_)));
  spacing_s_ = stride_ * dt_;
  fft_length_ = FftLength(2 * samples_);
  const double length_s = grid.back() - grid.front();

  // Design-grid samples where torque is allowed: [first_on, last_on].
  int first_on = samples_, last_on = -1;
  for (int k = 0; k < samples_; ++k) {
    if (FadeWindow(grid[k] - t0_, length_s, options.fade_s) >= kMinimumEnvelope) {
      first_on = std::min(first_on, k);
      last_on = k;
    }
  }
  if (last_on < 0) throw std::invalid_argument("excitation dictionary: no time for torque");

  // Atoms per channel: a level, then a sin and a cos burst per frequency.
  for (int channel = 0; channel < 2; ++channel) {
    std::vector<std::pair<double, bool>> kinds{{0.0, false}};
    for (double f : options.burst_frequencies_hz) {
      kinds.emplace_back(f, false);
      kinds.emplace_back(f, true);
    }
    for (const auto& [frequency, cosine] : kinds) {
      Atom atom;
      atom.channel = channel;
      atom.frequency_hz = frequency;
      atom.cosine = cosine;
      atom.length = frequency > 0.0 ? 2 * stride_ : stride_;
      atom.first_shift = (first_on + stride_ - 1) / stride_;
      atom.last_shift = (last_on - atom.length + 1) / stride_;
      if (atom.last_shift < atom.first_shift) continue;  // too long for the record
      atom.offset = coefficients_;
      coefficients_ += atom.last_shift - atom.first_shift + 1;
      atom.samples.resize(atom.length);
      for (int o = 0; o < atom.length; ++o) atom.samples[o] = AtomValue(atom, o * dt_);
      atoms_.push_back(std::move(atom));
    }
  }
  if (atoms_.empty()) throw std::invalid_argument("excitation dictionary: record too short");
  shifts_ = atoms_.front().last_shift - atoms_.front().first_shift + 1;

  // The torque samples on the torque grid as a sparse map of the coefficients.
  HOSMID_CHECK(torque_grid.size() >= 2);
  torque_envelope_.resize(static_cast<Eigen::Index>(torque_grid.size()));
  std::vector<Eigen::Triplet<double>> entries[2];
  for (std::size_t k = 0; k < torque_grid.size(); ++k) {
    const double s = torque_grid[k] - t0_;
    torque_envelope_[static_cast<Eigen::Index>(k)] =
        options.max_torque_nm * FadeWindow(s, length_s, options.fade_s);
    ForEachAtom(s, [&](int channel, int index, double value) {
      entries[channel].emplace_back(static_cast<int>(k), index, value);
    });
  }
  for (int ch = 0; ch < 2; ++ch) {
    torque_matrix_[ch].resize(static_cast<Eigen::Index>(torque_grid.size()), coefficients_);
    torque_matrix_[ch].setFromTriplets(entries[ch].begin(), entries[ch].end());
  }

  // One sensitivity pass per atom and vector.
  Work& work = *work_;
  std::vector<double>& padded = work.padded;
  padded.assign(fft_length_, 0.0);
  for (const Parameters& prior : vectors) {
    const Parameters p = Linear(prior);
    Vector v;
    for (int i = 0; i < 7; ++i) v.scale[i] = std::abs(ToVector(p)[i]);
    SensitivityLayout layout;
    layout.inertia_difference_is_Jy = !p.D.has_value();
    const int substeps = AutomaticSubsteps(p, dt_);
    v.spectra.resize(atoms_.size());
    for (std::size_t a = 0; a < atoms_.size(); ++a) {
      const Atom& atom = atoms_[a];
      const double amplitude = kPassAmplitude * options.max_torque_nm;
      std::vector<Eigen::Vector2d> torque(samples_, Eigen::Vector2d::Zero());
      for (int o = 0; o < atom.length; ++o) torque[o][atom.channel] = amplitude * atom.samples[o];
      const OutputTrajectory y =
          ComputeOutputTrajectory(ToModel(p), State4d::Zero(), grid, torque, substeps, layout, true);
      if (!y.finite) throw std::invalid_argument("excitation dictionary: the model diverged");
      if (a == 0) {
        const Eigen::MatrixXd x0 = y.jacobian.rightCols(4);
        const Eigen::HouseholderQR<Eigen::MatrixXd> qr(x0);
        v.initial_state_basis = qr.householderQ() * Eigen::MatrixXd::Identity(2 * samples_, 4);
      }
      v.spectra[a].resize(kSequences);
      for (int q = 0; q < kSequences; ++q) {
        const int row = q % 2;  // θ rows even, ψ rows odd
        for (int k = 0; k < samples_; ++k) {
          const Eigen::Index r = 2 * k + row;
          padded[k] = (q < 2 ? y.outputs[r] : y.jacobian(r, (q - 2) / 2)) / amplitude;
        }
        v.spectra[a][q].resize(fft_length_ / 2 + 1);
        work.fft.fwd(v.spectra[a][q].data(), padded.data(), fft_length_);
      }
    }
    vectors_.push_back(std::move(v));
  }
}

double ExcitationDictionary::AtomValue(const Atom& atom, double s) const {
  const double tolerance = 1e-9 * spacing_s_;
  if (atom.frequency_hz == 0.0) return s >= -tolerance && s < spacing_s_ - tolerance ? 1.0 : 0.0;
  const double width = 2.0 * spacing_s_;
  if (s < 0.0 || s >= width) return 0.0;
  const double hann = std::pow(std::sin(std::numbers::pi * s / width), 2);
  const double phase = kTwoPi * atom.frequency_hz * s;
  return hann * (atom.cosine ? std::cos(phase) : std::sin(phase));
}

double ExcitationDictionary::Objective(const Eigen::VectorXd& c, DesignCriterion criterion,
                                       const Smoothing& smoothing, Eigen::VectorXd* gradient,
                                       Exact* exact) const {
  return Evaluate(c, criterion, &smoothing, gradient, exact);
}

ExcitationDictionary::Exact ExcitationDictionary::Evaluate(const Eigen::VectorXd& c,
                                                           DesignCriterion criterion) const {
  Exact exact;
  Evaluate(c, criterion, nullptr, nullptr, &exact);
  return exact;
}

// One evaluation's forward pass, which the gradient reuses.
struct ExcitationDictionary::Forward {
  std::vector<Eigen::MatrixXd> sensitivities;         // per vector: 2N × 7, projected, relative
  std::vector<Eigen::Matrix<double, 7, 7>> inverses;  // per vector: F⁻¹
  Eigen::VectorXd criteria;        // C_v (minimax: smoothed over the parameters)
  Eigen::VectorXd exact_criteria;  // C_v with the exact max
  Eigen::VectorXd angles;          // [θ_0, ψ_0, θ_1, …] of the prior (v = 0)
};

void ExcitationDictionary::TrainSpectra(const Eigen::VectorXd& c) const {
  const int length = fft_length_, bins = length / 2 + 1;
  Work& work = *work_;
  std::vector<Spectrum>& trains = work.trains;
  trains.resize(atoms_.size());
  for (Spectrum& x : trains) x.resize(bins);
  ParallelFor(kLanes, [&](std::size_t lane) {
    std::vector<double>& padded = work.lane_padded[lane];
    padded.resize(length);
    for (std::size_t a = lane; a < atoms_.size(); a += kLanes) {
      const Atom& atom = atoms_[a];
      std::fill(padded.begin(), padded.end(), 0.0);
      for (int j = atom.first_shift; j <= atom.last_shift; ++j) {
        const double x = c[atom.offset + j - atom.first_shift];
        padded[j * stride_] = x;
      }
      work.lane_fft[lane].fwd(trains[a].data(), padded.data(), length);
    }
  });
}

bool ExcitationDictionary::Responses(DesignCriterion criterion, const Smoothing* smoothing,
                                     Forward* forward) const {
  const int n = samples_, length = fft_length_, bins = length / 2 + 1;
  Work& work = *work_;
  const std::vector<Spectrum>& trains = work.trains;
  const int vector_count = static_cast<int>(vectors_.size());
  forward->sensitivities.resize(vector_count);
  forward->inverses.resize(vector_count);
  forward->criteria.resize(vector_count);
  forward->exact_criteria.resize(vector_count);
  for (int v = 0; v < vector_count; ++v) {
    const Vector& vec = vectors_[v];
    Eigen::MatrixXd s(2 * n, 7);
    // The angle limit is the prior's (v = 0): the other vectors enter the criterion only.
    if (v == 0) forward->angles.resize(2 * n);
    const int first = v == 0 ? 0 : 2;
    ParallelFor(kLanes, [&](std::size_t lane) {
      Spectrum& lane_sum = work.lane_sum[lane];
      std::vector<double>& lane_padded = work.lane_padded[lane];
      lane_sum.resize(bins);
      lane_padded.resize(length);
      for (int q = first + static_cast<int>(lane); q < kSequences; q += kLanes) {
        std::fill(lane_sum.begin(), lane_sum.end(), std::complex<double>(0.0));
        for (std::size_t a = 0; a < atoms_.size(); ++a) {
          AddProducts(lane_sum.data(), trains[a].data(), vec.spectra[a][q].data(), bins, false);
        }
        work.lane_fft[lane].inv(lane_padded.data(), lane_sum.data(), length);
        const int row = q % 2;
        if (q < 2) {
          for (int k = 0; k < n; ++k) forward->angles[2 * k + row] = lane_padded[k];
        } else {
          const int i = (q - 2) / 2;
          for (int k = 0; k < n; ++k) s(2 * k + row, i) = lane_padded[k] * vec.scale[i];
        }
      }
    });
    s -= vec.initial_state_basis * (vec.initial_state_basis.transpose() * s);
    const Eigen::Matrix<double, 7, 7> fisher = s.transpose() * s;
    const Eigen::LLT<Eigen::Matrix<double, 7, 7>> llt(fisher);
    if (llt.info() != Eigen::Success) return false;
    Eigen::Matrix<double, 7, 7>& inverse = forward->inverses[v];
    inverse = llt.solve(Eigen::Matrix<double, 7, 7>::Identity());
    const Eigen::Matrix<double, 7, 1> variances = inverse.diagonal();
    if (!(variances.minCoeff() > 0.0) || !variances.allFinite()) return false;
    if (criterion == DesignCriterion::kMinimax) {
      forward->exact_criteria[v] = std::sqrt(variances.maxCoeff());
      forward->criteria[v] = smoothing != nullptr
                                 ? SmoothMax(variances.cwiseSqrt(), smoothing->criterion_power, nullptr)
                                 : forward->exact_criteria[v];
    } else {
      const double log_det_covariance = -2.0 * llt.matrixLLT().diagonal().array().log().sum();
      forward->exact_criteria[v] = forward->criteria[v] = std::exp(log_det_covariance / 14.0);
    }
    forward->sensitivities[v] = std::move(s);
  }
  return true;
}

Eigen::VectorXd ExcitationDictionary::LimitRatios(const Eigen::VectorXd& c,
                                                  const Eigen::VectorXd& angles) const {
  const int n = samples_;
  const Eigen::VectorXd tau[2] = {torque_matrix_[0] * c, torque_matrix_[1] * c};
  const Eigen::Index m = torque_envelope_.size();
  Eigen::VectorXd ratios(2 * n + 2 * m);
  ratios.head(2 * n) = angles / options_.max_angle_rad;
  for (int ch = 0; ch < 2; ++ch) {
    for (Eigen::Index k = 0; k < m; ++k) {
      const double e = torque_envelope_[k];
      HOSMID_CHECK(e > 0.0 || tau[ch][k] == 0.0);
      ratios[2 * n + ch * m + k] = e > 0.0 ? tau[ch][k] / e : 0.0;
    }
  }
  return ratios;
}

double ExcitationDictionary::Evaluate(const Eigen::VectorXd& c, DesignCriterion criterion,
                                      const Smoothing* smoothing, Eigen::VectorXd* gradient,
                                      Exact* exact) const {
  HOSMID_CHECK(c.size() == coefficients_);

  // The spectra of the coefficient trains, the responses per vector (the 16 sequences,
  // then the projected relative sensitivities and F⁻¹), the limit ratios.
  TrainSpectra(c);
  Forward forward;
  if (!Responses(criterion, smoothing, &forward)) {
    if (exact != nullptr) *exact = Exact{kInfinity, 0.0, false};
    return kInfinity;
  }
  const Eigen::VectorXd ratios = LimitRatios(c, forward.angles);
  if (exact != nullptr) {
    exact->criterion = forward.exact_criteria.maxCoeff();
    exact->peak_ratio = ratios.cwiseAbs().maxCoeff();
    exact->regular = true;
  }
  if (smoothing == nullptr) {
    return std::log(forward.exact_criteria.maxCoeff()) + std::log(ratios.cwiseAbs().maxCoeff());
  }

  Eigen::VectorXd vector_weights, limit_weights;
  const double criterion_value = SmoothMax(forward.criteria, smoothing->criterion_power, &vector_weights);
  const double limit_value = SmoothMax(ratios, smoothing->limit_power, gradient ? &limit_weights : nullptr);
  if (!(limit_value > 0.0)) return kInfinity;
  const double objective = std::log(criterion_value) + std::log(limit_value);
  if (gradient == nullptr) return objective;
  ResponseAdjoints(criterion, *smoothing, forward, vector_weights, limit_weights);
  CoefficientGradient(limit_weights, gradient);
  return objective;
}

void ExcitationDictionary::ResponseAdjoints(DesignCriterion criterion, const Smoothing& smoothing,
                                            const Forward& forward, const Eigen::VectorXd& vector_weights,
                                            const Eigen::VectorXd& limit_weights) const {
  const int n = samples_, length = fft_length_, bins = length / 2 + 1;
  Work& work = *work_;
  std::vector<Spectrum>& back = work.back;
  back.resize(atoms_.size());
  for (Spectrum& x : back) x.assign(bins, std::complex<double>(0.0));
  const int vector_count = static_cast<int>(vectors_.size());
  for (int v = 0; v < vector_count; ++v) {
    const Vector& vec = vectors_[v];
    const double dlogc = forward.criteria[v] * vector_weights[v];
    Eigen::Matrix<double, 7, 7> g = CriterionGradient(criterion, smoothing.criterion_power, forward.inverses[v]);
    g *= dlogc;
    Eigen::MatrixXd ds = 2.0 * forward.sensitivities[v] * g;
    ds -= vec.initial_state_basis * (vec.initial_state_basis.transpose() * ds);
    const int first = v == 0 ? 0 : 2;
    // Each sequence's FFT (lanes), then each atom's sum over the sequences in their order.
    work.sequence_w.resize(kSequences);
    ParallelFor(kLanes, [&](std::size_t lane) {
      std::vector<double>& lane_padded = work.lane_padded[lane];
      lane_padded.resize(length);
      for (int q = first + static_cast<int>(lane); q < kSequences; q += kLanes) {
        const int row = q % 2;
        std::fill(lane_padded.begin(), lane_padded.end(), 0.0);
        if (q < 2) {
          for (int k = 0; k < n; ++k) {
            lane_padded[k] = limit_weights[2 * k + row] / options_.max_angle_rad;
          }
        } else {
          const int i = (q - 2) / 2;
          for (int k = 0; k < n; ++k) lane_padded[k] = ds(2 * k + row, i) * vec.scale[i];
        }
        work.sequence_w[q].resize(bins);
        work.lane_fft[lane].fwd(work.sequence_w[q].data(), lane_padded.data(), length);
      }
    });
    ParallelFor(kLanes, [&](std::size_t lane) {
      for (std::size_t a = lane; a < atoms_.size(); a += kLanes) {
        Spectrum& out = back[a];
        for (int q = first; q < kSequences; ++q) {
          AddProducts(out.data(), work.sequence_w[q].data(), vec.spectra[a][q].data(), bins, true);
        }
      }
    });
  }
}

void ExcitationDictionary::CoefficientGradient(const Eigen::VectorXd& limit_weights,
                                               Eigen::VectorXd* gradient) const {
  const int n = samples_, length = fft_length_;
  const Eigen::Index m = torque_envelope_.size();
  Work& work = *work_;
  // The torque ratios: ∂J/∂c += Tᵀ (∂J/∂τ).
  for (int ch = 0; ch < 2; ++ch) {
    Eigen::VectorXd dtau = limit_weights.segment(2 * n + ch * m, m);
    for (Eigen::Index k = 0; k < m; ++k) {
      dtau[k] = torque_envelope_[k] > 0.0 ? dtau[k] / torque_envelope_[k] : 0.0;
    }
    if (ch == 0) {
      *gradient = torque_matrix_[0].transpose() * dtau;
    } else {
      *gradient += torque_matrix_[1].transpose() * dtau;
    }
  }
  // The responses: each atom's adjoint spectrum back to its shifts' coefficients (each
  // atom its own coefficients: the lanes write disjoint entries).
  ParallelFor(kLanes, [&](std::size_t lane) {
    std::vector<double>& padded = work.lane_padded[lane];
    padded.resize(length);
    for (std::size_t a = lane; a < atoms_.size(); a += kLanes) {
      const Atom& atom = atoms_[a];
      work.lane_fft[lane].inv(padded.data(), work.back[a].data(), length);
      for (int j = atom.first_shift; j <= atom.last_shift; ++j) {
        (*gradient)[atom.offset + j - atom.first_shift] += padded[j * stride_];
      }
    }
  });
}

void ExcitationDictionary::Torques(const Eigen::VectorXd& c, const std::vector<double>& t,
                                   std::vector<double>* tau1, std::vector<double>* tau2) const {
  HOSMID_CHECK(c.size() == coefficients_);
  tau1->assign(t.size(), 0.0);
  tau2->assign(t.size(), 0.0);
  for (std::size_t k = 0; k < t.size(); ++k) {
    ForEachAtom(t[k] - t0_, [&](int channel, int index, double value) {
      (channel == 0 ? *tau1 : *tau2)[k] += c[index] * value;
    });
  }
}

Eigen::VectorXd ExcitationDictionary::Start(double slew_s, double burst, unsigned seed) const {
  Eigen::VectorXd c = Eigen::VectorXd::Zero(coefficients_);
  std::mt19937 generator(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (const Atom& atom : atoms_) {
    for (int j = atom.first_shift; j <= atom.last_shift; ++j) {
      double& x = c[atom.offset + j - atom.first_shift];
      if (atom.frequency_hz == 0.0) {
        // +1 while cos(π t / T) > 0: centre to corner in T/2, then corner to corner every T.
        const double middle = (j + 0.5) * spacing_s_ - (atom.channel == 1 ? 0.25 * slew_s : 0.0);
        x = (std::cos(std::numbers::pi * middle / slew_s) >= 0.0 ? 1.0 : -1.0) *
            options_.max_torque_nm;
      } else {
        x = burst * options_.max_torque_nm * uniform(generator);
      }
    }
  }
  return c;
}

}  // namespace hosmid
