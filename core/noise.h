#ifndef HOSMID_CORE_NOISE_H_
#define HOSMID_CORE_NOISE_H_

// Measurement corruption of the angle channels: Gaussian noise and potentiometer
// quantization. Randomness only from explicitly seeded local generators.

#include <random>
#include <vector>

namespace hosmid {

/// Adds N(0, sigma²) to every sample, drawing from `generator` (a caller-owned,
/// explicitly seeded std::mt19937_64). sigma = 0 leaves data and generator untouched.
void AddGaussianNoise(double sigma, std::mt19937_64* generator, std::vector<double>* samples);

/// Rounds every sample to the nearest multiple of `step` (a no-op when step = 0).
void Quantize(double step, std::vector<double>* samples);

/// Adds `count` glitches (single-sample spikes of ±size_rad, sign and position drawn
/// from `generator`, distinct samples) to `samples`: an encoder's miscounts or an ADC's
/// errors, for testing the screening of core/outlier_screening.h. Throws
/// std::invalid_argument when count exceeds the samples or size is not finite.
void AddGlitches(std::size_t count, double size_rad, std::mt19937_64* generator,
                 std::vector<double>* samples);

/// An unmeasured torque disturbance (docs/output_error.md, "The noise model"): adds to
/// every sample of a torque channel white Gaussian noise of `fraction` × that channel's
/// RMS, a new value per sample (held over the sample as the torque is), drawing from
/// `generator`. fraction = 0 leaves data and generator untouched; throws
/// std::invalid_argument if it is negative or not finite.
void AddRelativeWhiteNoise(double fraction, std::mt19937_64* generator, std::vector<double>* samples);

}  // namespace hosmid

#endif  // HOSMID_CORE_NOISE_H_
