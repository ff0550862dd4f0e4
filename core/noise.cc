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

void Quantize(double step, std::vector<double>* samples) {
  if (!(step >= 0.0) || !std::isfinite(step)) {
    throw std::invalid_argument("quantization step must be finite and non-negative");
  }
  if (step == 0.0) return;
  for (double& v : *samples) v = step * std::round(v / step);
}

}  // namespace hosmid
