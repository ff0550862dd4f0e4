// The front ends' differentiator request (estimators/differentiator_request.h): the
// commands' defaults, identify's explicit choice over its default mode offline,
// differentiate's default auto giving way to levant, and the given fields they count.

#include "estimators/differentiator_request.h"

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "core/differentiator.h"

namespace hosmid {
namespace {

DifferentiatorOptions Auto() { return DefaultDifferentiateDifferentiatorOptions(); }

TEST(DefaultDifferentiatorGivesWayTest, AnOrderForwardBackwardOrAHosmSettingAskForLevant) {
  EXPECT_EQ(Auto().kind, DifferentiatorKind::kAuto);
  EXPECT_EQ(Auto().order, OrderPolicy{AutomaticOrder{}});
  EXPECT_EQ(DefaultDifferentiatorGivesWay(Auto(), false).kind, DifferentiatorKind::kAuto);
  EXPECT_EQ(DefaultDifferentiatorGivesWay(Auto(), true).kind, DifferentiatorKind::kLevant);
  DifferentiatorOptions o = Auto();
  o.order = FixedOrder{4};
  EXPECT_EQ(DefaultDifferentiatorGivesWay(o, false).kind, DifferentiatorKind::kLevant);
  o.order = BestOrder{};
  EXPECT_EQ(DefaultDifferentiatorGivesWay(o, false).kind, DifferentiatorKind::kLevant);
  o = Auto();
  o.mode = DifferentiationMode::kForwardBackward;
  EXPECT_EQ(DefaultDifferentiatorGivesWay(o, false).kind, DifferentiatorKind::kLevant);
  o.mode = DifferentiationMode::kOffline;
  EXPECT_EQ(DefaultDifferentiatorGivesWay(o, false).kind, DifferentiatorKind::kAuto);
  o = Auto();
  o.kind = DifferentiatorKind::kKalman;  // a named differentiator is never replaced
  EXPECT_EQ(DefaultDifferentiatorGivesWay(o, true).kind, DifferentiatorKind::kKalman);
}

// identify's default is mode offline with the automatic order; a differentiator or an
// order named without a mode selects that differentiator (forward-backward for HOSM,
// so --order 4 is identify's earlier default), an explicit mode is kept.
TEST(DefaultIdentifyDifferentiatorTest, OfflineUnlessADifferentiatorOrAnOrderIsNamed) {
  const DifferentiatorOptions d = DefaultIdentifyDifferentiatorOptions();
  EXPECT_EQ(d.mode, DifferentiationMode::kOffline);
  EXPECT_EQ(d.order, OrderPolicy{AutomaticOrder{}});
  EXPECT_NO_THROW(d.Validate());
  EXPECT_EQ(WithExplicitDifferentiatorChoice(d, false, false), d);
  DifferentiatorOptions order4 = d;
  order4.order = FixedOrder{4};
  DifferentiatorOptions earlier;  // identify's default before offline
  earlier.order = FixedOrder{4};
  earlier.mode = DifferentiationMode::kForwardBackward;
  EXPECT_EQ(WithExplicitDifferentiatorChoice(order4, true, false), earlier);
  for (const char* name : {"savitzky-golay", "central-difference", "rts-smoother"}) {
    DifferentiatorOptions named = d;
    named.kind = DifferentiatorKindFromString(name);
    const DifferentiatorOptions chosen = WithExplicitDifferentiatorChoice(named, true, false);
    EXPECT_EQ(chosen.mode, DifferentiationMode::kCausal) << name;
    EXPECT_EQ(ToString(chosen.kind), name);
    EXPECT_NO_THROW(MakeDifferentiator(chosen)) << name;
  }
  DifferentiatorOptions filtering = d;
  filtering.kind = DifferentiatorKind::kFiltering;
  EXPECT_EQ(WithExplicitDifferentiatorChoice(filtering, true, false).mode,
            DifferentiationMode::kForwardBackward);
  // An explicit mode wins, offline included.
  EXPECT_EQ(WithExplicitDifferentiatorChoice(order4, true, true), order4);
  DifferentiatorOptions causal = order4;
  causal.mode = DifferentiationMode::kCausal;
  EXPECT_EQ(WithExplicitDifferentiatorChoice(causal, true, true), causal);
}

// The HOSM settings the give-way rule counts are the order, the fields of HosmOptions and
// the filtering order: the CLI's and Python's own lists before the request module, read
// from Fields().
TEST(DifferentiatorRequestTest, TheHosmSettingsAreTheOrderTheHosmFieldsAndTheFilteringOrder) {
  for (const char* key : {"order", "discretization", "lipschitz", "lipschitz_safety",
                          "refine_lipschitz", "lipschitz_profile", "filtering_order", "gains",
                          "user_gains"}) {
    EXPECT_TRUE(NamesHosmSetting({Auto(), {key}})) << key;
  }
  for (const char* key : {"differentiator", "mode", "sg_window", "sg_order",
                          "process_noise_factor", "skip"}) {
    EXPECT_FALSE(NamesHosmSetting({Auto(), {key}})) << key;
  }
}

TEST(DifferentiatorRequestTest, DifferentiateGivesWayOnlyWithoutADifferentiatorAndValidates) {
  DifferentiatorRequest request{Auto(), {}};
  EXPECT_EQ(DifferentiateOptionsFor(request).kind, DifferentiatorKind::kAuto);
  request.options.hosm.discretization = Discretization::kEuler;
  request.given = {"discretization"};
  EXPECT_EQ(DifferentiateOptionsFor(request).kind, DifferentiatorKind::kLevant);
  request.given.insert("differentiator");  // auto named: kept
  EXPECT_EQ(DifferentiateOptionsFor(request).kind, DifferentiatorKind::kAuto);
  request = {Auto(), {"order", "differentiator"}};
  request.options.order = FixedOrder{3};
  try {
    DifferentiateOptionsFor(request);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("auto chooses its own order"), std::string::npos) << e.what();
  }
}

// identify: order best alone leaves the default mode offline for forward-backward (the
// combination best + offline is rejected only when the mode is given).
TEST(DifferentiatorRequestTest, IdentifyOrderBestSelectsForwardBackward) {
  DifferentiatorRequest request{DefaultIdentifyDifferentiatorOptions(), {"order"}};
  request.options.order = BestOrder{};
  const DifferentiatorOptions chosen = IdentifyOptionsFor(request);
  EXPECT_EQ(chosen.mode, DifferentiationMode::kForwardBackward);
  EXPECT_EQ(chosen.order, OrderPolicy{BestOrder{}});
  request.given.insert("mode");
  EXPECT_THROW(IdentifyOptionsFor(request), std::invalid_argument);
}

}  // namespace
}  // namespace hosmid
