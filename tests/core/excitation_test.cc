#include "core/excitation.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/parameters.h"

namespace hosmid {
namespace {

using ::testing::HasSubstr;

TEST(ExcitationTest, UniformTimeGridIncludesBothEnds) {
  const std::vector<double> t = UniformTimeGrid(10.0, 3000.0);
  ASSERT_EQ(t.size(), 30001u);
  EXPECT_EQ(t.front(), 0.0);
  EXPECT_DOUBLE_EQ(t.back(), 10.0);
  const std::vector<double> shifted = UniformTimeGrid(1.0, 2000.0, 3.7);
  ASSERT_EQ(shifted.size(), 2001u);
  EXPECT_EQ(shifted.front(), 3.7);
  EXPECT_NEAR(shifted[1] - shifted[0], 1.0 / 2000.0, 1e-15);
  EXPECT_DOUBLE_EQ(shifted.back(), 4.7);
}

TEST(ExcitationTest, UniformTimeGridRejectsBadArguments) {
  EXPECT_THROW(UniformTimeGrid(-1.0, 3000.0), std::invalid_argument);
  EXPECT_THROW(UniformTimeGrid(1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(UniformTimeGrid(1.0, std::nan("")), std::invalid_argument);
  EXPECT_THROW(UniformTimeGrid(1e-5, 3000.0), std::invalid_argument);  // < one sample
}

// docs/conventions.md §4: three sines per channel, faded in over 0.5 s with a raised cosine.
TEST(ExcitationTest, MultisineIsFadedInThenTheSpecSum) {
  const std::vector<double> t = UniformTimeGrid(3.0, 3000.0, 2.0);
  const TorqueProfile u = MultisineExcitation(t);
  EXPECT_EQ(u.t, t);
  EXPECT_EQ(u.tau1[0], 0.0);
  EXPECT_EQ(u.tau2[0], 0.0);
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  for (std::size_t k : {1500u, 4000u, 9000u}) {  // 0.5 s, 1.33 s, 3 s after the start
    const double s = t[k] - t[0];
    EXPECT_NEAR(u.tau1[k],
                5e-3 * std::sin(kTwoPi * 0.31 * s + 0.3) + 3e-3 * std::sin(kTwoPi * 1.13 * s + 1) +
                    2e-3 * std::sin(kTwoPi * 2.71 * s + 2),
                1e-15);
    EXPECT_NEAR(u.tau2[k],
                5e-3 * std::sin(kTwoPi * 0.23 * s + 0.5) +
                    3e-3 * std::sin(kTwoPi * 1.57 * s + 1.5) +
                    2e-3 * std::sin(kTwoPi * 2.93 * s + 2.5),
                1e-15);
  }
  // Half way through the fade the envelope is one half.
  const std::size_t mid = 750;
  const double s = t[mid] - t[0];
  const double full = 5e-3 * std::sin(kTwoPi * 0.31 * s + 0.3) +
                      3e-3 * std::sin(kTwoPi * 1.13 * s + 1) + 2e-3 * std::sin(kTwoPi * 2.71 * s + 2);
  EXPECT_NEAR(u.tau1[mid], 0.5 * full, 1e-15);
  // The fade is smooth: no sample-to-sample jump larger than 1e-4 N·m.
  for (std::size_t k = 1; k < t.size(); ++k) ASSERT_LT(std::abs(u.tau1[k] - u.tau1[k - 1]), 1e-4);
}

TEST(ExcitationTest, PulsesAreRectangularAndSmall) {
  const TorqueProfile u = PulseExcitation(UniformTimeGrid(6.0, 1000.0));
  EXPECT_EQ(u.tau1[499], 0.0);
  EXPECT_EQ(u.tau1[500], 5e-3);
  EXPECT_EQ(u.tau1[799], 5e-3);
  EXPECT_EQ(u.tau1[800], 0.0);
  EXPECT_EQ(u.tau2[1200], 5e-3);
  EXPECT_EQ(u.tau1[6000], 2e-3);
  EXPECT_EQ(u.tau2[6000], -2e-3);
  for (std::size_t k = 0; k < u.size(); ++k) {
    ASSERT_LE(std::abs(u.tau1[k]), 5e-3);
    ASSERT_LE(std::abs(u.tau2[k]), 5e-3);
  }
}

// The large-deflection torques: inverse dynamics along the path; after 1.5 s only the
// springs hold the gimbals at +20° and −20°. (That the gyroscope follows the path is
// tested with the simulator, tests/solvers/simulator_test.cc.)
TEST(ExcitationTest, LargeDeflectionHoldsTwentyDegreesWithTheSprings) {
  const Parameters p = Parameters::Paper();
  const TorqueProfile u = LargeDeflectionExcitation(UniformTimeGrid(2.0, 3000.0), p);
  const double degree = std::numbers::pi / 180.0;
  EXPECT_NEAR(u.tau1.back(), p.k1 * 20.0 * degree, 1e-15);
  EXPECT_NEAR(u.tau2.back(), -p.k3 * 20.0 * degree, 1e-15);
  double peak = 0.0;
  for (double v : u.tau1) peak = std::max(peak, std::abs(v));
  EXPECT_GT(peak, 0.05);  // the gyroscopic torque h ψ̇ dominates during the move
  EXPECT_LT(peak, 1.0);
}

TEST(ExcitationTest, MakeExcitationByNameListsTheKnownNames) {
  const Parameters p = Parameters::Paper();
  const std::vector<double> t = UniformTimeGrid(0.1, 1000.0);
  for (const std::string& name : KnownExcitationNames()) {
    EXPECT_EQ(MakeExcitation(name, t, p).size(), t.size()) << name;
  }
  try {
    MakeExcitation("chirp", t, p);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("unknown excitation 'chirp'"));
    EXPECT_THAT(e.what(), HasSubstr("multisine, pulses, large-deflection"));
  }
}

TEST(ExcitationTest, FromRecordingTakesTheGridAndTorques) {
  Recording r;
  r.t = {1.0, 2.0};
  r.theta = {0.0, 0.1};
  r.psi = {0.0, 0.2};
  r.tau1 = {0.3, 0.4};
  r.tau2 = {0.5, 0.6};
  const TorqueProfile u = ExcitationFromRecording(r);
  EXPECT_EQ(u.t, r.t);
  EXPECT_EQ(u.tau1, r.tau1);
  EXPECT_EQ(u.tau2, r.tau2);
}

}  // namespace
}  // namespace hosmid
