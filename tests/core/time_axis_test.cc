// The time axis as logged (core/time_axis.h): uniform stamps kept bit for bit, rounded
// stamps (%.6f, integer µs, %.9g) put back on their exact grid, jitter kept, missed
// samples bridged and marked, gaps split into pieces of one log, time running backwards
// an error with its row. The rotor's h (core/rotor_momentum.h).

#include "core/time_axis.h"

#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/rotor_momentum.h"

namespace hosmid {
namespace {

using ::testing::HasSubstr;

constexpr double kRate = 3000.0;

double Theta(double t) { return 1e-3 * std::sin(7.0 * t) + 2e-4 * std::cos(31.0 * t); }
double Psi(double t) { return -2e-3 * std::cos(5.0 * t); }

// n samples at `rate` from t0, the stamps given by `stamp(k)`, smooth angles, a torque
// that changes at every row (so that a held torque is seen).
template <typename Stamp>
Recording Record(std::size_t n, Stamp stamp) {
  Recording r;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = stamp(k);
    r.t.push_back(t);
    r.theta.push_back(Theta(t));
    r.psi.push_back(Psi(t));
    r.tau1.push_back(1e-3 * static_cast<double>(k));
    r.tau2.push_back(-2e-3 * static_cast<double>(k));
  }
  return r;
}

double Exact(std::size_t k) { return 0.25 + static_cast<double>(k) / kRate; }

// The stamp as printf would print it and a reader read it back.
double Printed(const char* format, double t) {
  return std::stod(fmt::format(fmt::runtime(format), t));
}

TEST(TimeAxisTest, UniformStampsAreKeptBitForBit) {
  const Recording r = Record(3000, Exact);
  const std::vector<RecordPiece> pieces = PiecesOfLog(r, "exact.csv");
  ASSERT_EQ(pieces.size(), 1u);
  EXPECT_EQ(pieces[0].recording.t, r.t);
  EXPECT_EQ(pieces[0].name, "exact.csv");
  EXPECT_TRUE(pieces[0].inserted.empty());
  const TimeAxisReport& a = pieces[0].time_axis;
  EXPECT_EQ(a.stamps, TimeStamps::kUniform);
  EXPECT_FALSE(a.Remarkable());
  EXPECT_NEAR(a.nominal_step_s, 1.0 / kRate, 1e-15);
  EXPECT_EQ(a.bridged_samples, 0u);
  EXPECT_EQ(a.pieces, 1u);
}

// %.6f at 3 kHz: steps 0.000333 / 0.000334 — the most common way to write a log.
TEST(TimeAxisTest, SixDecimalStampsAreRoundedAndReplacedByTheExactGrid) {
  for (const char* format : {"{:.6f}", "{:.9g}", "{:.7f}"}) {
    const Recording r = Record(30001, [&](std::size_t k) { return Printed(format, Exact(k)); });
    const std::vector<RecordPiece> pieces = PiecesOfLog(r, "rounded.csv");
    ASSERT_EQ(pieces.size(), 1u) << format;
    const TimeAxisReport& a = pieces[0].time_axis;
    EXPECT_EQ(a.stamps, TimeStamps::kRounded) << format;
    EXPECT_TRUE(a.rounded());
    EXPECT_EQ(a.jitter_rms_s, 0.0);
    double worst = 0.0;
    for (std::size_t k = 0; k < r.size(); ++k) worst = std::max(worst, std::abs(pieces[0].recording.t[k] - Exact(k)));
    EXPECT_LT(worst, 1e-9) << format;  // the printed stamps were off by up to 5e-7 s
    EXPECT_EQ(pieces[0].recording.theta, r.theta);
  }
  const Recording six = Record(100, [](std::size_t k) { return Printed("{:.6f}", Exact(k)); });
  EXPECT_DOUBLE_EQ(PiecesOfLog(six, "").front().time_axis.resolution_s, 1e-6);
  EXPECT_THAT(PiecesOfLog(six, "").front().time_axis.Describe(),
              HasSubstr("stamps rounded to 1e-06 s: replaced by the exact grid"));
}

TEST(TimeAxisTest, IntegerMicrosecondStampsThroughTheColumnMapAreRounded) {
  std::string text;
  for (std::size_t k = 0; k < 3000; ++k) {
    text += fmt::format("{:.6f}\t{}\t{}\t0.5\t0.25\n", std::round(1e6 * Exact(k) + 321766160.0), Theta(Exact(k)),
                        Psi(Exact(k)));
  }
  std::istringstream in(text);
  const Recording r = ParseRecordingCsv(in, "us.txt", ColumnMap::Parse("t=0:us,theta=1,psi=2,tau1=3,tau2=4"));
  const std::vector<RecordPiece> pieces = PiecesOfLog(r, "us.txt");
  EXPECT_EQ(pieces[0].time_axis.stamps, TimeStamps::kRounded);
  EXPECT_DOUBLE_EQ(pieces[0].time_axis.resolution_s, 1e-6);
  for (std::size_t k = 1; k < r.size(); ++k) {
    EXPECT_NEAR(pieces[0].recording.t[k] - pieces[0].recording.t[k - 1], 1.0 / kRate, 1e-12);
  }
}

TEST(TimeAxisTest, JitteredStampsAreKeptAsLoggedAndTheirRmsReported) {
  std::mt19937_64 generator(3);
  std::uniform_real_distribution<double> jitter(-0.025, 0.025);  // steps within ±5 % of T
  const double step = 0.02;
  std::vector<double> e(2000);
  for (double& x : e) x = jitter(generator) * step;
  const Recording r = Record(e.size(), [&](std::size_t k) { return 10.0 + step * static_cast<double>(k) + e[k]; });
  const std::vector<RecordPiece> pieces = PiecesOfLog(r, "jitter.csv");
  ASSERT_EQ(pieces.size(), 1u);
  const TimeAxisReport& a = pieces[0].time_axis;
  EXPECT_EQ(a.stamps, TimeStamps::kJittered);
  EXPECT_EQ(pieces[0].recording.t, r.t);
  double sum = 0.0;
  for (std::size_t k = 1; k < r.size(); ++k) sum += std::pow(r.t[k] - r.t[k - 1] - a.nominal_step_s, 2);
  EXPECT_DOUBLE_EQ(a.jitter_rms_s, std::sqrt(sum / static_cast<double>(r.size() - 1)));
  EXPECT_NEAR(a.jitter_rms_s, step * 0.05 / std::sqrt(6.0), 0.1 * a.jitter_rms_s);  // two uniform stamps' difference
  EXPECT_LE(a.max_jitter_s, 0.06 * step);
  EXPECT_NEAR(a.nominal_step_s, step, 0.01 * step);
  EXPECT_THAT(a.Describe(), HasSubstr("stamps jittered (RMS"));
  EXPECT_THAT(a.ToJson(), HasSubstr("\"stamps\":\"jittered\""));
}

TEST(TimeAxisTest, MissedSamplesAreBridgedMarkedAndHoldTheTorqueOfTheRowBefore) {
  // Rows 100 (one sample), 500–501 (two) and 900–903 (four: a step of 5 T) not logged.
  std::vector<std::size_t> kept;
  for (std::size_t k = 0; k < 1200; ++k) {
    if (k != 100 && k != 500 && k != 501 && (k < 900 || k > 903)) kept.push_back(k);
  }
  for (const bool rounded : {false, true}) {
    Recording r = Record(kept.size(), [&](std::size_t i) { return Exact(kept[i]); });
    if (rounded) {
      for (double& t : r.t) t = Printed("{:.6f}", t);  // the angles of the exact instants, the stamps printed
    }
    const std::vector<RecordPiece> pieces = PiecesOfLog(r, "missed.csv");
    ASSERT_EQ(pieces.size(), 1u);
    const RecordPiece& p = pieces[0];
    EXPECT_EQ(p.time_axis.stamps, rounded ? TimeStamps::kRounded : TimeStamps::kUniform);
    EXPECT_EQ(p.time_axis.bridged_steps, 3u);
    EXPECT_EQ(p.time_axis.bridged_samples, 7u);
    EXPECT_THAT(p.time_axis.Describe(), HasSubstr("7 missed samples bridged"));
    ASSERT_EQ(p.recording.size(), 1200u);
    ASSERT_EQ(p.inserted.size(), 1200u);
    for (std::size_t k = 0; k < 1200; ++k) {
      const bool missing = k == 100 || k == 500 || k == 501 || (k >= 900 && k <= 903);
      EXPECT_EQ(p.inserted[k] != 0, missing) << k;
      EXPECT_NEAR(p.recording.t[k], Exact(k), 1e-9) << k;
      // The cubic through the four nearest logged samples; the held torque of the row before.
      EXPECT_NEAR(p.recording.theta[k], Theta(Exact(k)), missing ? 1e-9 : 1e-15) << k;
      EXPECT_NEAR(p.recording.psi[k], Psi(Exact(k)), missing ? 1e-9 : 1e-15) << k;
      if (missing) {
        EXPECT_EQ(p.recording.tau1[k], p.recording.tau1[k - 1]) << k;
      }
    }
    const std::vector<RecordPiece> kept_long = PiecesOfLog(r, "missed.csv", {.insert_missed_samples = false});
    EXPECT_EQ(kept_long[0].recording.size(), r.size());
    EXPECT_TRUE(kept_long[0].inserted.empty());
    EXPECT_EQ(kept_long[0].time_axis.bridged_samples, 7u);
  }
}

TEST(TimeAxisTest, AGapSplitsTheLogIntoPiecesOfOneLogAndShortPiecesAreLeftOut) {
  // Rows 0–599, then a step of 21 T, then 600 more rows, a gap of 6 T and 50 rows.
  std::vector<double> stamps;
  for (std::size_t k = 0; k < 600; ++k) stamps.push_back(Exact(k));
  for (std::size_t k = 620; k < 1220; ++k) stamps.push_back(Exact(k));
  for (std::size_t k = 1225; k < 1275; ++k) stamps.push_back(Exact(k));
  const Recording r = Record(stamps.size(), [&](std::size_t k) { return stamps[k]; });
  const std::vector<RecordPiece> pieces = PiecesOfLog(r, "gap.csv");
  ASSERT_EQ(pieces.size(), 2u);
  EXPECT_EQ(pieces[0].name, "gap.csv (rows 1-600)");
  EXPECT_EQ(pieces[1].name, "gap.csv (rows 601-1200)");
  for (const RecordPiece& p : pieces) {
    EXPECT_EQ(p.log, "gap.csv");
    EXPECT_EQ(p.recording.size(), 600u);
    EXPECT_EQ(p.time_axis.gaps, 2u);
    EXPECT_EQ(p.time_axis.pieces, 2u);
    EXPECT_EQ(p.time_axis.dropped_pieces, 1u);
    EXPECT_EQ(p.time_axis.dropped_rows, 50u);
  }
  EXPECT_EQ(pieces[1].recording.t.front(), Exact(620));
  EXPECT_EQ(pieces[1].recording.tau1.front(), r.tau1[600]);
  ASSERT_EQ(pieces[0].time_axis.notes.size(), 3u);
  EXPECT_THAT(pieces[0].time_axis.notes[0], HasSubstr("gap of 0.007 s (21 T) after row 600"));
  EXPECT_THAT(pieces[0].time_axis.notes[2], HasSubstr("rows 1201-1250 (50 samples) left out: too short"));
  // A step of 5.4 T is bridged, one of 5.6 T is a gap.
  const Recording bridged = Record(300, [](std::size_t k) { return Exact(k) + (k >= 150 ? 4.4 / kRate : 0.0); });
  EXPECT_EQ(PiecesOfLog(bridged, "").size(), 1u);
  const Recording split = Record(300, [](std::size_t k) { return Exact(k) + (k >= 150 ? 4.6 / kRate : 0.0); });
  EXPECT_EQ(PiecesOfLog(split, "", {.min_piece_samples = 10}).size(), 2u);
  // Only short pieces: the longest (the first of equal ones) stays.
  const std::vector<RecordPiece> short_pieces = PiecesOfLog(split, "", {.min_piece_samples = 200});
  ASSERT_EQ(short_pieces.size(), 1u);
  EXPECT_EQ(short_pieces[0].first_row, 1u);
  EXPECT_EQ(short_pieces[0].recording.size(), 150u);
  EXPECT_EQ(LongestPiece(r, "gap.csv").first_row, 1u);
}

TEST(TimeAxisTest, TimeRunningBackwardsOrStandingStillIsAnErrorNamingTheRow) {
  Recording r = Record(100, Exact);
  r.t[40] = r.t[38];
  try {
    PiecesOfLog(r, "bad.csv");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("row 41: time is not strictly increasing: it runs backwards"));
  }
  r.t[40] = r.t[39];
  EXPECT_THROW(
      {
        try {
          PiecesOfLog(r, "bad.csv");
        } catch (const std::invalid_argument& e) {
          EXPECT_THAT(e.what(), HasSubstr("row 41: time is not strictly increasing: it stands still"));
          throw;
        }
      },
      std::invalid_argument);
}

