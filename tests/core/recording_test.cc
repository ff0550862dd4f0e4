#include "core/recording.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/command_line.h"

namespace hosmid {
namespace {

using ::testing::HasSubstr;

std::filesystem::path WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

// The message of the std::invalid_argument thrown by reading `text` as a recording.
std::string ReadError(const std::string& text, bool torques_only = false) {
  const std::filesystem::path dir = testing::ScratchDirectory("recording_error");
  const std::filesystem::path path = WriteText(dir / "bad.csv", text);
  try {
    if (torques_only) {
      ReadTorqueCsv(path);
    } else {
      ReadRecordingCsv(path);
    }
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

Recording SmallRecording(std::size_t n) {
  Recording r;
  for (std::size_t k = 0; k < n; ++k) {
    r.t.push_back(0.5 + static_cast<double>(k) / 3000.0);
    r.theta.push_back(1e-3 * std::sin(0.1 * static_cast<double>(k)));
    r.psi.push_back(-2e-3 * std::cos(0.1 * static_cast<double>(k)));
    r.tau1.push_back(5e-3);
    r.tau2.push_back(-1e-3 * static_cast<double>(k));
  }
  return r;
}

TEST(RecordingCsvTest, RoundTripKeepsEveryDigitAndExtraColumns) {
  std::mt19937_64 generator(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  Recording r = SmallRecording(500);
  for (std::size_t k = 0; k < r.size(); ++k) {
    r.theta[k] = 1e-3 * normal(generator);
    r.psi[k] = std::ldexp(normal(generator), -40);  // tiny values with all 17 digits
    r.tau1[k] = 1e5 * normal(generator);
    r.tau2[k] = normal(generator) / 3.0;
  }
  r.extra.push_back({"temperature", std::vector<std::string>(r.size(), "21.5")});
  r.extra.push_back({"note", std::vector<std::string>(r.size(), "bench A")});
  r.extra[1].cells[17] = "1.00000000000000000001e-300";
  const std::filesystem::path path = testing::ScratchDirectory("roundtrip") / "r.csv";
  WriteRecordingCsv(path, r);
  const Recording q = ReadRecordingCsv(path);
  EXPECT_EQ(q.t, r.t);
  EXPECT_EQ(q.theta, r.theta);
  EXPECT_EQ(q.psi, r.psi);
  EXPECT_EQ(q.tau1, r.tau1);
  EXPECT_EQ(q.tau2, r.tau2);
  ASSERT_EQ(q.extra.size(), 2u);
  EXPECT_EQ(q.extra[0].name, "temperature");
  EXPECT_EQ(q.extra[1].name, "note");
  EXPECT_EQ(q.extra[1].cells, r.extra[1].cells);
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".tmp"));
}

TEST(RecordingCsvTest, ReadsColumnsByNameInAnyOrder) {
  const std::filesystem::path path =
      WriteText(testing::ScratchDirectory("order") / "r.csv",
                "tau2, psi ,t,comment,theta,tau1\r\n"
                "4,2,0.0,first,1,3\r\n"
                "8,6,0.5,\"second\",5,+7\r\n"
                "\n"
                "12,10,1.0,,9,11\r\n");
  const Recording r = ReadRecordingCsv(path);
  EXPECT_EQ(r.t, (std::vector<double>{0.0, 0.5, 1.0}));
  EXPECT_EQ(r.theta, (std::vector<double>{1, 5, 9}));
  EXPECT_EQ(r.psi, (std::vector<double>{2, 6, 10}));
  EXPECT_EQ(r.tau1, (std::vector<double>{3, 7, 11}));
  EXPECT_EQ(r.tau2, (std::vector<double>{4, 8, 12}));
  ASSERT_EQ(r.extra.size(), 1u);
  EXPECT_EQ(r.extra[0].cells, (std::vector<std::string>{"first", "second", ""}));
  EXPECT_DOUBLE_EQ(r.sample_time_s(), 0.5);
}

const char* kHeader = "t,theta,psi,tau1,tau2\n";

TEST(RecordingCsvTest, MissingFileNamesIt) {
  try {
    ReadRecordingCsv("/nonexistent/folder/record.csv");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot open recording '/nonexistent/folder/record.csv'"));
  }
}

TEST(RecordingCsvTest, EachBadInputGivesItsMessageAndRow) {
  EXPECT_THAT(ReadError(""), HasSubstr("empty file"));
  EXPECT_THAT(ReadError("t,theta,tau1,tau2\n0,0,0,0\n1,0,0,0\n"),
              HasSubstr("missing column 'psi'"));
  EXPECT_THAT(ReadError("t,theta,psi,tau1,tau2,theta\n"), HasSubstr("column 'theta' appears twice"));
  EXPECT_THAT(ReadError(std::string(kHeader) + "0,0,0,0,0\n1,abc,0,0,0\n2,0,0,0,0\n"),
              HasSubstr("row 2: column 'theta' is not a number ('abc')"));
  EXPECT_THAT(ReadError(std::string(kHeader) + "0,0,0,0,0\n1,0,0,,0\n"),
              HasSubstr("row 2: column 'tau1' is not a number ('')"));
  EXPECT_THAT(ReadError(std::string(kHeader) + "0,0,0,0,0\n1,0,0,0\n"),
              HasSubstr("row 2: 4 cells, the header has 5"));
  EXPECT_THAT(ReadError(std::string(kHeader) + "0,0,0,0,0\n1,0,0,0,0\n2,0,nan,0,0\n"),
              HasSubstr("row 3: column 'psi' is not finite"));
  EXPECT_THAT(ReadError(std::string(kHeader) + "0,0,0,0,0\n1,0,0,0,-inf\n"),
              HasSubstr("row 2: column 'tau2' is not finite"));
  EXPECT_THAT(ReadError(std::string(kHeader) + "0,0,0,0,0\n1,0,0,0,0\n2,0,0,0,0\n2,0,0,0,0\n"),
              HasSubstr("row 4: time is not strictly increasing"));
  EXPECT_THAT(ReadError(std::string(kHeader) + "0,0,0,0,0\n1,0,0,0,0\n0.5,0,0,0,0\n"),
              HasSubstr("row 3: time is not strictly increasing"));
  EXPECT_THAT(ReadError(std::string(kHeader) + "0,0,0,0,0\n1,0,0,0,0\n0.5,0,0,0,0\n"),
              HasSubstr("row 3: time is not strictly increasing: it runs backwards (t = 0.5 s after 1 s)"));
  EXPECT_THAT(ReadError(std::string(kHeader) + "0,0,0,0,0\n1,0,0,0,0\n1,0,0,0,0\n"),
              HasSubstr("row 3: time is not strictly increasing: it stands still (t = 1 s in rows 2 and 3)"));
  EXPECT_THAT(ReadError(std::string(kHeader) + "0,0,0,0,0\n"),
              HasSubstr("too few samples: 1 (at least 2 needed)"));
  EXPECT_THAT(ReadError(kHeader), HasSubstr("too few samples: 0"));
  // Every message names the file.
  EXPECT_THAT(ReadError(kHeader), HasSubstr("bad.csv: "));
}

// Stamps are taken as logged (docs/conventions.md §5): jitter, missed samples and gaps are
// valid records, core/time_axis.h's to arrange; a plain CSV reads bit for bit.
TEST(RecordingCsvTest, JitterMissedSamplesAndGapsAreValidAsLogged) {
  Recording r = SmallRecording(1000);
  const double dt = 1.0 / 3000.0;
  r.t[500] += 0.3 * dt;
  EXPECT_NO_THROW(r.Validate());
  const std::filesystem::path path = testing::ScratchDirectory("as_logged") / "r.csv";
  WriteRecordingCsv(path, r);
  EXPECT_EQ(ReadRecordingCsv(path).t, r.t);
  const Recording gap = ReadRecordingCsv(
      WriteText(path, std::string(kHeader) + "0,0,0,0,0\n1,0,0,0,0\n2,0,0,0,0\n3,0,0,0,0\n5,0,0,0,0\n60,0,0,0,0\n"));
  EXPECT_EQ(gap.t, (std::vector<double>{0, 1, 2, 3, 5, 60}));
}

TEST(RecordingCsvTest, LongRecordsAtAnyStartTimeAreUniform) {
  Recording r;
  for (std::size_t k = 0; k < 200001; ++k) {
    r.t.push_back(1e4 + static_cast<double>(k) / 2000.0);
    r.theta.push_back(0.0);
    r.psi.push_back(0.0);
    r.tau1.push_back(0.0);
    r.tau2.push_back(0.0);
  }
  EXPECT_NO_THROW(r.Validate());
  const std::filesystem::path path = testing::ScratchDirectory("long") / "r.csv";
  WriteRecordingCsv(path, r);
  EXPECT_EQ(ReadRecordingCsv(path).t, r.t);
}

TEST(RecordingCsvTest, TorqueFilesNeedOnlyTimeAndTorques) {
  const std::filesystem::path path = WriteText(testing::ScratchDirectory("torques") / "u.csv",
                                               "t,tau1,tau2,label\n1,0.5,-0.5,x\n1.25,1,2,y\n");
  const Recording u = ReadTorqueCsv(path);
  EXPECT_EQ(u.t, (std::vector<double>{1.0, 1.25}));
  EXPECT_EQ(u.tau2, (std::vector<double>{-0.5, 2.0}));
  EXPECT_EQ(u.theta, (std::vector<double>{0.0, 0.0}));
  EXPECT_THAT(ReadError("t,tau1\n0,0\n1,0\n", true), HasSubstr("missing column 'tau2'"));
  EXPECT_THAT(ReadError("t,tau1,tau2\n0,0,0\n1,0,x\n", true),
              HasSubstr("row 2: column 'tau2' is not a number ('x')"));
}

TEST(RecordingCsvTest, WriteFailsCleanlyIntoAMissingFolder) {
  EXPECT_THROW(WriteRecordingCsv("/nonexistent/folder/r.csv", SmallRecording(3)),
               std::runtime_error);
  Recording bad = SmallRecording(3);
  bad.theta[1] = std::numeric_limits<double>::quiet_NaN();
  const std::filesystem::path path = testing::ScratchDirectory("write_bad") / "r.csv";
  EXPECT_THROW(WriteRecordingCsv(path, bad), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(RecordingCsvTest, WritesNamedColumns) {
  const std::filesystem::path path = testing::ScratchDirectory("columns") / "c.csv";
  const std::vector<double> a = {1.0, 0.1}, b = {-2.5, 1e-300};
  WriteCsvColumns(path, {"a", "b"}, {&a, &b});
  EXPECT_EQ(testing::ReadText(path), "a,b\n1,-2.5\n0.1,1e-300\n");
  const std::vector<double> short_column = {1.0};
  EXPECT_THROW(WriteCsvColumns(path, {"a", "b"}, {&a, &short_column}), std::invalid_argument);
}

// The stream readers: the same contract, with `name` in the messages.
std::string ParseError(const std::string& text, bool torques_only = false) {
  std::istringstream in(text);
  try {
    if (torques_only) {
      ParseTorqueCsv(in, "stream.csv");
    } else {
      ParseRecordingCsv(in, "stream.csv");
    }
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(RecordingCsvTest, ParsesFromAStreamWithAByteOrderMark) {
  std::istringstream in("\xEF\xBB\xBFt,theta,psi,tau1,tau2,note\n0,1,2,3,4,a\n0.5,5,6,7,8,b\n");
  const Recording r = ParseRecordingCsv(in, "stream.csv");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r.t[1], 0.5);
  EXPECT_EQ(r.tau2[1], 8.0);
  ASSERT_EQ(r.extra.size(), 1u);
  EXPECT_EQ(r.extra[0].cells[1], "b");
  EXPECT_THAT(ParseError("t,tau1\n0,0\n"), HasSubstr("stream.csv: missing column 'theta'"));
}

TEST(RecordingCsvTest, LimitsHoldWhileReadingAStream) {
  const std::string header = "t,tau1,tau2\n0,0,0\n1,0,0\n";
  EXPECT_THAT(ParseError(header + std::string(kMaxCsvLineLength + 1, '1') + "\n", true),
              HasSubstr("stream.csv: row 3: line longer than 65536 characters"));
  EXPECT_THAT(ParseError(std::string(kMaxCsvLineLength + 1, 't')),
              HasSubstr("stream.csv: header: line longer than"));
  // A line of exactly the limit is accepted (a long extra cell).
  std::string extra = "t,theta,psi,tau1,tau2,x\n0,0,0,0,0,y\n1,0,0,0,0,";
  extra += std::string(kMaxCsvLineLength - 10, 'z') + "\n";
  std::istringstream at_limit(extra);
  EXPECT_EQ(ParseRecordingCsv(at_limit, "s").extra[0].cells[1].size(), kMaxCsvLineLength - 10);
  // Rows: blank lines count, so the limit is reached without parsing 4e6 rows.
  EXPECT_THAT(ParseError(header + std::string(kMaxRecordingRows, '\n'), true),
              HasSubstr("stream.csv: more than 4000000 rows (the limit)"));
}

TEST(RecordingCsvTest, GarbageCellsAreQuotedOnOneLine) {
  const std::string e = ParseError("t,tau1,tau2\n0,0,0\n1,\x01\r\x7f\xff" + std::string(100, 'x') + ",0\n", true);
  EXPECT_THAT(e, HasSubstr("row 2: column 'tau1' is not a number ('\\x01\\x0d\\x7f\\xff"));
  EXPECT_THAT(e, HasSubstr("…')"));
  EXPECT_EQ(e.find('\r'), std::string::npos) << e;
  EXPECT_LT(e.size(), 140u) << e;
}

TEST(RecordingCsvTest, AFolderIsNamedAsOne) {
  const std::filesystem::path dir = testing::ScratchDirectory("recording_folder");
  try {
    ReadRecordingCsv(dir);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("is a directory, not a file"));
  }
}

}  // namespace
}  // namespace hosmid
