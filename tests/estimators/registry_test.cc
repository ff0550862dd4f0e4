#include "estimators/registry.h"

#include <algorithm>
#include <stdexcept>

#include <gtest/gtest.h>

namespace hosmid {
namespace {

TEST(RegistryTest, KnowsThePaperStrategies) {
  const std::vector<std::string> names = KnownEstimatorNames();
  for (const char* expected : {"eq9", "eq11", "separated", "joint"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  }
}

TEST(RegistryTest, MakesEachKnownEstimatorUnderItsName) {
  for (const std::string& name : KnownEstimatorNames()) {
    const std::unique_ptr<Estimator> e = MakeEstimator(name);
    ASSERT_NE(e, nullptr) << name;
    EXPECT_EQ(e->name(), name);
    EXPECT_FALSE(EstimatorDescription(name).empty()) << name;
  }
}

TEST(RegistryTest, UnknownNameThrowsListingTheKnownOnes) {
  try {
    MakeEstimator("eq12");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("eq12"), std::string::npos) << what;
    for (const std::string& name : KnownEstimatorNames()) {
      EXPECT_NE(what.find(name), std::string::npos) << what;
    }
  }
  EXPECT_THROW(EstimatorDescription("nope"), std::invalid_argument);
}

TEST(RegistryTest, InvalidOptionsThrow) {
  EstimatorOptions options;
  options.separated.newton_raphson.max_iterations = 0;
  EXPECT_THROW(MakeEstimator("separated", options), std::invalid_argument);
  options = {};
  options.eq9.max_condition_number = 0.5;
  EXPECT_THROW(MakeEstimator("eq9", options), std::invalid_argument);
}

TEST(RegistryTest, DefaultIsTheMostAccurateRegisteredPipeline) {
  const std::vector<std::string> names = KnownEstimatorNames();
  const bool has_output_error = std::find(names.begin(), names.end(), "output-error") != names.end();
  EXPECT_EQ(DefaultEstimatorName(), has_output_error ? "output-error" : "separated");
}

}  // namespace
}  // namespace hosmid
