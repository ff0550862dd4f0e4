#include "core/lipschitz_selection.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include "core/savitzky_golay.h"

namespace hosmid {

namespace {

// AutomaticLipschitz's floor, relative to peak |f| / τ^(n+1): a constant record still
// gets a positive L. Also the floor of the noise estimate relative to peak |f|.
constexpr double kRelativeFloor = 1e-12;
// AutomaticLipschitzProfile: H = 4 × the mean spacing of the |f^(n+1)| sign changes,
constexpr double kEnvelopeWindowFactor = 4.0;
// at least 4 (n + 1) samples;
constexpr std::size_t kEnvelopeMinimumWindowPerOrder = 4;
// T = 4 H, the fall limit;
constexpr double kFallWindowFactor = 4.0;
// never below 1e-10 × the profile's maximum.
constexpr double kProfileFloor = 1e-10;
// LipschitzProfileUse::kAuto considers the profile only when it varies by more than this.
constexpr double kProfileMinimumRatio = 10.0;
// Segments of the record refined separately for a time-varying L (RefineProfile).
constexpr std::size_t kProfileSegments = 16;
// Refinement candidates: scale · 3^j, j = 6, 5, …, −16,
constexpr double kRefinementBase = 3.0;
constexpr int kRefinementHighestExponent = 6;
constexpr int kRefinementLowestExponent = -16;
// stopped this many candidates past the best.
constexpr int kRefinementPatience = 3;
// The fixed scales of f', f'' for the relative disagreements: a Savitzky–Golay fit of
// order 4 over 2 × 10 (n + 1) + 1 samples (at least 3 each side, at most a quarter of the
// record).
constexpr int kScaleFitPolynomialOrder = 4;
constexpr int kScaleFitHalfWidthPerOrder = 10;
constexpr int kScaleFitMinimumHalfWidth = 3;
// A profile candidate tracks f in a segment when the median |z0 − f| of each pass is at
// most 0.1 τ RMS f' (a tenth of a sample's change of f) plus 3σ̂ of the noise.
constexpr double kTrackingSampleFraction = 0.1;
constexpr double kTrackingNoiseSigmas = 3.0;

// Sliding maximum of |v| over ±h samples, by a monotone deque of indices (O(n)).
std::vector<double> SlidingMaximum(const std::vector<double>& magnitude, std::size_t h) {
  const std::size_t n = magnitude.size();
  std::vector<double> envelope(n);
  std::vector<std::size_t> queue(n);
  std::size_t head = 0, tail = 0, next = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t reach = std::min(n - 1, k + h);
    for (; next <= reach; ++next) {
      while (tail > head && magnitude[queue[tail - 1]] <= magnitude[next]) --tail;
      queue[tail++] = next;
    }
    while (queue[head] + h < k) ++head;
    envelope[k] = magnitude[queue[head]];
  }
  return envelope;
}

// Forward/backward disagreement over the middle half of the record (the refinement's
// truth-free proxy of the error), or +inf when a pass has not converged within a
// quarter of the record.
struct Agreement {
  double cost = std::numeric_limits<double>::infinity();
  bool converged = false;
};

// The candidates of one segment of RefineProfile: the best factor so far.
struct SegmentBest {
  double cost = std::numeric_limits<double>::infinity();
  double factor = 1.0;
  int since_best = 0;  // candidates since the best
};
using SegmentBests = std::array<SegmentBest, kProfileSegments>;

// The refinements of ChooseLipschitz on one record; the scratch passes are reused across
// the candidates (fresh ones would be allocated and zeroed, and page-faulted, for every
// candidate).
class LipschitzRefinement {
 public:
  LipschitzRefinement(const HosmOptions& options, int order, HosmPassFunction pass,
                      std::span<const double> f, std::span<const double> reversed, double tau)
      : options_(options), order_(order), pass_(pass), f_(f), reversed_(reversed), tau_(tau) {}

