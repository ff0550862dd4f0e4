#ifndef HOSMID_CORE_OUTLIER_SCREENING_H_
#define HOSMID_CORE_OUTLIER_SCREENING_H_

// Screening of isolated glitches (single-sample spikes: encoder miscounts, ADC errors)
// in the measured angles, before they are differentiated: a spike of amplitude A at
// sample k enters a HOSM differentiator's order-i estimate with weight ~ A/τ^i, so one
// 2e-4 rad spike at 3 kHz wrecks accelerations for hundreds of samples.
//
// Each sample is compared with its prediction from the six nearest other samples of the
// 7-sample window around it (the degree-5 Lagrange interpolant; in the interior the
// weights are 0.05, −0.3, 0.75 at distances 3, 2, 1 on both sides):
//
//   d_k = (y_k − ŷ_k) / g_k,   g_k = √(1 + Σ w²)  (the noise gain, 1.52 interior),
//
// so that white noise of 1σ = σ gives d_k of 1σ = σ too, while a smooth signal
// contributes τ⁶ f^(6) (negligible when it is well sampled). The noise scale is robust,
// σ̂ = 1.4826 · median |d|, floored at the quantization step's q/√12 when the record is
// quantized (q = the smallest nonzero step between consecutive samples), and a sample
// is a glitch when |d_k| > threshold · σ̂. Candidates are examined from the largest
// |d_k| down; a glitch is replaced by its prediction before its neighbours are examined
// again, so that a spike is not also blamed on the samples whose prediction it spoils.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "core/differentiated_dataset.h"
#include "core/differentiator.h"
#include "core/recording.h"

namespace hosmid {

struct OutlierScreeningOptions {
  // |d_k| / σ̂ above which a sample is a glitch (dimensionless, > 3). At 8, white
  // Gaussian noise flags a sample once in ~1e15.
  double threshold = 8.0;
  // Most glitches a channel may have, as a fraction of its samples: more than that is
  // not a glitch but a signal the screen does not understand, and nothing is screened
  // (the report says so).
  double max_fraction = 0.05;

  bool IsValid(std::string* why) const;
};

/// The glitches of one sampled signal.
struct SpikeScreen {
  std::vector<std::size_t> indices;  // glitch samples, increasing
  std::vector<double> cleaned;       // the signal with each glitch replaced by ŷ_k
  double noise_sigma = 0.0;          // σ̂ of d, in the signal's unit
  bool too_many = false;             // more than max_fraction: nothing was replaced
};

/// The quantization step q of a quantized record (encoder counts, ADC codes): the
/// smallest step between consecutive samples of which at least 90 % of the nonzero steps
/// are whole multiples (to 1e-3 of q), among the 8 smallest distinct steps that recur
/// (in ≥ 0.5 % of the nonzero steps, at least 3 times), steps within 1e-12 of the
/// signal's size counting as none — a few stray samples off the grid (bridged missed
/// samples, glitches replaced) are allowed; 0 for a record that is not quantized.
double QuantizationStep(std::span<const double> y);

/// The noise level of a measured angle: EstimateNoiseSigma (core/savitzky_golay.h), at
/// least the quantization's q/√12 — also where the angle moves too slowly for the 6th
/// differences to see it (an encoder at rest reads one count: σ̂ ≈ 0).
double AngleNoiseSigma(std::span<const double> y);

/// Screens y (≥ 7 samples; shorter signals are returned unchanged).
SpikeScreen ScreenSpikes(std::span<const double> y, const OutlierScreeningOptions& options = {});

/// The glitches of a recording's θ and ψ.
struct OutlierReport {
  std::vector<std::size_t> theta;    // glitch samples of θ
  std::vector<std::size_t> psi;      // of ψ
  std::vector<std::size_t> samples;  // samples with a glitch in either channel, increasing
  bool too_many = false;             // a channel had more than max_fraction (not screened)
  std::size_t count() const { return samples.size(); }
};

/// Screens θ and ψ of `recording` in place (glitches replaced by their predictions) and
/// returns where they were.
OutlierReport ScreenRecording(Recording* recording, const OutlierScreeningOptions& options = {});

/// Screens a copy of `recording`, differentiates the screened angles, and returns the
/// dataset with the ORIGINAL measured angles and the glitch samples marked excluded
/// (DifferentiatedDataset::excluded), so that the output-error fit leaves them out.
/// `report` (if given) receives where the glitches were.
DifferentiatedDataset DifferentiateScreened(const Recording& recording, const DifferentiatorOptions& options,
                                            OutlierReport* report = nullptr,
                                            const OutlierScreeningOptions& screening = {});

}  // namespace hosmid

#endif  // HOSMID_CORE_OUTLIER_SCREENING_H_
