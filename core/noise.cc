#include "core/noise.h"

#include <cmath>
#include <stdexcept>

namespace hosmid {

void AddGaussianNoise(double sigma, std::mt19937_64* generator, std::vector<double>* samples) {
  if (!(sigma >= 0.0) || !std::isfinite(sigma)) {
    throw std::invalid_argument("noise sigma must be finite and non-negative");
  }
  if (sigma == 0.0) return;
  std::normal_distribution<double> normal(0.0, sigma);
  for (double& v : *samples) v += normal(*generator);
}

void AddRelativeWhiteNoise(double fraction, std::mt19937_64* generator, std::vector<double>* samples) {
  if (!(fraction >= 0.0) || !std::isfinite(fraction)) {
    throw std::invalid_argument("disturbance fraction must be finite and non-negative");
  }
  if (fraction == 0.0 || samples->empty()) return;
  double squares = 0.0;
  for (double v : *samples) squares += v * v;
  AddGaussianNoise(fraction * std::sqrt(squares / static_cast<double>(samples->size())), generator, samples);
}

void Quantize(double step, std::vector<double>* samples) {
  if (!(step >= 0.0) || !std::isfinite(step)) {
    throw std::invalid_argument("quantization step must be finite and non-negative");
  }
  if (step == 0.0) return;
  for (double& v : *samples) v = step * std::round(v / step);
}

void AddGlitches(std::size_t count, double size_rad, std::mt19937_64* generator,
                 std::vector<double>* samples) {
  if (count > samples->size() || !std::isfinite(size_rad)) {
    throw std::invalid_argument("glitches: count must not exceed the samples and the size must be finite");
  }
  if (count == 0 || samples->empty()) return;
  std::uniform_int_distribution<std::size_t> where(0, samples->size() - 1);
  std::vector<char> hit(samples->size(), 0);
  std::size_t added = 0;
  while (added < count) {
    const std::size_t k = where(*generator);
    if (hit[k]) continue;
    hit[k] = 1;
    (*samples)[k] += ((*generator)() & 1U) ? size_rad : -size_rad;
    ++added;
  }
}

}  // namespace hosmid
