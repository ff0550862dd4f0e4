#include "core/residual_tests.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace hosmid {
namespace {

// e with the excluded samples zeroed, and the count of the others.
std::vector<double> Kept(std::span<const double> e, std::span<const unsigned char> excluded,
                         std::size_t* count) {
  std::vector<double> out(e.begin(), e.end());
  *count = e.size();
  if (excluded.size() == e.size()) {
    for (std::size_t k = 0; k < e.size(); ++k) {
      if (excluded[k]) {
        out[k] = 0.0;
        --*count;
      }
    }
  }
  return out;
}

void Finish(CorrelationTest* test, std::size_t count, double significance) {
  const double n = static_cast<double>(std::max<std::size_t>(count, 1));
  test->statistic = 0.0;
  for (std::size_t i = 0; i < test->values.size(); ++i) {
    const double s = std::abs(test->values[i]) * std::sqrt(n);
    if (s > test->statistic) {
      test->statistic = s;
      test->worst_lag = test->lags[i];
    }
  }
  test->threshold = NormalQuantileTwoSided(significance / static_cast<double>(test->lags.size()));
  test->passed = test->statistic <= test->threshold;
}

}  // namespace

double NormalQuantileTwoSided(double p) {
  // Bisection on erfc(z/√2) = p: monotone, 60 halvings of [0, 40] reach 1e-16.
  double lo = 0.0, hi = 40.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (std::erfc(mid / std::sqrt(2.0)) > p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

CorrelationTest WhitenessTest(std::span<const double> e, const ResidualTestOptions& options,
                              std::span<const unsigned char> excluded) {
  std::size_t count = 0;
  const std::vector<double> x = Kept(e, excluded, &count);
  const double energy = std::inner_product(x.begin(), x.end(), x.begin(), 0.0);
  CorrelationTest test;
  const double root_n = std::sqrt(static_cast<double>(std::max<std::size_t>(count, 1)));
  for (int lag = 1; lag <= options.max_lag; ++lag) {
    double sum = 0.0, squares = 0.0;
    for (std::size_t k = 0; k + static_cast<std::size_t>(lag) < x.size(); ++k) {
      sum += x[k] * x[k + lag];
      squares += x[k] * x[k] * x[k + lag] * x[k + lag];
    }
    test.lags.push_back(lag);
    if (options.heteroscedastic) {
      test.values.push_back(squares > 0.0 ? sum / std::sqrt(squares) / root_n : 0.0);
    } else {
      test.values.push_back(energy > 0.0 ? sum / energy : 0.0);
    }
  }
  Finish(&test, count, options.significance);
  return test;
}

CorrelationTest InputCorrelationTest(std::span<const double> e, std::span<const double> u,
                                     const ResidualTestOptions& options,
                                     std::span<const unsigned char> excluded) {
  std::size_t count = 0;
  const std::vector<double> x = Kept(e, excluded, &count);
  const double mean = u.empty() ? 0.0 : std::accumulate(u.begin(), u.end(), 0.0) / static_cast<double>(u.size());
  std::vector<double> v(u.size());
  for (std::size_t k = 0; k < u.size(); ++k) v[k] = u[k] - mean;
  const double ex = std::inner_product(x.begin(), x.end(), x.begin(), 0.0);
  const double ev = std::inner_product(v.begin(), v.end(), v.begin(), 0.0);
  const double norm = std::sqrt(ex * ev);
  CorrelationTest test;
  const auto n = static_cast<std::ptrdiff_t>(std::min(x.size(), v.size()));
  const double root_n = std::sqrt(static_cast<double>(std::max<std::size_t>(count, 1)));
  for (int lag = -options.max_lag; lag <= options.max_lag; ++lag) {
    double sum = 0.0, squares = 0.0;
    for (std::ptrdiff_t k = std::max<std::ptrdiff_t>(0, lag); k < n && k - lag < n; ++k) {
      const double product = x[static_cast<std::size_t>(k)] * v[static_cast<std::size_t>(k - lag)];
      sum += product;
      squares += product * product;
    }
    test.lags.push_back(lag);
    if (options.heteroscedastic) {
      test.values.push_back(squares > 0.0 ? sum / std::sqrt(squares) / root_n : 0.0);
    } else {
      test.values.push_back(norm > 0.0 ? sum / norm : 0.0);
    }
  }
  Finish(&test, count, options.significance);
  return test;
}

}  // namespace hosmid
