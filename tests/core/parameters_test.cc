#include "core/parameters.h"

#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <vector>
#include <stdexcept>

#include <gtest/gtest.h>

#include "core/dynamics.h"
#include "core/file_checks.h"
#include "core/model_structure.h"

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

namespace hosmid {
namespace {

TEST(ParametersTest, ValidatesDAndFiniteness) {
  Parameters p = Parameters::Paper();
  p.D = 9e-4;  // Jz − D = 0: the yaw inertia vanishes at 90°
  std::string why;
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_NE(why.find("Jz - D"), std::string::npos) << why;
  p.D = 3e-4;
  EXPECT_TRUE(p.IsValid(&why));
  EXPECT_EQ(p.inertia_difference(), 3e-4);
  p.k3 = std::nan("");
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_NE(why.find("k3"), std::string::npos) << why;
  p = Parameters::Paper();
  p.h = 0.0;
  EXPECT_THROW(p.Validate(), std::invalid_argument);
}

TEST(ParametersTest, JsonMessagesNameTheProblem) {
  auto message = [](const std::string& json) {
    try {
      ParametersFromJson(json);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(R"({"h": "big", "Jy": 1e-3})").find("parameter 'h' must be a number"),
            std::string::npos);
  EXPECT_NE(message(R"([1, 2])").find("must be an object"), std::string::npos);
  EXPECT_NE(message(R"({"h": 0.5, "Jy": 1e-3, "Jz": 2e-3, "k1": 1, "k2": 2, "k3": 3})")
                .find("lacks the key 'k4'"),
            std::string::npos);
  EXPECT_NE(message(R"({"h": -0.5, "Jy": 1e-3, "Jz": 2e-3, "k1": 1, "k2": 2, "k3": 3, "k4": 4})")
                .find("h must be positive"),
            std::string::npos);
  EXPECT_NE(message("{").find("does not parse"), std::string::npos);
}

TEST(ParametersTest, VectorFormAndNames) {
  Parameters p = Parameters::Paper();
  const ParameterVector v = ToVector(p);
  EXPECT_EQ(v[1], 7e-4);
  EXPECT_EQ(ToVector(FromVector(v)), v);
  EXPECT_EQ(ParameterByName(p, "k4"), 3.1e-3);
  EXPECT_EQ(ParameterByName(p, "D"), 7e-4);
  EXPECT_THROW(ParameterByName(p, "k9"), std::invalid_argument);
}

TEST(ParametersTest, ReadsAFileAndNamesAMissingOne) {
  const std::filesystem::path path =
      std::filesystem::path(::testing::TempDir()) / "hosmid_parameters_test.json";
  Parameters p = Parameters::Paper();
  p.D = 6e-4;
  {
    std::ofstream(path) << ParametersToJson(p);
  }
  const Parameters q = ReadParametersJson(path);
  EXPECT_EQ(ToVector(q), ToVector(p));
  EXPECT_EQ(q.D, p.D);
  try {
    ReadParametersJson("/nonexistent/p.json");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open parameters file '/nonexistent/p.json'"),
              std::string::npos);
  }
}

// Found by fuzz/fuzz_parameters_json: a number beyond a double (9e9000648308082103) made
// nlohmann throw its out_of_range, which escaped as a non-std::invalid_argument.
TEST(ParametersTest, ANumberBeyondADoubleIsBadInput) {
  try {
    ParametersFromJson(R"({"h": 0.44, "Jy": 7e-4, "Jz": 9e09000648308082103, "k1": 4e-3,
                           "k2": 3.1e-3, "k3": 4e-3, "k4": 3.1e-3})");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("parameters JSON does not parse"), std::string::npos)
        << e.what();
  }
}

TEST(ParametersTest, AFolderOrAnOversizedFileIsNamed) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / "hosmid_parameters_test_folder.json";
  std::filesystem::create_directories(dir);
  EXPECT_THROW(
      {
        try {
          ReadParametersJson(dir);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
          throw;
        }
      },
      std::invalid_argument);
  std::filesystem::remove(dir);
  const std::filesystem::path big =
      std::filesystem::path(::testing::TempDir()) / "hosmid_parameters_test_big.json";
  { std::ofstream(big) << "{"; }
  std::filesystem::resize_file(big, kMaxJsonFileBytes + 1);
  try {
    ReadParametersJson(big);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("is larger than 16777216 bytes"), std::string::npos)
        << e.what();
  }
  std::filesystem::remove(big);
}

