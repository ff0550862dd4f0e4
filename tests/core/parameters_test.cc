#include "core/parameters.h"

#include <stdexcept>

#include <gtest/gtest.h>

namespace hosmid {
namespace {

TEST(ParametersTest, PaperValuesAreValid) {
  const Parameters p = Parameters::Paper();
  std::string why;
  EXPECT_TRUE(p.IsValid(&why)) << why;
  EXPECT_DOUBLE_EQ(p.inertia_difference(), p.Jy);
}

TEST(ParametersTest, RejectsNonPositiveInertia) {
  Parameters p = Parameters::Paper();
  p.Jz = -1e-4;
  std::string why;
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_NE(why.find("Jz"), std::string::npos) << why;
}

TEST(ParametersTest, JsonRoundTripKeepsEveryDigit) {
  Parameters p = Parameters::Paper();
  p.D = 6.5e-4;
  const Parameters q = ParametersFromJson(ParametersToJson(p));
  EXPECT_EQ(ToVector(p), ToVector(q));
  ASSERT_TRUE(q.D.has_value());
  EXPECT_EQ(*q.D, 6.5e-4);
}

TEST(ParametersTest, JsonUnderParametersKeyIsAccepted) {
  const Parameters p = ParametersFromJson(
      R"({"estimator": "x", "parameters": {"h": 0.5, "Jy": 1e-3, "Jz": 2e-3, "k1": 1,
          "k2": 2, "k3": 3, "k4": 4}})");
  EXPECT_EQ(p.h, 0.5);
  EXPECT_EQ(p.k4, 4.0);
  EXPECT_FALSE(p.D.has_value());
}

TEST(ParametersTest, JsonRejectsUnknownAndMissingKeys) {
  EXPECT_THROW(ParametersFromJson(R"({"h": 0.5, "Jy": 1e-3, "Jz": 2e-3, "k1": 1, "k2": 2,
                                      "k3": 3, "k4": 4, "k5": 1})"),
               std::invalid_argument);
  EXPECT_THROW(ParametersFromJson(R"({"h": 0.5, "Jy": 1e-3})"), std::invalid_argument);
  EXPECT_THROW(ParametersFromJson("not json"), std::invalid_argument);
}

}  // namespace
}  // namespace hosmid
