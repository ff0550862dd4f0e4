// The column map (core/column_map.h) and the CSV reader under it (core/recording.h): every
// unit, sign, scale and separator; headers by name and files without one; each bad map
// is one clear message.

#include "core/column_map.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/recording.h"

namespace hosmid {
namespace {

using ::testing::HasSubstr;

constexpr double kPi = std::numbers::pi;

Recording Parse(const std::string& text, const std::string& columns = "", bool torques_only = false) {
  std::istringstream in(text);
  const ColumnMap map = ColumnMap::Parse(columns);
  return torques_only ? ParseTorqueCsv(in, "log.txt", map) : ParseRecordingCsv(in, "log.txt", map);
}

// The message of the std::invalid_argument of parsing `columns`, or of reading `text` with it.
std::string Error(const std::string& columns, const std::string& text = "") {
  try {
    if (text.empty()) {
      ColumnMap::Parse(columns);
    } else {
      Parse(text, columns);
    }
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(ColumnMapTest, EveryUnitSignAndScaleConvertsToSi) {
  const ColumnMap map = ColumnMap::Parse(
      " t=11:us , theta=4:deg,psi=-2:counts:4096,tau1=10:V*0.030272,tau2=-9:A*0.5,rotor=7:rpm");
  ASSERT_TRUE(map.source(RecordColumn::kTime));
  EXPECT_EQ(map.source(RecordColumn::kTime)->index, 11u);
  EXPECT_DOUBLE_EQ(map.source(RecordColumn::kTime)->ToSi(321807063.0), 321.807063);
  EXPECT_EQ(map.source(RecordColumn::kTime)->ToSi(334.0), 334.0 / 1e6);  // divided: the decimal stays decimal
  EXPECT_DOUBLE_EQ(map.source(RecordColumn::kTheta)->ToSi(90.0), kPi / 2.0);
  EXPECT_DOUBLE_EQ(map.source(RecordColumn::kPsi)->ToSi(1024.0), -kPi / 2.0);
  EXPECT_DOUBLE_EQ(map.source(RecordColumn::kTau1)->ToSi(2.0), 0.060544);
  EXPECT_DOUBLE_EQ(map.source(RecordColumn::kTau2)->ToSi(2.0), -1.0);
  EXPECT_DOUBLE_EQ(map.source(RecordColumn::kRotor)->ToSi(60.0), 2.0 * kPi);
  const ColumnMap si = ColumnMap::Parse("t=time:ms*2,theta=a:rad,psi=b,tau1=c:Nm,tau2=d:N\u00b7m*-3,rotor=e:rad/s");
  EXPECT_EQ(si.source(RecordColumn::kTime)->name, "time");
  EXPECT_DOUBLE_EQ(si.source(RecordColumn::kTime)->ToSi(5.0), 0.01);
  EXPECT_EQ(si.source(RecordColumn::kPsi)->ToSi(0.25), 0.25);
  EXPECT_EQ(si.source(RecordColumn::kTau1)->ToSi(0.25), 0.25);
  EXPECT_EQ(si.source(RecordColumn::kTau2)->ToSi(0.25), -0.75);
  EXPECT_EQ(si.source(RecordColumn::kRotor)->ToSi(3.0), 3.0);
  EXPECT_EQ(ColumnMap::Parse("tau1=4:N.m").source(RecordColumn::kTau1)->factor, 1.0);
  EXPECT_TRUE(ColumnMap::Parse("").empty());
  EXPECT_FALSE(ColumnMap::Parse("theta=1").source(RecordColumn::kPsi));
}

TEST(ColumnMapTest, EachBadMapIsOneClearMessage) {
  EXPECT_EQ(Error("thta=4"), "column map entry 'thta=4': unknown key 'thta' (known: t, theta, psi, tau1, tau2, rotor)");
  EXPECT_THAT(Error("theta=4:dg"), HasSubstr("unknown unit 'dg' for theta (known: rad, deg, counts:N)"));
  EXPECT_THAT(Error("t=0:min"), HasSubstr("unknown unit 'min' for t (known: s, ms, us)"));
  EXPECT_THAT(Error("tau1=3:kg"), HasSubstr("unknown unit 'kg' for tau1"));
  EXPECT_THAT(Error("rotor=3:hz"), HasSubstr("unknown unit 'hz' for rotor (known: rad/s, rpm)"));
  EXPECT_THAT(Error("tau1=10:V"),
              HasSubstr("'tau1=10:V': a torque in V needs its torque constant as a scale, N\u00b7m per V"));
  EXPECT_THAT(Error("tau2=9:A"), HasSubstr("A needs its torque constant as a scale"));
  EXPECT_THAT(Error("t=-11:us"), HasSubstr("t takes no sign"));
  EXPECT_THAT(Error("tau1=10:V*x"), HasSubstr("scale 'x' is not a finite nonzero number"));
  EXPECT_THAT(Error("tau1=10:V*0"), HasSubstr("scale '0' is not a finite nonzero number"));
  EXPECT_THAT(Error("theta=4:counts:"), HasSubstr("counts:N needs N"));
  EXPECT_THAT(Error("theta=4:counts:-5"), HasSubstr("counts:N needs N"));
  EXPECT_THAT(Error("theta=4,theta=5"), HasSubstr("'theta=5': theta is mapped twice (also 'theta=4')"));
  EXPECT_THAT(Error("theta=4,,psi=2"), HasSubstr("an empty entry"));
  EXPECT_THAT(Error("theta"), HasSubstr("'theta': expected KEY=SOURCE[:UNIT][*SCALE]"));
  EXPECT_THAT(Error("theta=:deg"), HasSubstr("no column"));
  EXPECT_THAT(Error("theta=4:"), HasSubstr("empty unit"));
  EXPECT_THAT(Error("theta=99999999999999999999999"), HasSubstr("too large"));
  for (const char* map : {"thta=4", "theta=4:dg", "tau1=10:V"}) {
    EXPECT_EQ(Error(map).find('\n'), std::string::npos) << map;
  }
}

TEST(ColumnMapTest, SeparatorsAreDetectedFromTheFirstLine) {
  EXPECT_EQ(DetectSeparator("t,theta;x\tq"), Separator::kComma);
  EXPECT_EQ(DetectSeparator("t\ttheta;x"), Separator::kTab);
  EXPECT_EQ(DetectSeparator("t;theta x"), Separator::kSemicolon);
  EXPECT_EQ(DetectSeparator("  t  theta"), Separator::kWhitespace);
  EXPECT_EQ(SplitCells("  1.5 \t 2   -3 \r", Separator::kWhitespace), (std::vector<std::string>{"1.5", "2", "-3"}));
  EXPECT_EQ(SplitCells("1\t\t3\t", Separator::kTab), (std::vector<std::string>{"1", "", "3", ""}));
  EXPECT_EQ(SplitCells("1; \"2\" ;3", Separator::kSemicolon), (std::vector<std::string>{"1", "2", "3"}));
}

// The same three samples in each layout: degrees, µs, volts, signs.
TEST(ColumnMapTest, EverySeparatorWithoutAHeaderReadsTheSameRecord) {
  const std::string map = "t=3:us,theta=0:deg,psi=-1:deg,tau1=2:V*0.5,tau2=4";
  const std::vector<std::string> rows = {"180 90 1 0 0.25", "-180 45 -2 1000 0.5", "0 0 3 2000 -1"};
  for (const char separator : {',', '\t', ';', ' '}) {
    std::string text;
    for (std::string row : rows) {
      for (char& c : row) c = c == ' ' ? separator : c;
      text += (separator == ' ' ? "   " : "") + row + "\n";
    }
    const Recording r = Parse(text, map);
    EXPECT_EQ(r.t, (std::vector<double>{0.0, 0.001, 0.002})) << separator;
    EXPECT_DOUBLE_EQ(r.theta[0], kPi);
    EXPECT_DOUBLE_EQ(r.theta[1], -kPi);
    EXPECT_DOUBLE_EQ(r.psi[0], -kPi / 2.0);
    EXPECT_DOUBLE_EQ(r.psi[1], -kPi / 4.0);
    EXPECT_EQ(r.tau1, (std::vector<double>{0.5, -1.0, 1.5}));
    EXPECT_EQ(r.tau2, (std::vector<double>{0.25, 0.5, -1.0}));
    EXPECT_TRUE(r.extra.empty());
    EXPECT_TRUE(r.rotor_speed_rad_s.empty());
  }
}

TEST(ColumnMapTest, UnusedColumnsAreKeptAndTheRotorColumnToo) {
  const Recording r =
      Parse("0\t1\t2\t3\t4\t200\tx\n0.5\t1\t2\t3\t4\t210\ty\n", "t=0,theta=1,psi=2,tau1=3,tau2=4,rotor=5:rpm");
  ASSERT_EQ(r.extra.size(), 2u);
  EXPECT_EQ(r.extra[0].name, "column_5");  // the rotor's logged column stays
  EXPECT_EQ(r.extra[0].cells, (std::vector<std::string>{"200", "210"}));
  EXPECT_EQ(r.extra[1].name, "column_6");
  EXPECT_EQ(r.extra[1].cells, (std::vector<std::string>{"x", "y"}));
  ASSERT_EQ(r.rotor_speed_rad_s.size(), 2u);
  EXPECT_DOUBLE_EQ(r.rotor_speed_rad_s[1], 210.0 * 2.0 * kPi / 60.0);
}

TEST(ColumnMapTest, HeaderNamesAndIndicesMixAndUnmappedColumnsKeepTheirNames) {
  // theta and psi in degrees under other names; t, tau1, tau2 found by their own names.
  const Recording r =
      Parse("t;tau1;tau2;pitch_deg;yaw_deg;theta\n0;1;2;90;-90;7\n1;3;4;180;0;8\n", "theta=pitch_deg:deg,psi=4:deg");
  EXPECT_EQ(r.t, (std::vector<double>{0.0, 1.0}));
  EXPECT_EQ(r.tau2, (std::vector<double>{2.0, 4.0}));
  EXPECT_DOUBLE_EQ(r.theta[1], kPi);
  EXPECT_DOUBLE_EQ(r.psi[0], -kPi / 2.0);
  ASSERT_EQ(r.extra.size(), 1u);
  EXPECT_EQ(r.extra[0].name, "theta_unmapped");  // written back as "theta" it would read as theta
}

TEST(ColumnMapTest, TorqueFilesTakeAMapToo) {
  const Recording u = Parse("5\t0\t2\n6\t0\t4\n", "t=0:ms,tau1=1,tau2=2:V*-0.5", true);
  EXPECT_EQ(u.t, (std::vector<double>{0.005, 0.006}));
  EXPECT_EQ(u.tau2, (std::vector<double>{-1.0, -2.0}));
  EXPECT_EQ(u.theta, (std::vector<double>{0.0, 0.0}));
}

TEST(ColumnMapTest, BadLayoutsGiveOneClearMessageWithTheFile) {
  const std::string numbers = "0\t1\t2\t3\t4\n1\t1\t2\t3\t4\n";
  EXPECT_THAT(Error("", numbers), HasSubstr("log.txt: no header row (the first row is numbers): say which column is "
                                            "which with a column map (--columns, config 'columns', Python columns=)"));
  EXPECT_THAT(Error("t=0,theta=1,psi=2,tau1=3", numbers),
              HasSubstr("log.txt: the file has no header row, so the column map must name tau2"));
  EXPECT_THAT(Error("t=0,theta=1,psi=2,tau1=3,tau2=17", numbers),
              HasSubstr("log.txt: column map entry 'tau2=17': column 17 does not exist (the first row has 5 columns, "
                        "0 to 4)"));
  EXPECT_THAT(Error("t=0,theta=1,psi=2,tau1=3,tau2=torque", numbers),
              HasSubstr("'tau2=torque': the file has no header row (its first row is numbers), so 'torque' must be a "
                        "0-based column index"));
  EXPECT_THAT(Error("t=0,theta=1,psi=1,tau1=3,tau2=4", numbers), HasSubstr("columns theta and psi both read column 1"));
  EXPECT_THAT(Error("theta=angle", "t,theta,psi,tau1,tau2\n0,0,0,0,0\n1,0,0,0,0\n"),
              HasSubstr("'theta=angle': no column 'angle' in the header ('t,theta,psi,tau1,tau2')"));
  EXPECT_THAT(Error("t=0,theta=1,psi=2,tau1=3,tau2=4", "0 1 2 3 4\n1 1 2 x 4\n"),
              HasSubstr("log.txt: row 2: column 'tau1' is not a number ('x')"));
  EXPECT_THAT(Error("t=0,theta=1,psi=2,tau1=3,tau2=4", "0 1 2 3 4\n1 1 2 3\n"),
              HasSubstr("log.txt: row 2: 4 cells, row 1 has 5"));
  EXPECT_THAT(Error("t=0:ms,theta=1,psi=2,tau1=3,tau2=4", "0 1 2 3 4\n2 1 2 3 4\n1 1 2 3 4\n"),
              HasSubstr("log.txt: row 3: time is not strictly increasing: it runs backwards"));
}

TEST(ColumnMapTest, APlainCsvReadsAsItAlwaysHas) {
  // The header's names, SI units, commas: no map, and the map that says the same.
  const std::string text = "t,theta,psi,tau1,tau2,note\n0.1,1e-3,-2e-3,0.5,0.25,a\n0.2,0.30000000000000004,0,0,0,b\n";
  const Recording a = Parse(text);
  const Recording b = Parse(text, "t=t:s,theta=theta:rad,psi=psi,tau1=tau1:Nm,tau2=tau2");
  for (const Recording* r : {&a, &b}) {
    EXPECT_EQ(r->t, (std::vector<double>{0.1, 0.2}));
    EXPECT_EQ(r->theta, (std::vector<double>{1e-3, 0.30000000000000004}));
    ASSERT_EQ(r->extra.size(), 1u);
    EXPECT_EQ(r->extra[0].name, "note");
  }
}

}  // namespace
}  // namespace hosmid