  // The fixed RMS scales of f', f'' over the middle half; false when either vanishes
  // (then nothing can be refined).
  bool FitScales() {
    const std::size_t n = f_.size();
    const std::size_t begin = n / 4;
    const std::size_t end = n - n / 4;
    const int half = std::max(kScaleFitMinimumHalfWidth,
                              std::min(kScaleFitHalfWidthPerOrder * (order_ + 1),
                                       static_cast<int>((n - 1) / 4)));
    smooth_ = SavitzkyGolayDifferentiate(f_, tau_, half, kScaleFitPolynomialOrder);
    s1_ = 0;
    s2_ = 0;
    for (std::size_t k = begin; k < end; ++k) {
      s1_ += smooth_.first[k] * smooth_.first[k];
      s2_ += smooth_.second[k] * smooth_.second[k];
    }
    return s1_ > 0.0 && s2_ > 0.0;
  }

  // Refinement of the scale of c (a constant L0 or the profile): among scale · 3^j,
  // j = 6, 5, …, −16, stopped three steps past the best or at the first candidate too
  // slow to converge after a converged one, the one whose forward and time-reversed
  // passes agree best. Returns the cost of the chosen scale (+inf: none converged, the
  // scale is left unchanged).
  double RefineScale(LipschitzChoice* c) {
    const double initial = c->scale;
    double best_cost = std::numeric_limits<double>::infinity();
    int worse_in_a_row = 0;
    for (int j = kRefinementHighestExponent;
         j >= kRefinementLowestExponent && worse_in_a_row < kRefinementPatience; --j) {
      const double scale = initial * std::pow(kRefinementBase, j);
      const Agreement a = Disagreement(*c, scale);
      if (!a.converged) {
        // Too slow to converge within a quarter of the record: smaller L only get slower.
        if (std::isfinite(best_cost)) break;
        continue;
      }
      if (a.cost < best_cost) {
        best_cost = a.cost;
        c->scale = scale;
        worse_in_a_row = 0;
      } else {
        ++worse_in_a_row;
      }
    }
    return best_cost;
  }

  // Refinement of the profile, segment by segment: the factor 3^j on the profile is
  // chosen as in RefineScale, but by the disagreement over each of kProfileSegments equal
  // parts of the record, since how far below sup|f^(n+1)| an L still converges depends
  // on the content (a fast ringing tolerates a smaller fraction of its bound than a
  // slow multisine). The factors are applied per segment and the fall limit re-applied
  // (LimitLipschitzFall, the profile's T), then c holds the profile with scale 1.
  // Returns the sum of the segments' best disagreements, +inf when no candidate tracked
  // f in any segment (then the profile is not used).
  double RefineProfile(LipschitzChoice* c) {
    const std::array<double, kProfileSegments> tolerance = SegmentTolerances();
    SegmentBests bests;
    for (int j = kRefinementHighestExponent; j >= kRefinementLowestExponent; --j) {
      const double factor = std::pow(kRefinementBase, j);
      pass_(options_, LipschitzSchedule{factor, c->profile}, f_, tau_, &forward_);
      pass_(options_, LipschitzSchedule{factor, c->profile_reversed}, reversed_, tau_, &backward_);
      if (ScoreSegments(factor, tolerance, &bests)) break;
    }
    return ApplySegmentFactors(&bests, c);
  }

 private:
  // The disagreement of the passes under scale (with c's profile, if any).
  Agreement Disagreement(const LipschitzChoice& c, double scale) {
    const std::size_t n = f_.size();
    const std::size_t begin = n / 4;
    const std::size_t end = n - n / 4;
    const LipschitzSchedule forward_schedule{scale, c.profile};
    const LipschitzSchedule backward_schedule{scale, c.profile_reversed};
    pass_(options_, forward_schedule, f_, tau_, &forward_);
    pass_(options_, backward_schedule, reversed_, tau_, &backward_);
    Agreement a;
    if (PassConvergenceIndex(forward_, forward_schedule, order_) > begin ||
        PassConvergenceIndex(backward_, backward_schedule, order_) > n - end) {
      return a;
    }
    a.converged = true;
    double d1 = 0, d2 = 0;
    for (std::size_t k = begin; k < end; ++k) {
      const std::size_t r = n - 1 - k;
      d1 += std::pow(forward_.first[k] + backward_.first[r], 2);
      d2 += std::pow(forward_.second[k] - backward_.second[r], 2);
    }
    a.cost = std::sqrt(d1 / s1_) + std::sqrt(d2 / s2_);
    if (!std::isfinite(a.cost)) a.cost = std::numeric_limits<double>::infinity();
    return a;
  }

