#include "core/forward_backward.h"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <utility>
#include <vector>

#include "core/check.h"

namespace hosmid {

namespace {

// The ramp over which a pass enters the average: 1/50 (2 %) of the record, at least
// n + 1 samples — short, so that the middle, where both passes are averaged, is as long
// as the convergence allows.
constexpr std::size_t kRampRecordDivisor = 50;
// A pass enters the average only after this multiple of its convergence index.
constexpr double kAverageStartFactor = 1.5;

// Raised-cosine ramp from 0 at `start` to 1 at start + length.
double Ramp(double k, double start, double length) {
  if (k <= start) return 0.0;
  if (k >= start + length) return 1.0;
  return 0.5 * (1.0 - std::cos(M_PI * (k - start) / length));
}

// Longest run of `covered` samples, as [begin, end).
std::pair<std::size_t, std::size_t> LongestRun(const std::vector<bool>& covered) {
  std::size_t best_begin = 0, best_end = 0, begin = 0;
  for (std::size_t k = 0; k <= covered.size(); ++k) {
    if (k == covered.size() || !covered[k]) {
      if (k > begin && k - begin > best_end - best_begin) {
        best_begin = begin;
        best_end = k;
      }
      begin = k + 1;
    }
  }
  return {best_begin, best_end};
}

}  // namespace

DerivativeEstimates BlendForwardBackward(const HosmPass& forward, std::size_t forward_converged,
                                         const HosmPass& backward, std::size_t backward_converged,
                                         int order) {
  const std::size_t n = forward.value.size();
  HOSMID_CHECK(backward.value.size() == n);
  const double ramp =
      static_cast<double>(std::max(n / kRampRecordDivisor, static_cast<std::size_t>(order + 1)));
  const double forward_start = static_cast<double>(forward_converged) * kAverageStartFactor - 1.0;
  const double backward_start = static_cast<double>(backward_converged) * kAverageStartFactor - 1.0;
  const double forward_alone = static_cast<double>(forward_converged) - 1.0;
  const double backward_alone = static_cast<double>(backward_converged) - 1.0;
  DerivativeEstimates out;
  out.value.assign(n, 0.0);
  out.first.assign(n, 0.0);
  out.second.assign(n, 0.0);
  std::vector<bool> covered(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t r = n - 1 - k;
    const double a = Ramp(static_cast<double>(k), forward_start, ramp);
    const double b = Ramp(static_cast<double>(r), backward_start, ramp);
    covered[k] = a + b > 0.0 || static_cast<double>(k) > forward_alone ||
                 static_cast<double>(r) > backward_alone;
    double wa = 0.5;
    if (a + b > 0.0) {
      wa = a / (a + b);
    } else if (static_cast<double>(k) > forward_alone) {
      wa = 1.0;
    } else if (static_cast<double>(r) > backward_alone) {
      wa = 0.0;
    }
    const double wb = 1.0 - wa;
    out.value[k] = wa * forward.value[k] + wb * backward.value[r];
    out.first[k] = wa * forward.first[k] - wb * backward.first[r];
    out.second[k] = wa * forward.second[k] + wb * backward.second[r];
  }
  std::tie(out.valid_begin, out.valid_end) = LongestRun(covered);
  return out;
}

}  // namespace hosmid
