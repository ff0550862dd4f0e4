// The differentiator options (core/differentiator_options.h): each kind's IsValid, the
// request's equality (every field takes part), SettingOf / OptionsFor, and the field list
// Fields() with its JSON: the round trip for every kind and order policy, unknown keys
// and wrong types rejected, every field declared for the front ends.

#include "core/differentiator_options.h"

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "core/differentiator.h"

namespace hosmid {
namespace {

TEST(DifferentiatorOptionsTest, DefaultsAreEqualIncludingTheAutomaticNaNLipschitz) {
  const DifferentiatorOptions a, b;
  ASSERT_TRUE(std::isnan(a.hosm.lipschitz));
  EXPECT_TRUE(a == b);
  EXPECT_FALSE(a != b);
  EXPECT_EQ(a.kind, DifferentiatorKind::kLevant);
  EXPECT_EQ(a.order, OrderPolicy{FixedOrder{5}});
  EXPECT_TRUE(a.IsValid(nullptr));
}

TEST(DifferentiatorOptionsTest, EveryFieldTakesPart) {
  using O = DifferentiatorOptions;
  const std::vector<std::pair<std::string, std::function<void(O&)>>> changes = {
      {"kind", [](O& o) { o.kind = DifferentiatorKind::kFiltering; }},
      {"order", [](O& o) { o.order = FixedOrder{3}; }},
      {"order policy", [](O& o) { o.order = AutomaticOrder{}; }},
      {"mode", [](O& o) { o.mode = DifferentiationMode::kForwardBackward; }},
      {"discretization", [](O& o) { o.hosm.discretization = Discretization::kEuler; }},
      {"lipschitz", [](O& o) { o.hosm.lipschitz = 10.0; }},
      {"lipschitz_safety_factor", [](O& o) { o.hosm.lipschitz_safety_factor = 2.0; }},
      {"refine_lipschitz", [](O& o) { o.hosm.refine_lipschitz = false; }},
      {"lipschitz_profile", [](O& o) { o.hosm.lipschitz_profile = LipschitzProfileUse::kOff; }},
      {"gain_set", [](O& o) { o.hosm.gain_set = GainSet::kLevant2003; }},
      {"user_gains", [](O& o) { o.hosm.user_gains = {1.1, 1.5}; }},
      {"filtering_order", [](O& o) { o.filtering_order = 1; }},
      {"savitzky_golay.window", [](O& o) { o.savitzky_golay.window = 31; }},
      {"savitzky_golay.polynomial_order", [](O& o) { o.savitzky_golay.polynomial_order = 3; }},
      {"process_noise_factor", [](O& o) { o.process_noise_factor = 10.0; }},
      {"skip_s", [](O& o) { o.skip_s = 2.5; }},
  };
  for (const auto& [field, change] : changes) {
    O changed;
    change(changed);
    EXPECT_FALSE(changed == O{}) << field << " is ignored by operator==";
    EXPECT_TRUE(changed == changed) << field;
  }
}

// One reason per kind: each struct checks its own fields.
TEST(DifferentiatorSettingTest, EachKindValidatesItsOwnFields) {
  auto reason = [](const DifferentiatorSetting& s) {
    std::string why;
    EXPECT_FALSE(IsValid(s, &why));
    return why;
  };
  for (int n = 2; n <= 7; ++n) EXPECT_TRUE(IsValid(LevantOptions{.order = n}, nullptr)) << n;
  EXPECT_NE(reason(LevantOptions{.order = 1}).find("levant order must be 2 to 7"), std::string::npos);
  EXPECT_NE(reason(LevantOptions{.order = 8}).find("got 8"), std::string::npos);
  LevantOptions negative_l;
  negative_l.hosm.lipschitz = -1.0;
  EXPECT_NE(reason(negative_l).find("Lipschitz constant"), std::string::npos);
  LevantOptions user;
  user.hosm.gain_set = GainSet::kUser;
  user.hosm.user_gains = {1.1, 2.12};  // order 5 needs 6
  EXPECT_NE(reason(user).find("user gains"), std::string::npos);
  user.hosm.user_gains = {1.1, 6.75, 20.26, 32.24, 23.72, 7};
  EXPECT_TRUE(IsValid(user, nullptr));

  EXPECT_TRUE(IsValid(FilteringOptions{.order = 5, .filtering_order = 2}, nullptr));
  EXPECT_NE(reason(FilteringOptions{.order = 5, .filtering_order = 3}).find("exceeds"),
            std::string::npos);
  EXPECT_NE(reason(FilteringOptions{.order = 3, .filtering_order = 0}).find("at least 1"),
            std::string::npos);

  EXPECT_TRUE(IsValid(SavitzkyGolayOptions{}, nullptr));
  EXPECT_TRUE(IsValid(SavitzkyGolayOptions{.window = 31}, nullptr));
  EXPECT_NE(reason(SavitzkyGolayOptions{.window = 8}).find("odd"), std::string::npos);
  EXPECT_NE(reason(SavitzkyGolayOptions{.window = 3}).find("larger than"), std::string::npos);
  EXPECT_NE(reason(SavitzkyGolayOptions{.polynomial_order = 1}).find("2 to 12"), std::string::npos);

  EXPECT_TRUE(IsValid(CentralDifferenceOptions{}, nullptr));

  EXPECT_TRUE(IsValid(RtsSmootherOptions{}, nullptr));  // tuned
  EXPECT_TRUE(IsValid(RtsSmootherOptions{.model_order = 3, .process_noise_factor = 10}, nullptr));
  EXPECT_NE(reason(RtsSmootherOptions{.model_order = 6}).find("2 to 5"), std::string::npos);
  EXPECT_NE(reason(RtsSmootherOptions{.model_order = 3, .process_noise_factor = 0}).find("positive"),
            std::string::npos);

  EXPECT_TRUE(IsValid(KalmanOptions{}, nullptr));
  EXPECT_TRUE(IsValid(KalmanOptions{.model_order = 4, .process_noise_factor = 100}, nullptr));
  EXPECT_NE(reason(KalmanOptions{.process_noise_factor = 100}).find("tunes its own"),
            std::string::npos);
  EXPECT_NE(reason(KalmanOptions{.model_order = 1}).find("model order"), std::string::npos);

  EXPECT_TRUE(IsValid(AutoOptions{}, nullptr));
  AutoOptions auto_user;
  auto_user.levant.gain_set = GainSet::kUser;
  auto_user.levant.user_gains = {1.1, 2.12, 2};
  EXPECT_NE(reason(auto_user).find("explicit order"), std::string::npos);
}

TEST(DifferentiatorSettingTest, KindsAreTheRegisteredNamesInOrder) {
  const std::vector<std::string> names = KnownDifferentiatorNames();
  ASSERT_EQ(names.size(), std::variant_size_v<DifferentiatorSetting>);
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto kind = static_cast<DifferentiatorKind>(i);
    EXPECT_EQ(ToString(kind), names[i]);
    EXPECT_EQ(DifferentiatorKindFromString(names[i]), kind);
  }
  EXPECT_EQ(KindOf(KalmanOptions{}), DifferentiatorKind::kKalman);
  EXPECT_THROW(DifferentiatorKindFromString("lev"), std::invalid_argument);
}

// The settings of the factory table and the requests that run them.
std::vector<DifferentiatorSetting> SomeSettings() {
  LevantOptions levant{.order = 4, .direction = HosmDirection::kForwardBackward};
  levant.hosm.lipschitz = 300.0;
  levant.hosm.discretization = Discretization::kEuler;
  AutoOptions automatic;
  automatic.levant.lipschitz_safety_factor = 2.0;
  return {levant,
          FilteringOptions{.order = 3, .filtering_order = 1},
          SavitzkyGolayOptions{.window = 31, .polynomial_order = 3},
          CentralDifferenceOptions{},
          RtsSmootherOptions{.model_order = 3, .process_noise_factor = 10},
          RtsSmootherOptions{},
          KalmanOptions{.model_order = 4},
          KalmanOptions{},
          automatic};
}

TEST(DifferentiatorSettingTest, OptionsForAndSettingOfAreInverse) {
  for (const DifferentiatorSetting& s : SomeSettings()) {
    const DifferentiatorOptions o = OptionsFor(s);
    EXPECT_EQ(o.kind, KindOf(s));
    EXPECT_TRUE(o.IsValid(nullptr)) << ToString(o.kind);
    EXPECT_EQ(SettingOf(o), s) << ToString(o.kind);
  }
  DifferentiatorOptions automatic;
  automatic.order = AutomaticOrder{};
  EXPECT_THROW(SettingOf(automatic), std::invalid_argument);  // chosen from a record
  automatic.kind = DifferentiatorKind::kKalman;
  EXPECT_EQ(SettingOf(automatic), DifferentiatorSetting(KalmanOptions{}));  // tuned
  automatic.kind = DifferentiatorKind::kSavitzkyGolay;
  EXPECT_EQ(SettingOf(automatic), DifferentiatorSetting(SavitzkyGolayOptions{}));  // no order
}

// ---- The field list and its JSON. -------------------------------------------------------

// Every request worth writing: every kind under each order policy and mode it accepts,
// and non-default values in every field.
std::vector<DifferentiatorOptions> SomeRequests() {
  std::vector<DifferentiatorOptions> requests;
  for (const DifferentiatorSetting& s : SomeSettings()) requests.push_back(OptionsFor(s));
  for (const OrderPolicy& order : {OrderPolicy{AutomaticOrder{}}, OrderPolicy{BestOrder{}}}) {
    DifferentiatorOptions o;
    o.order = order;
    requests.push_back(o);
  }
  DifferentiatorOptions offline;
  offline.mode = DifferentiationMode::kOffline;
  offline.order = AutomaticOrder{};
  requests.push_back(offline);
  offline.order = FixedOrder{4};  // its HOSM candidate's order
  requests.push_back(offline);
  DifferentiatorOptions everything;
  everything.kind = DifferentiatorKind::kFiltering;
  everything.order = FixedOrder{3};
  everything.hosm = {Discretization::kEuler, 12.5, 2.0, false, LipschitzProfileUse::kOff,
                     GainSet::kUser, {1.1, 4.57, 9.30, 10.03, 5}};
  everything.filtering_order = 1;
  everything.savitzky_golay = {.window = 41, .polynomial_order = 5};
  everything.process_noise_factor = 7.0;
  everything.skip_s = 2.5;
  requests.push_back(everything);
  return requests;
}

TEST(DifferentiatorOptionsJsonTest, EveryRequestSurvivesTheRoundTrip) {
  for (const DifferentiatorOptions& o : SomeRequests()) {
    const std::string json = DifferentiatorOptionsToJson(o);
    DifferentiatorOptions read;
    read.kind = DifferentiatorKind::kAuto;  // every field is written: nothing of this is left
    read.skip_s = 9.0;
    ReadDifferentiatorOptionsJson(json, &read);
    EXPECT_TRUE(read == o) << json;
    EXPECT_EQ(DifferentiatorOptionsToJson(read), json);
  }
}

TEST(DifferentiatorOptionsJsonTest, TheKeysAreThePythonKeywordsAndTheValuesTheCommandLines) {
  DifferentiatorOptions o;
  o.order = AutomaticOrder{};
  const std::string json = DifferentiatorOptionsToJson(o);
  for (const char* entry : {"\"differentiator\": \"levant\"", "\"order\": \"auto\"",
                            "\"mode\": \"causal\"", "\"lipschitz\": null", "\"gains\": \"levant-yu2018\"",
                            "\"sg_window\": 0", "\"skip\": 0.0", "\"refine_lipschitz\": true"}) {
    EXPECT_NE(json.find(entry), std::string::npos) << entry << " in " << json;
  }
  o.order = FixedOrder{4};
  EXPECT_NE(DifferentiatorOptionsToJson(o).find("\"order\": 4"), std::string::npos);
  // Only the keys given change: the others keep the options' values.
  DifferentiatorOptions read;
  read.skip_s = 1.0;
  const std::vector<std::string> keys = ReadDifferentiatorOptionsJson(
      R"({"order": "best", "differentiator": "filtering", "lipschitz": 300, "user_gains": []})",
      &read);
  EXPECT_EQ(keys, (std::vector<std::string>{"differentiator", "order", "lipschitz", "user_gains"}));
  EXPECT_EQ(read.kind, DifferentiatorKind::kFiltering);
  EXPECT_EQ(read.order, OrderPolicy{BestOrder{}});
  EXPECT_EQ(read.hosm.lipschitz, 300.0);
  EXPECT_EQ(read.skip_s, 1.0);
}

TEST(DifferentiatorOptionsJsonTest, UnknownKeysAndWrongTypesAreRejected) {
  auto error = [](const std::string& json) {
    DifferentiatorOptions o;
    try {
      ReadDifferentiatorOptionsJson(json, &o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    ADD_FAILURE() << "accepted " << json;
    return std::string();
  };
  const std::string unknown = error(R"({"ordre": 4})");
  EXPECT_NE(unknown.find("differentiator options: unknown key 'ordre'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("sg_window"), std::string::npos) << unknown;  // the known keys
  EXPECT_NE(error(R"({"order": "fastest"})").find("'order' must be an integer or one of auto, best"),
            std::string::npos);
  EXPECT_NE(error(R"({"order": 4.5})").find("'order'"), std::string::npos);
  EXPECT_NE(error(R"({"differentiator": "lev"})").find("must be one of levant, filtering"),
            std::string::npos);
  EXPECT_NE(error(R"({"skip": "long"})").find("'skip' must be a number"), std::string::npos);
  EXPECT_NE(error(R"({"sg_window": 2.5})").find("'sg_window' must be an integer"), std::string::npos);
  EXPECT_NE(error(R"({"user_gains": [1, "x"]})").find("an array of numbers"), std::string::npos);
  EXPECT_NE(error(R"({"refine_lipschitz": 1})").find("true or false"), std::string::npos);
  EXPECT_NE(error(R"({"lipschitz": "auto"})").find("a number or null"), std::string::npos);
  EXPECT_NE(error("[1, 2]").find("must be a JSON object"), std::string::npos);
  EXPECT_NE(error("{").find("not valid JSON"), std::string::npos);
}

TEST(DifferentiatorOptionsFieldsTest, EveryFieldHasItsKeywordFlagAndHelp) {
  // What a front end sees of each field (the flags of experiments/hosmid/option_flags.h,
  // the keywords of python/keywords.h): every field is declared for them, with a help text.
  DifferentiatorOptions o;
  const std::vector<FieldInfo> fields = FieldInfos([&o](OptionsVisitor& v) { Fields(v, o); });
  std::vector<std::string> keys, flags;
  for (const FieldInfo& f : fields) {
    keys.emplace_back(f.key);
    flags.push_back(FlagOf(f));
    EXPECT_GT(std::string(f.help).size(), 20u) << f.key;
  }
  // The Python keywords and the flags, as they have always been.
  EXPECT_EQ(keys, (std::vector<std::string>{
                      "differentiator", "order", "mode", "discretization", "lipschitz",
                      "lipschitz_safety", "refine_lipschitz", "lipschitz_profile", "gains",
                      "user_gains", "filtering_order", "sg_window", "sg_order",
                      "process_noise_factor", "skip"}));
  EXPECT_EQ(flags, (std::vector<std::string>{
                       "--differentiator", "--order", "--mode", "--discretization", "--lipschitz",
                       "--lipschitz-safety", "--no-lipschitz-refinement", "--lipschitz-profile",
                       "--gains", "--user-gains", "--filtering-order", "--sg-window", "--sg-order",
                       "--process-noise-factor", "--skip"}));
  EXPECT_EQ(FieldKeys([&o](OptionsVisitor& v) { Fields(v, o); }), keys);
  // The differentiator's help names every registered differentiator.
  for (const std::string& name : KnownDifferentiatorNames()) {
    EXPECT_NE(std::string(fields[0].help).find(name), std::string::npos) << name;
  }
}

}  // namespace
}  // namespace hosmid