  // [begin, end) of segment g.
  std::pair<std::size_t, std::size_t> Segment(std::size_t g) const {
    const std::size_t n = f_.size();
    return {g * n / kProfileSegments, (g + 1) * n / kProfileSegments};
  }

  // The tracking tolerance of each segment: kTrackingSampleFraction τ RMS f' over the
  // segment (from the fixed Savitzky–Golay fit) plus kTrackingNoiseSigmas σ̂. Too small
  // an L freezes the estimates, and two frozen passes agree.
  std::array<double, kProfileSegments> SegmentTolerances() const {
    std::array<double, kProfileSegments> tolerance;
    double peak = 0.0;
    for (double v : f_) peak = std::max(peak, std::abs(v));
    const double sigma = std::max(EstimateNoiseSigma(f_), kRelativeFloor * peak);
    for (std::size_t g = 0; g < kProfileSegments; ++g) {
      const auto [begin, end] = Segment(g);
      double sum = 0.0;
      for (std::size_t k = begin; k < end; ++k) sum += smooth_.first[k] * smooth_.first[k];
      const double rms_first = std::sqrt(sum / static_cast<double>(end - begin));
      tolerance[g] = kTrackingSampleFraction * tau_ * rms_first + kTrackingNoiseSigmas * sigma;
    }
    return tolerance;
  }

  // Median |error| over [begin, end).
  double MedianMagnitude(const std::vector<double>& error, std::size_t begin, std::size_t end) {
    magnitudes_.resize(end - begin);
    for (std::size_t k = begin; k < end; ++k) magnitudes_[k - begin] = std::abs(error[k]);
    auto middle = magnitudes_.begin() + static_cast<std::ptrdiff_t>(magnitudes_.size() / 2);
    std::nth_element(magnitudes_.begin(), middle, magnitudes_.end());
    return *middle;
  }

  // Scores the current forward_/backward_ passes (the candidate `factor`) in every
  // segment where both track f. Returns true when every segment has a best and is
  // kRefinementPatience candidates past it (the search can stop).
  bool ScoreSegments(double factor, const std::array<double, kProfileSegments>& tolerance,
                     SegmentBests* bests) {
    const std::size_t n = f_.size();
    // Mean squares of f', f'' per sample over the middle half, as in Disagreement.
    const double m1 = s1_ / static_cast<double>(n - 2 * (n / 4));
    const double m2 = s2_ / static_cast<double>(n - 2 * (n / 4));
    bool all_past_best = true;
    for (std::size_t g = 0; g < kProfileSegments; ++g) {
      const auto [begin, end] = Segment(g);
      double d1 = 0, d2 = 0;
      for (std::size_t k = begin; k < end; ++k) {
        const std::size_t r = n - 1 - k;
        d1 += std::pow(forward_.first[k] + backward_.first[r], 2);
        d2 += std::pow(forward_.second[k] - backward_.second[r], 2);
      }
      const double length = static_cast<double>(end - begin);
      const double cost = std::sqrt(d1 / length / m1) + std::sqrt(d2 / length / m2);
      const bool tracking = MedianMagnitude(forward_.error, begin, end) <= tolerance[g] &&
                            MedianMagnitude(backward_.error, n - end, n - begin) <= tolerance[g];
      SegmentBest& best = (*bests)[g];
      if (tracking && std::isfinite(cost) && cost < best.cost) {
        best.cost = cost;
        best.factor = factor;
        best.since_best = 0;
      } else {
        ++best.since_best;
      }
      if (!std::isfinite(best.cost) || best.since_best < kRefinementPatience) all_past_best = false;
    }
    return all_past_best;
  }