// THE parameter table (core/parameters.h): every representation reads it. Each row's
// slot in Parameters, in the model (ModelSlot) and its name agree; the name arrays, the
// groups' names, JSON and the lookups follow it.
TEST(ParameterTableTest, EveryRepresentationFollowsTheTable) {
  Parameters p = Parameters::Paper();
  for (std::size_t row = 0; row < kParameterTable.size(); ++row) {
    SetParameter(&p, kParameterTable[row].name, 1e-4 * static_cast<double>(kParameterTable.size() - row));
  }
  ModelParameters<double> m = ToModel(p);
  // The model's fields by their own names, independently of ModelSlot.
  const std::map<std::string, double> fields = {
      {"h", m.h},           {"Jy", m.Jy},       {"Jz", m.Jz},         {"k1", m.k1},
      {"k2", m.k2},         {"k3", m.k3},       {"k4", m.k4},         {"D", m.D},
      {"theta_offset", m.theta_offset}, {"psi_offset", m.psi_offset}, {"tau1_bias", m.tau1_bias},
      {"tau2_bias", m.tau2_bias}, {"coulomb1", m.coulomb1}, {"coulomb2", m.coulomb2},
      {"actuator_lag", m.actuator_lag}, {"input_delay", m.input_delay}, {"tau1_gain", m.tau1_gain},
      {"tau2_gain", m.tau2_gain}, {"tau1_limit", m.tau1_limit}, {"tau2_limit", m.tau2_limit}};
  ASSERT_EQ(fields.size(), kParameterTable.size());
  for (std::size_t row = 0; row < kParameterTable.size(); ++row) {
    const ParameterInfo& info = kParameterTable[row];
    const double value = 1e-4 * static_cast<double>(kParameterTable.size() - row);
    EXPECT_EQ(kAllParameterNames[row], info.name);
    EXPECT_EQ(FindParameterInfo(info.name), &info);
    EXPECT_EQ(*FindParameter(p, info.name), value) << info.name;
    EXPECT_EQ(fields.at(std::string(info.name)), value) << info.name;
    EXPECT_EQ(ModelSlot(m, row), value) << info.name;
    EXPECT_EQ(IsCoreParameter(info.name), row < kCoreParameterCount) << info.name;
    EXPECT_FALSE(info.unit.empty()) << info.name;
  }
  EXPECT_TRUE(m.has_offsets && m.has_bias && m.has_friction && m.has_lag && m.has_delay && m.has_gain &&
              m.has_saturation);
  for (std::size_t i = 0; i < kCoreParameterCount; ++i) EXPECT_EQ(kParameterNames[i], kAllParameterNames[i]);
  EXPECT_EQ(ToVector(p)[3], *FindParameter(p, "k1"));  // k1, the vector's fourth entry
  // The groups' parameter names are their rows, in table order.
  for (ModelExtension e : kAllModelExtensions) {
    std::vector<std::string_view> rows;
    for (const ParameterInfo& info : kParameterTable) {
      if (info.kind == ParameterKind::kExtension && info.extension == e) rows.push_back(info.name);
    }
    EXPECT_EQ(ExtensionParameterNames(e), rows) << ToString(e);
  }
  // JSON keys in table order, and back.
  const std::string json = ParametersToJson(p);
  std::size_t previous = 0;
  for (const ParameterInfo& info : kParameterTable) {
    const std::size_t at = json.find("\"" + std::string(info.name) + "\"");
    ASSERT_NE(at, std::string::npos) << info.name;
    EXPECT_GE(at, previous) << info.name;
    previous = at;
  }
  const Parameters back = ParametersFromJson(json);
  for (const ParameterInfo& info : kParameterTable) EXPECT_EQ(FindParameter(back, info.name), FindParameter(p, info.name));
  EXPECT_EQ(FindParameterInfo("Jq"), nullptr);
  EXPECT_THROW(ParameterInfoOf("Jq"), std::invalid_argument);
}

}  // namespace
}  // namespace hosmid
