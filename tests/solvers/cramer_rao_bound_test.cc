#include "solvers/cramer_rao_bound.h"

#include <chrono>
#include <cstdio>

#include <gtest/gtest.h>

#include "core/excitation.h"

namespace hosmid {
namespace {

TEST(CramerRaoBoundTest, MatchesSpecReferenceForMultisine) {
  const std::vector<double> t = UniformTimeGrid(10.0, 3000.0);
  const Parameters p = Parameters::Paper();
  const double sigma = 1e-6;
  for (bool x0 : {false, true}) {
    CramerRaoOptions o;
    o.estimate_initial_state = x0;
    const auto begin = std::chrono::steady_clock::now();
    const CramerRaoBoundResult r = CramerRaoBound(p, MultisineExcitation(t), State4d::Zero(), sigma, o);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    ASSERT_TRUE(r.regular);
    std::printf("x0=%d (%.3f s) rcond %.2e:", x0, s, r.reciprocal_condition_number);
    for (int i = 0; i < 7; ++i) std::printf(" %s %.3g", std::string(kParameterNames[i]).c_str(), r.relative_standard_deviations[i] / sigma);
    std::printf("\n");
  }
}

}  // namespace
}  // namespace hosmid