  // Applies the segments' factors to c's profile (see RefineProfile); returns the sum of
  // the segments' best costs, +inf (c untouched) when no segment has one.
  double ApplySegmentFactors(SegmentBests* bests, LipschitzChoice* c) const {
    SegmentBests& b = *bests;
    constexpr std::size_t last = kProfileSegments - 1;
    // Segments where no candidate tracked: the largest factor of the others.
    double fallback = 0.0;
    for (const SegmentBest& s : b) {
      if (std::isfinite(s.cost)) fallback = std::max(fallback, s.factor);
    }
    if (fallback == 0.0) return std::numeric_limits<double>::infinity();
    // The end segments hold a pass's convergence transient (forward at the start,
    // backward at the end), which dominates their disagreement: they take the larger of
    // their own factor and their neighbour's.
    if (std::isfinite(b[0].cost) && std::isfinite(b[1].cost)) {
      b[0].factor = std::max(b[0].factor, b[1].factor);
    }
    if (std::isfinite(b[last].cost) && std::isfinite(b[last - 1].cost)) {
      b[last].factor = std::max(b[last].factor, b[last - 1].factor);
    }
    for (std::size_t g = 0; g < kProfileSegments; ++g) {
      if (!std::isfinite(b[g].cost)) b[g].factor = fallback;
      const auto [begin, end] = Segment(g);
      for (std::size_t k = begin; k < end; ++k) c->profile[k] *= b[g].factor;
    }
    LimitLipschitzFall(c->fall_samples, &c->profile);
    c->profile_reversed.assign(c->profile.rbegin(), c->profile.rend());
    c->scale = 1.0;
    double total = 0.0;
    for (const SegmentBest& s : b) {
      if (std::isfinite(s.cost)) total += s.cost;
    }
    return total;
  }

  const HosmOptions& options_;
  int order_;  // n
  HosmPassFunction pass_;
  std::span<const double> f_, reversed_;
  double tau_;
  SavitzkyGolayResult smooth_;  // the fixed fit of FitScales
  double s1_ = 0.0, s2_ = 0.0;  // Σ f'², Σ f''² of the fit over the middle half
  HosmPass forward_, backward_;  // scratch passes
  std::vector<double> magnitudes_;  // scratch of MedianMagnitude
};

}  // namespace

double AutomaticLipschitz(std::span<const double> samples, double sample_time_s, int order,
                          double safety_factor) {
  const DerivativeBound bound = EstimateDerivativeBound(samples, sample_time_s, order + 1);
  double peak = 0.0;
  for (double v : samples) peak = std::max(peak, std::abs(v));
  const double floor = kRelativeFloor * peak * std::pow(sample_time_s, -(order + 1.0));
  return std::max({safety_factor * bound.bound, floor, std::numeric_limits<double>::min()});
}

