#include "core/differentiator.h"

#include <cmath>
#include <stdexcept>
#include <variant>

#include <fmt/format.h>

#include "core/auto_differentiator.h"
#include "core/central_difference_differentiator.h"
#include "core/check.h"
#include "core/hosm_differentiator.h"
#include "core/rts_smoother_differentiator.h"
#include "core/savitzky_golay_differentiator.h"

namespace hosmid {

namespace {

// The invariant of every implementation's estimates (a broken one is a bug, not bad
// input): one estimate per sample, and a valid window inside the record.
bool EstimatesMatchSamples(const DerivativeEstimates& out, std::size_t samples) {
  return out.value.size() == samples && out.first.size() == samples &&
         out.second.size() == samples && out.valid_begin <= out.valid_end &&
         out.valid_end <= samples;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// The interface.

DerivativeEstimates Differentiator::Differentiate(std::span<const double> samples,
                                                  double sample_time_s) const {
  if (!(std::isfinite(sample_time_s) && sample_time_s > 0.0)) {
    throw std::invalid_argument(
        fmt::format("{}: sample time must be positive and finite, got {}", name(), sample_time_s));
  }
  if (samples.size() < MinimumSamples()) {
    throw std::invalid_argument(fmt::format("{}: needs at least {} samples, got {}", name(),
                                            MinimumSamples(), samples.size()));
  }
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (!std::isfinite(samples[k])) {
      throw std::invalid_argument(
          fmt::format("{}: sample {} is not finite ({})", name(), k, samples[k]));
    }
  }
  DerivativeEstimates out = DoDifferentiate(samples, sample_time_s);
  HOSMID_CHECK(EstimatesMatchSamples(out, samples.size()));
  return out;
}

// ---------------------------------------------------------------------------------------
// The factory table.

std::vector<std::string> KnownDifferentiatorNames() {
  std::vector<std::string> names;
  for (int k = 0; k < static_cast<int>(std::variant_size_v<DifferentiatorSetting>); ++k) {
    names.emplace_back(ToString(static_cast<DifferentiatorKind>(k)));
  }
  return names;
}

std::unique_ptr<Differentiator> MakeDifferentiator(const DifferentiatorSetting& setting) {
  std::string why;
  if (!IsValid(setting, &why)) throw std::invalid_argument(why);
  struct Make {
    std::unique_ptr<Differentiator> operator()(const LevantOptions& o) const {
      return std::make_unique<HosmDifferentiator>(o);
    }
    std::unique_ptr<Differentiator> operator()(const FilteringOptions& o) const {
      return std::make_unique<HosmDifferentiator>(o);
    }
    std::unique_ptr<Differentiator> operator()(const SavitzkyGolayOptions& o) const {
      return std::make_unique<SavitzkyGolayDifferentiator>(o);
    }
    std::unique_ptr<Differentiator> operator()(const CentralDifferenceOptions&) const {
      return std::make_unique<CentralDifferenceDifferentiator>();
    }
    std::unique_ptr<Differentiator> operator()(const RtsSmootherOptions& o) const {
      return std::make_unique<RtsSmootherDifferentiator>(o);
    }
    std::unique_ptr<Differentiator> operator()(const KalmanOptions& o) const {
      return std::make_unique<RtsSmootherDifferentiator>(o);
    }
    std::unique_ptr<Differentiator> operator()(const AutoOptions& o) const {
      return std::make_unique<AutoDifferentiator>(o);
    }
  };
  std::unique_ptr<Differentiator> made = std::visit(Make{}, setting);
  // Every registered name is its kind's: the table and the names are in sync.
  HOSMID_CHECK(made->name() == ToString(KindOf(setting)));
  return made;
}

std::unique_ptr<Differentiator> MakeDifferentiator(const DifferentiatorOptions& options) {
  return MakeDifferentiator(SettingOf(options));
}

}  // namespace hosmid
