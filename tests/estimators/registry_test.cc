#include "estimators/registry.h"

#include <algorithm>
#include <initializer_list>
#include <stdexcept>
#include <string_view>
#include <vector>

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

// The production rows without the named ones.
std::vector<EstimatorRegistry::Row> RowsWithout(std::initializer_list<std::string_view> names) {
  std::vector<EstimatorRegistry::Row> rows = ProductionEstimatorRows();
  std::erase_if(rows, [&](const EstimatorRegistry::Row& row) {
    return std::find(names.begin(), names.end(), row.name) != names.end();
  });
  return rows;
}

TEST(RegistryTest, DefaultIsTheMostAccurateRegisteredPipeline) {
  EXPECT_EQ(DefaultEstimatorName(), "output-error");
  EXPECT_EQ(EstimatorRegistry(RowsWithout({"output-error"})).DefaultName(), "separated");
  // Neither registered: the first row.
  const EstimatorRegistry rest(RowsWithout({"eq9", "output-error", "separated"}));
  EXPECT_EQ(rest.DefaultName(), "eq11");
  EXPECT_EQ(rest.Names(), (std::vector<std::string>{"eq11", "joint"}));
}

TEST(RegistryTest, TheFreeFunctionsAreTheProductionRegistrys) {
  EXPECT_EQ(KnownEstimatorNames(), ProductionRegistry().Names());
  for (const EstimatorRegistry::Row& row : ProductionEstimatorRows()) {
    EXPECT_EQ(EstimatorDescription(row.name), row.description);
  }
}

TEST(RegistryTest, RejectsNoRowsAndRepeatedNames) {
  EXPECT_THROW(EstimatorRegistry({}), std::invalid_argument);
  std::vector<EstimatorRegistry::Row> rows = ProductionEstimatorRows();
  rows.push_back(rows.front());
  EXPECT_THROW(EstimatorRegistry(std::move(rows)), std::invalid_argument);
}

TEST(RegistryTest, OptionsKeysAreTheNamesWithUnderscores) {
  EXPECT_EQ(OptionsKey("output-error"), "output_error");
  EXPECT_EQ(OptionsKey("eq9"), "eq9");
}

TEST(RegistryTest, MakesTheStartEstimatorThroughTheSameRegistry) {
  // Without separated, output-error cannot make its default start estimator.
  const EstimatorRegistry no_separated(RowsWithout({"separated"}));
  EXPECT_THROW(no_separated.Make("output-error"), std::invalid_argument);
  EstimatorOptions options;
  options.output_error.start_estimator = "joint";
  EXPECT_EQ(no_separated.Make("output-error", options)->name(), "output-error");
}

}  // namespace
}  // namespace hosmid