LipschitzProfile AutomaticLipschitzProfile(std::span<const double> samples,
                                           double sample_time_s, int order,
                                           double safety_factor) {
  const int m = order + 1;
  const std::size_t n = samples.size();
  // 1. |f^(n+1)|_k at the constant bound's window (throws on too short a record).
  const DerivativeBound bound = EstimateDerivativeBound(samples, sample_time_s, m);
  const int half = bound.half_width;
  const std::vector<double> c = SavitzkyGolayCoefficients(half, m + 2, m);
  const double scale = std::pow(sample_time_s, -m);
  const std::size_t first = static_cast<std::size_t>(half);
  const std::size_t last = n - 1 - first;  // EstimateDerivativeBound ensures last > first
  std::vector<double> estimate(n);
  for (std::size_t k = first; k <= last; ++k) {
    double s = 0.0;
    for (std::size_t j = 0; j < c.size(); ++j) s += c[j] * samples[k - first + j];
    estimate[k] = s * scale;
  }
  for (std::size_t k = 0; k < first; ++k) estimate[k] = estimate[first];
  for (std::size_t k = last + 1; k < n; ++k) estimate[k] = estimate[last];
  // 2. Envelope over ±H samples, H from the mean spacing of the sign changes.
  std::size_t changes = 0;
  for (std::size_t k = first + 1; k <= last; ++k) {
    if ((estimate[k] > 0.0) != (estimate[k - 1] > 0.0)) ++changes;
  }
  const double spacing =
      static_cast<double>(last - first) / static_cast<double>(std::max<std::size_t>(changes, 1));
  const std::size_t h =
      std::min(n, std::max(kEnvelopeMinimumWindowPerOrder * static_cast<std::size_t>(m),
                           static_cast<std::size_t>(std::lround(kEnvelopeWindowFactor * spacing))));
  std::vector<double> magnitude(n);
  for (std::size_t k = 0; k < n; ++k) magnitude[k] = std::abs(estimate[k]);
  // 3. Fall limit: L_k = max_j E_j exp(−|k − j| / T).
  LipschitzProfile profile;
  profile.fall_samples = kFallWindowFactor * static_cast<double>(h);
  profile.lipschitz = SlidingMaximum(magnitude, h);
  LimitLipschitzFall(profile.fall_samples, &profile.lipschitz);
  // 4. Safety factor and floor.
  const double highest = *std::max_element(profile.lipschitz.begin(), profile.lipschitz.end());
  const double floor = std::max(kProfileFloor * safety_factor * highest,
                                std::numeric_limits<double>::min());
  for (double& v : profile.lipschitz) v = std::max(safety_factor * v, floor);
  return profile;
}

void LimitLipschitzFall(double fall_samples, std::vector<double>* lipschitz) {
  std::vector<double>& l = *lipschitz;
  if (l.empty()) return;
  // One sweep each way: l_k = max_j l_j exp(−|k − j| / T).
  const double decay = std::exp(-1.0 / fall_samples);
  for (std::size_t k = 1; k < l.size(); ++k) l[k] = std::max(l[k], l[k - 1] * decay);
  for (std::size_t k = l.size() - 1; k-- > 0;) l[k] = std::max(l[k], l[k + 1] * decay);
}

LipschitzChoice ChooseLipschitz(const HosmOptions& options, int order, HosmPassFunction pass,
                                std::span<const double> f, std::span<const double> reversed,
                                double tau) {
  LipschitzChoice constant;
  constant.scale = AutomaticLipschitz(f, tau, order, options.lipschitz_safety_factor);
  LipschitzChoice varying;
  if (options.lipschitz_profile != LipschitzProfileUse::kOff) {
    LipschitzProfile automatic =
        AutomaticLipschitzProfile(f, tau, order, options.lipschitz_safety_factor);
    varying.profile = std::move(automatic.lipschitz);
    varying.fall_samples = automatic.fall_samples;
    const auto [low, high] = std::minmax_element(varying.profile.begin(), varying.profile.end());
    const bool varies = *high > kProfileMinimumRatio * *low;
    if (!varies && options.lipschitz_profile == LipschitzProfileUse::kAuto) {
      varying.profile.clear();
    } else {
      varying.profile_reversed.assign(varying.profile.rbegin(), varying.profile.rend());
      varying.scale = 1.0;
    }
  }
  const bool use_profile = !varying.profile.empty();
  if (!options.refine_lipschitz) return use_profile ? varying : constant;
  LipschitzRefinement refinement(options, order, pass, f, reversed, tau);
  if (!refinement.FitScales()) return use_profile ? varying : constant;
  if (use_profile && std::isfinite(refinement.RefineProfile(&varying))) return varying;
  refinement.RefineScale(&constant);
  return constant;
}

}  // namespace hosmid