TEST(TimeAxisTest, StampQuantumIsThePrintedResolution) {
  EXPECT_DOUBLE_EQ(StampQuantum(0.000334), 1e-6);
  EXPECT_DOUBLE_EQ(StampQuantum(321.807063), 1e-6);
  EXPECT_DOUBLE_EQ(StampQuantum(0.5), 0.1);
  EXPECT_DOUBLE_EQ(StampQuantum(1.23456789), 1e-8);
  EXPECT_DOUBLE_EQ(StampQuantum(-2.5e-3), 1e-4);
  EXPECT_EQ(StampQuantum(1.0 / 3.0), 0.0);  // all 17 digits
  EXPECT_TRUE(std::isinf(StampQuantum(0.0)));
}

TEST(RotorMomentumTest, TheRunningSpeedAfterTheSpinUpGivesH) {
  Recording r = Record(1000, [](std::size_t k) { return 0.02 * static_cast<double>(k); });
  for (std::size_t k = 0; k < r.size(); ++k) {
    const double rpm = k < 100 ? 2.0 * static_cast<double>(k) + 0.5 : 199.0 + static_cast<double>(k % 3);
    r.rotor_speed_rad_s.push_back(rpm * 2.0 * std::numbers::pi / 60.0);
  }
  std::vector<Recording> records = {r};
  const RotorMomentum m = LeaveOutSpinUp(&records, 5.54e-3);
  EXPECT_EQ(m.spin_up_rows, (std::vector<std::size_t>{95}));  // 190.5 rpm: within 5 % of 200
  EXPECT_DOUBLE_EQ(m.spin_up_end_s[0], 0.02 * 95.0);
  EXPECT_NEAR(m.speed_rad_s, 200.0 * 2.0 * std::numbers::pi / 60.0, 0.02);
  EXPECT_NEAR(m.h, 0.116, 0.0005);
  EXPECT_EQ(records[0].size(), 905u);
  EXPECT_EQ(records[0].t.front(), r.t[95]);
  EXPECT_THAT(m.Describe(), HasSubstr("N·m·s, fixed; spin-up left out: 95 rows"));
  const std::vector<Recording> without = {Record(10, Exact)};
  EXPECT_THAT([&] { MeasureRotorMomentum(without, 1.0); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("map a rotor column, e.g. 'rotor=7:rpm'")));
  Recording backwards = r;
  for (double& w : backwards.rotor_speed_rad_s) w = -w;
  EXPECT_THAT([&] { MeasureRotorMomentum(std::vector<Recording>{backwards}, 1.0); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("does not spin forward")));
  EXPECT_THROW(MeasureRotorMomentum(records, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace hosmid
