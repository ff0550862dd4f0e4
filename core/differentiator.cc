#include "core/differentiator.h"

#include <cmath>
#include <stdexcept>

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
  return {"levant", "filtering", "savitzky-golay", "central-difference", "rts-smoother",
          "kalman", "auto"};
}

std::unique_ptr<Differentiator> MakeDifferentiator(const DifferentiatorOptions& options) {
  options.Validate();
  if (IsHosmDifferentiator(options.name) &&
      (options.order == kAutomaticOrder || options.order == kBestOrder)) {
    throw std::invalid_argument(
        "the automatic and the best order are chosen from a record (DifferentiateRecording / "
        "ResolveAutomaticOrder / ChooseHosmByReference, core/differentiate_recording.h); "
        "MakeDifferentiator needs a number");
  }
  if (options.mode == DifferentiationMode::kOffline) {
    throw std::invalid_argument(
        "mode offline chooses the differentiator from a record (DifferentiateRecording / "
        "ChooseOfflineDifferentiator, core/differentiate_recording.h); MakeDifferentiator needs "
        "causal or forward-backward");
  }
  std::unique_ptr<Differentiator> made;
  if (IsHosmDifferentiator(options.name)) {
    made = std::make_unique<HosmDifferentiator>(options);
  } else if (options.name == "savitzky-golay") {
    made = std::make_unique<SavitzkyGolayDifferentiator>(options);
  } else if (options.name == "central-difference") {
    made = std::make_unique<CentralDifferenceDifferentiator>();
  } else if (options.name == "rts-smoother" || options.name == "kalman") {
    made = std::make_unique<RtsSmootherDifferentiator>(options);
  } else if (options.name == "auto") {
    made = std::make_unique<AutoDifferentiator>(options);
  }
  // Validate() accepted only the names above: otherwise the table is out of sync with
  // KnownDifferentiatorNames.
  HOSMID_CHECK(made != nullptr);
  return made;
}

}  // namespace hosmid
