#ifndef HOSMID_CORE_DIFFERENTIATOR_GAINS_H_
#define HOSMID_CORE_DIFFERENTIATOR_GAINS_H_

// Gains of the homogeneous (Levant) differentiators, docs/conventions.md §3
//
// Recursive form (Eq. 20): λ0 … λn, used as
//   ż_i = −λ_{n−i} L^{1/(n+1−i)} ⌈z_i − v_{i−1}⌋^{(n−i)/(n+1−i)} + z_{i+1}.
// Non-recursive form (Eq. 18–19): λ̃0 … λ̃n, used as
//   ż_i = −λ̃_{n−i} L^{(i+1)/(n+1)} ⌈z0 − f⌋^{(n−i)/(n+1)} + z_{i+1},   ż_n = −λ̃0 L sign(z0 − f).
// They are the same differentiator when
//   λ̃n = λn,  λ̃i = λi · λ̃_{i+1}^{i/(i+1)}  (i = n−1 … 0, so λ̃0 = λ0).
// All gains are designed for L = 1; Eq. 21 scales them by the powers of L above.

#include <string>
#include <string_view>
#include <vector>

namespace hosmid {

/// Highest differentiator order with a published gain set (Levant & Yu 2018).
inline constexpr int kMaxDifferentiatorOrder = 7;

enum class GainSet {
  kLevant2003,    // recursive {1.1, 1.5, 2, 3, 5, 8}, orders ≤ 5
  kLevantYu2018,  // recursive {1.1, 1.5, 2, 3, 5, 7, 10, 12}, orders ≤ 7 (default)
  kUser,          // non-recursive λ̃0 … λ̃n given by the user
};

std::string_view ToString(GainSet set);
/// "levant2003" | "levant-yu2018" | "user"; throws std::invalid_argument otherwise.
GainSet GainSetFromString(std::string_view name);

/// Highest order the named set supports (5 for Levant 2003, 7 for Levant & Yu 2018).
int MaxOrder(GainSet set);

/// Recursive λ0 … λn of a published set. Throws std::invalid_argument for kUser or an
/// order outside 1 … MaxOrder(set).
std::vector<double> RecursiveGains(GainSet set, int order);

/// Non-recursive λ̃0 … λ̃n of a published set (RecursiveToNonRecursive of the above).
std::vector<double> NonRecursiveGains(GainSet set, int order);

/// λ̃ from λ (both indexed 0 … n): λ̃n = λn, λ̃i = λi λ̃_{i+1}^{i/(i+1)}.
/// Throws std::invalid_argument on fewer than 2 gains or a non-positive gain.
std::vector<double> RecursiveToNonRecursive(const std::vector<double>& recursive);

/// λ from λ̃, the exact inverse: λi = λ̃i / λ̃_{i+1}^{i/(i+1)}, λn = λ̃n.
std::vector<double> NonRecursiveToRecursive(const std::vector<double>& non_recursive);

/// Checks n+1 finite positive gains; on failure returns false with a reason in *why.
bool ValidGains(const std::vector<double>& gains, int order, std::string* why);

}  // namespace hosmid

#endif  // HOSMID_CORE_DIFFERENTIATOR_GAINS_H_
