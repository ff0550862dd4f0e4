#include "estimators/estimator_options.h"

#include <stdexcept>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "estimators/registry.h"

namespace hosmid {
namespace {

std::string ErrorOf(std::string_view json) {
  try {
    EstimatorOptionsFromJson(json);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(EstimatorOptionsTest, DefaultsAreValid) {
  std::string why;
  EXPECT_TRUE(EstimatorOptions{}.IsValid(&why)) << why;
}

TEST(EstimatorOptionsTest, EmptyObjectKeepsTheDefaults) {
  const EstimatorOptions o = EstimatorOptionsFromJson("{}");
  EXPECT_EQ(EstimatorOptionsToJson(o), EstimatorOptionsToJson(EstimatorOptions{}));
}

TEST(EstimatorOptionsTest, ReadsNestedFields) {
  const EstimatorOptions o = EstimatorOptionsFromJson(R"({
      "separated": {"regressors": "linear", "large_parameters": "paper",
                    "newton_raphson": {"max_iterations": 7, "initial_Jy_kg_m2": 1e-3},
                    "law_of_gyroscope": {"form": "least-squares", "channels": "pitch"}},
      "eq11": {"max_condition_number": 1e6},
      "joint": {"estimate_D": true, "reweight_channels": false}})");
  EXPECT_EQ(o.separated.regressors, SeparatedRegression::Regressors::kLinear);
  EXPECT_EQ(o.separated.large_parameters, LargeParameterSource::kPaper);
  EXPECT_EQ(o.separated.newton_raphson.max_iterations, 7);
  EXPECT_EQ(o.separated.newton_raphson.initial_Jy_kg_m2, 1e-3);
  EXPECT_EQ(o.separated.law_of_gyroscope.form, LawOfGyroscope::Form::kLeastSquares);
  EXPECT_EQ(o.separated.law_of_gyroscope.channels, LawOfGyroscope::Channels::kPitch);
  EXPECT_EQ(o.eq11.max_condition_number, 1e6);
  EXPECT_TRUE(o.joint.estimate_D);
  EXPECT_FALSE(o.joint.reweight_channels);
  // Untouched fields keep their defaults.
  EXPECT_EQ(o.eq9.newton_raphson.max_iterations, InertiaNewtonRaphson::Options{}.max_iterations);
}

TEST(EstimatorOptionsTest, RoundTripsThroughJson) {
  EstimatorOptions o;
  o.eq9.law_of_gyroscope.min_rate_fraction = 0.25;
  o.separated.regressors = SeparatedRegression::Regressors::kLinear;
  o.joint.regressors = JointRegression::Regressors::kLinear;
  const std::string json = EstimatorOptionsToJson(o);
  EXPECT_EQ(EstimatorOptionsToJson(EstimatorOptionsFromJson(json)), json);
}

TEST(EstimatorOptionsTest, RejectsAnUnknownTopLevelKey) {
  const std::string e = ErrorOf(R"({"seperated": {}})");
  EXPECT_NE(e.find("unknown key 'seperated'"), std::string::npos) << e;
  EXPECT_NE(e.find("separated"), std::string::npos) << e;  // the known keys are listed
}

TEST(EstimatorOptionsTest, TheTopLevelKeysAreTheRegistryRows) {
  std::string keys;
  for (const std::string& name : KnownEstimatorNames()) keys += (keys.empty() ? "" : ", ") + OptionsKey(name);
  EXPECT_EQ(keys, "eq9, eq11, separated, joint, output_error");
  const std::string e = ErrorOf(R"({"seperated": {}})");
  EXPECT_NE(e.find("(known keys: " + keys + ", columns)"), std::string::npos) << e;
}

// "columns": the column map of identify's records (core/column_map.h), checked when read,
// written back only when set.
TEST(EstimatorOptionsTest, ColumnsIsTheRecordsColumnMap) {
  const EstimatorOptions o = EstimatorOptionsFromJson(R"({"columns": "t=11:us,theta=4:deg"})");
  EXPECT_EQ(o.columns, "t=11:us,theta=4:deg");
  EXPECT_NE(EstimatorOptionsToJson(o).find(R"("columns": "t=11:us,theta=4:deg")"), std::string::npos);
  EXPECT_EQ(EstimatorOptionsToJson(EstimatorOptions{}).find("columns"), std::string::npos);
  const std::string e = ErrorOf(R"({"columns": "theta=4:dg"})");
  EXPECT_NE(e.find("'columns': column map entry 'theta=4:dg': unknown unit 'dg'"), std::string::npos) << e;
  EXPECT_NE(ErrorOf(R"({"columns": 4})").find("'columns' must be a string"), std::string::npos);
}

TEST(EstimatorOptionsTest, RejectsAnUnknownNestedKeyNamingItsPath) {
  const std::string e = ErrorOf(R"({"separated": {"newton_raphson": {"max_iteration": 3}}})");
  EXPECT_NE(e.find("separated.newton_raphson.max_iteration"), std::string::npos) << e;
  EXPECT_NE(e.find("max_iterations"), std::string::npos) << e;
}

TEST(EstimatorOptionsTest, RejectsWrongTypesAndUnknownEnumerators) {
  EXPECT_NE(ErrorOf(R"({"eq9": {"max_condition_number": "big"}})").find("must be a number"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"eq9": {"newton_raphson": {"max_iterations": 2.5}}})").find("integer"),
            std::string::npos);
  const std::string e = ErrorOf(R"({"separated": {"regressors": "quadratic"}})");
  EXPECT_NE(e.find("exact, linear"), std::string::npos) << e;
  EXPECT_NE(ErrorOf(R"({"eq11": 3})").find("must be a JSON object"), std::string::npos);
  EXPECT_NE(ErrorOf("{not json").find("not valid JSON"), std::string::npos);
}

TEST(EstimatorOptionsTest, RejectsInvalidValues) {
  const std::string e = ErrorOf(R"({"eq11": {"law_of_gyroscope": {"min_rate_fraction": 2}}})");
  EXPECT_NE(e.find("min_rate_fraction"), std::string::npos) << e;
}

// A number beyond a double made nlohmann throw out_of_range, not std::invalid_argument
// (found by fuzz/fuzz_parameters_json in ParametersFromJson; the same parse here).
TEST(EstimatorOptionsTest, ANumberBeyondADoubleIsBadInput) {
  EXPECT_NE(ErrorOf(R"({"eq9": {"max_condition_number": 1e999}})").find("not valid JSON"),
            std::string::npos);
}

// An integer beyond int used to wrap silently (4294967297 read as 1).
TEST(EstimatorOptionsTest, AnIntegerBeyondIntIsRejected) {
  for (const char* value : {"4294967297", "-2147483649", "18446744073709551615"}) {
    const std::string e =
        ErrorOf(fmt::format(R"({{"eq9": {{"newton_raphson": {{"max_iterations": {}}}}}}})", value));
    EXPECT_NE(e.find("'eq9.newton_raphson.max_iterations' must be an integer within the range of int"),
              std::string::npos)
        << value << ": " << e;
  }
  EXPECT_EQ(EstimatorOptionsFromJson(R"({"eq9": {"newton_raphson": {"max_iterations": 2147483647}}})")
                .eq9.newton_raphson.max_iterations,
            2147483647);
}

}  // namespace
}  // namespace hosmid
