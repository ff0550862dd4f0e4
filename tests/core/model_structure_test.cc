#include "core/model_structure.h"

#include <stdexcept>

#include <vector>

#include <gtest/gtest.h>

#include "core/parameters.h"

namespace hosmid {
namespace {

TEST(ModelStructureTest, ParsesNamesAndPrintsThemInGroupOrder) {
  EXPECT_TRUE(ModelStructure::Parse("nominal").IsNominal());
  EXPECT_TRUE(ModelStructure::Parse("").IsNominal());
  const ModelStructure s = ModelStructure::Parse("lag,offsets");
  EXPECT_TRUE(s.Has(ModelExtension::kLag));
  EXPECT_TRUE(s.Has(ModelExtension::kOffsets));
  EXPECT_FALSE(s.Has(ModelExtension::kBias));
  EXPECT_EQ(s.ToString(), "offsets+lag");
  EXPECT_EQ(s.Names(), (std::vector<std::string>{"offsets", "lag"}));
  EXPECT_EQ(s.size(), 3);
  EXPECT_EQ(ModelStructure::Nominal().ToString(), "nominal");
}

TEST(ModelStructureTest, SizeCountsTheParametersOfEverySubset) {
  for (int mask = 0; mask < 16; ++mask) {
    ModelStructure s;
    for (int i = 0; i < 4; ++i) s.Set(kAllModelExtensions[static_cast<std::size_t>(i)], (mask >> i) & 1);
    EXPECT_EQ(s.size(), static_cast<int>(s.ParameterNames().size())) << s.ToString();
  }
}

TEST(ModelStructureTest, RejectsUnknownAndRepeatedGroups) {
  EXPECT_THROW(ModelStructure::Parse("offset"), std::invalid_argument);
  EXPECT_THROW(ModelStructure::Parse("bias,bias"), std::invalid_argument);
  EXPECT_THROW(ModelStructure::Parse("bias,"), std::invalid_argument);
}

TEST(ModelStructureTest, StructureOfParametersAndWithStructure) {
  Parameters p = Parameters::Paper();
  EXPECT_TRUE(StructureOf(p).IsNominal());
  p.coulomb2 = 1e-4;
  EXPECT_EQ(StructureOf(p).ToString(), "friction");
  StructureDefaults defaults;
  defaults.actuator_lag_s = 1e-4;
  defaults.tau1_limit = 2e-3;
  defaults.tau2_limit = 3e-3;
  const Parameters q = WithStructure(p, ModelStructure::Parse("offsets,lag"), defaults);
  EXPECT_EQ(StructureOf(q).ToString(), "offsets+lag");
  EXPECT_EQ(*q.theta_offset, 0.0);
  EXPECT_EQ(*q.actuator_lag, 1e-4);
  EXPECT_FALSE(q.coulomb2.has_value());
  // The actuator groups: neutral gains, the defaults' limits, no delay; without springs
  // k1 = k3 = 0.
  const Parameters a = WithStructure(p, ModelStructure::Parse("no-springs,delay,gain,saturation"), defaults);
  EXPECT_EQ(StructureOf(a).ToString(), "delay+gain+saturation");
  EXPECT_EQ(*a.input_delay, 0.0);
  EXPECT_EQ(*a.tau1_gain, 1.0);
  EXPECT_EQ(*a.tau2_gain, 1.0);
  EXPECT_EQ(*a.tau1_limit, 2e-3);
  EXPECT_EQ(*a.tau2_limit, 3e-3);
  EXPECT_EQ(a.k1, 0.0);
  EXPECT_EQ(a.k3, 0.0);
  EXPECT_EQ(a.k2, p.k2);
}

TEST(ModelStructureTest, SpringsAreAGroupOfTheNominalModel) {
  const ModelStructure s = ModelStructure::Parse("no-springs");
  EXPECT_TRUE(s.IsNominal());
  EXPECT_FALSE(s.springs);
  EXPECT_EQ(s.ToString(), "no-springs");
  EXPECT_EQ(s.Removed(), std::vector<std::string>{"springs"});
  EXPECT_EQ(ModelStructure::Parse("offsets,no-springs").ToString(), "offsets+no-springs");
  EXPECT_TRUE(ModelStructure::Parse("nominal").springs);
  EXPECT_NE(ModelStructure::Parse("no-springs"), ModelStructure::Parse("nominal"));
  EXPECT_THROW(ModelStructure::Parse("no-springs,no-springs"), std::invalid_argument);
  EXPECT_THROW(ModelStructure::Parse("springs"), std::invalid_argument);
}

TEST(ParametersExtensionsTest, JsonRoundTripKeepsEveryExtension) {
  Parameters p = Parameters::Paper();
  p.theta_offset = 2e-3;
  p.psi_offset = -1.5e-3;
  p.tau1_bias = 1e-5;
  p.tau2_bias = -2e-5;
  p.coulomb1 = 1e-4;
  p.coulomb2 = 2e-4;
  p.actuator_lag = 5e-4;
  p.friction_velocity = 2e-3;
  const Parameters q = ParametersFromJson(ParametersToJson(p));
  for (std::string_view name : kAllParameterNames) {
    EXPECT_EQ(FindParameter(q, name), FindParameter(p, name)) << name;
  }
  EXPECT_EQ(q.friction_velocity, 2e-3);
  // Nominal parameters write no extension key.
  EXPECT_EQ(ParametersToJson(Parameters::Paper()).find("offset"), std::string::npos);
}

TEST(ParametersExtensionsTest, RejectsNegativeFrictionAndLag) {
  Parameters p = Parameters::Paper();
  p.coulomb1 = -1e-4;
  EXPECT_FALSE(p.IsValid(nullptr));
  p.coulomb1 = 1e-4;
  p.actuator_lag = -1.0;
  EXPECT_FALSE(p.IsValid(nullptr));
  p.actuator_lag = 0.0;
  p.friction_velocity = 0.0;
  EXPECT_FALSE(p.IsValid(nullptr));
  EXPECT_THROW(ParametersFromJson(R"({"h":0.44,"Jy":7e-4,"Jz":9e-4,"k1":1,"k2":1,"k3":1,"k4":1,"coulomb":1})"),
               std::invalid_argument);
}

}  // namespace
}  // namespace hosmid
