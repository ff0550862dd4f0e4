// The toy estimator of docs/estimators.md ("How to add an estimator"): a registry of the
// production rows plus the page's one row (tests/support/registry_with_toy.cc) gives it
// a name, a description and JSON options with no other change; the conformance suite
// runs on it (conformance_test.cc). The page's diff is checked against the fixture's
// files here, so that what it shows is exactly what is compiled and tested.

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "estimators/estimator_options.h"
#include "estimators/registry.h"
#include "tests/support/estimator_reference_problems.h"
#include "tests/support/registry_with_toy.h"
#include "tests/support/toy_linear_regression.h"

namespace hosmid {
namespace {

using testing::kToyEstimatorName;
using testing::RegistryWithToyEstimator;
using ToyOptions = ToyLinearRegression::Options;

std::string ErrorOf(std::string_view json, const EstimatorRegistry& registry) {
  try {
    EstimatorOptionsFromJson(json, registry);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ToyEstimatorTest, IsNotInTheProductionTable) {
  const std::vector<std::string> names = KnownEstimatorNames();
  EXPECT_EQ(std::find(names.begin(), names.end(), kToyEstimatorName), names.end());
  EXPECT_THROW(MakeEstimator(kToyEstimatorName), std::invalid_argument);
  EXPECT_NE(ErrorOf(R"({"toy_linear": {}})", ProductionRegistry()).find("unknown key 'toy_linear'"),
            std::string::npos);
}

TEST(ToyEstimatorTest, OneRowAddsItsNameAndDescription) {
  std::vector<std::string> expected = KnownEstimatorNames();
  expected.push_back(kToyEstimatorName);
  EXPECT_EQ(RegistryWithToyEstimator().Names(), expected);
  EXPECT_EQ(RegistryWithToyEstimator().Description(kToyEstimatorName),
            "toy: Eq. 7 in torque units, both channels in one least-squares solve");
  EXPECT_EQ(RegistryWithToyEstimator().Make(kToyEstimatorName)->name(), kToyEstimatorName);
  // The default stays the most accurate pipeline.
  EXPECT_EQ(RegistryWithToyEstimator().DefaultName(), DefaultEstimatorName());
}

TEST(ToyEstimatorTest, ItsOptionsAreReadWrittenAndCheckedUnderItsKey) {
  const EstimatorRegistry& registry = RegistryWithToyEstimator();
  const EstimatorOptions o =
      EstimatorOptionsFromJson(R"({"toy_linear": {"max_condition_number": 1.2}})", registry);
  EXPECT_EQ(o.Extra<ToyOptions>(kToyEstimatorName).max_condition_number, 1.2);
  // They reach the estimator: the multisine's regressor (condition number 1.4) fails them.
  const Summary s = registry.Make(kToyEstimatorName, o)->Estimate(testing::PaperMultisine().data);
  EXPECT_EQ(s.status, StatusCode::kIllConditioned) << s.BriefReport();
  // Round trip, the production rows' options included.
  const std::string json = EstimatorOptionsToJson(o, registry);
  EXPECT_NE(json.find("toy_linear"), std::string::npos) << json;
  EXPECT_NE(json.find("separated"), std::string::npos) << json;
  EXPECT_EQ(EstimatorOptionsToJson(EstimatorOptionsFromJson(json, registry), registry), json);
  // Defaults when absent.
  EXPECT_EQ(EstimatorOptions{}.Extra<ToyOptions>(kToyEstimatorName).max_condition_number,
            ToyOptions{}.max_condition_number);
  // Unknown keys and invalid values are rejected with their path.
  const std::string unknown = ErrorOf(R"({"toy_linear": {"max_condition": 3}})", registry);
  EXPECT_NE(unknown.find("toy_linear.max_condition"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("max_condition_number"), std::string::npos) << unknown;
  const std::string invalid = ErrorOf(R"({"toy_linear": {"max_condition_number": 0.5}})", registry);
  EXPECT_NE(invalid.find("toy_linear.max_condition_number must be > 1"), std::string::npos)
      << invalid;
  EstimatorOptions bad;
  bad.Extra<ToyOptions>(kToyEstimatorName).max_condition_number = 0.5;
  std::string why;
  EXPECT_FALSE(registry.OptionsAreValid(bad, &why));
  EXPECT_TRUE(bad.IsValid(&why)) << "the production registry has no toy: " << why;
  EXPECT_THROW(registry.Make(kToyEstimatorName, bad), std::invalid_argument);
}

// ---- The page's diff is the fixture ---------------------------------------------------

std::string ReadSource(const std::string& relative_path) {
  std::ifstream in(std::string(HOSMID_SOURCE_DIR) + "/" + relative_path);
  if (!in) throw std::runtime_error("cannot read " + relative_path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string Trimmed(const std::string& s) {
  const auto begin = std::find_if_not(s.begin(), s.end(), [](unsigned char c) { return std::isspace(c); });
  const auto end = std::find_if_not(s.rbegin(), s.rend(), [](unsigned char c) { return std::isspace(c); });
  return begin < end.base() ? std::string(begin, end.base()) : std::string();
}

// The fixture's text as the page shows it: in estimators/, not tests/support/.
std::string AsInEstimators(std::string text) {
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"tests/support/", "estimators/"},
                                 {"HOSMID_TESTS_SUPPORT_", "HOSMID_ESTIMATORS_"}}) {
    for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at)) {
      text.replace(at, from.size(), to);
      at += to.size();
    }
  }
  return text;
}

// One file of a unified diff.
struct FileDiff {
  bool new_file = false;
  std::vector<std::string> added;    // without the '+'
  std::vector<std::string> context;  // without the ' '
  int removed = 0;
};

// The first ```diff block after "## How to add an estimator" in docs/estimators.md, by
// file ("diff --git a/P b/P").
std::map<std::string, FileDiff> DocsDiff() {
  const std::vector<std::string> page = Lines(ReadSource("docs/estimators.md"));
  auto line = std::find(page.begin(), page.end(), "## How to add an estimator");
  if (line == page.end()) throw std::runtime_error("no section 'How to add an estimator'");
  line = std::find(line, page.end(), "```diff");
  if (line == page.end()) throw std::runtime_error("no ```diff block in the section");
  std::map<std::string, FileDiff> files;
  FileDiff* file = nullptr;
  bool in_hunk = false;
  for (++line; line != page.end() && *line != "```"; ++line) {
    const std::string& l = *line;
    if (l.rfind("diff --git a/", 0) == 0) {
      file = &files[l.substr(l.rfind(" b/") + 3)];
      in_hunk = false;
    } else if (file == nullptr) {
      throw std::runtime_error("diff text before 'diff --git': " + l);
    } else if (l.rfind("@@", 0) == 0) {
      in_hunk = true;
    } else if (!in_hunk) {
      if (l.rfind("new file mode", 0) == 0) file->new_file = true;
    } else if (!l.empty() && l[0] == '+') {
      file->added.push_back(l.substr(1));
    } else if (!l.empty() && l[0] == '-') {
      ++file->removed;
    } else {
      file->context.push_back(l.empty() ? l : l.substr(1));
    }
  }
  return files;
}

std::string Joined(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  return text;
}

TEST(ToyEstimatorTest, TheDocsDiffIsTheFixture) {
  const std::map<std::string, FileDiff> diff = DocsDiff();
  std::vector<std::string> paths;
  for (const auto& [path, unused] : diff) paths.push_back(path);
  // The complete diff: the file pair, the one registry row, the conformance row.
  EXPECT_EQ(paths, (std::vector<std::string>{"estimators/registry.cc",
                                             "estimators/toy_linear_regression.cc",
                                             "estimators/toy_linear_regression.h",
                                             "tests/estimators/conformance_test.cc"}));

  for (const char* file : {"toy_linear_regression.h", "toy_linear_regression.cc"}) {
    const auto it = diff.find(std::string("estimators/") + file);
    ASSERT_NE(it, diff.end()) << file;
    EXPECT_TRUE(it->second.new_file) << file;
    EXPECT_EQ(Joined(it->second.added), AsInEstimators(ReadSource(std::string("tests/support/") + file)))
        << file << " differs between docs/estimators.md and tests/support/";
  }

  // registry.cc: the include and the row between the markers of registry_with_toy.cc,
  // in context that is in registry.cc.
  const FileDiff& registry = diff.at("estimators/registry.cc");
  EXPECT_EQ(registry.removed, 0);
  std::vector<std::string> expected{"#include \"estimators/toy_linear_regression.h\""};
  const std::vector<std::string> fixture = Lines(ReadSource("tests/support/registry_with_toy.cc"));
  const auto begin = std::find_if(fixture.begin(), fixture.end(), [](const std::string& l) {
    return Trimmed(l) == "// docs/estimators.md row: begin";
  });
  const auto end = std::find_if(begin, fixture.end(), [](const std::string& l) {
    return Trimmed(l) == "// docs/estimators.md row: end";
  });
  ASSERT_NE(end, fixture.end());
  for (auto l = begin + 1; l != end; ++l) expected.push_back(Trimmed(*l));
  std::vector<std::string> added;
  for (const std::string& l : registry.added) added.push_back(Trimmed(l));
  EXPECT_EQ(added, expected);
  const std::string registry_cc = ReadSource("estimators/registry.cc");
  for (const std::string& l : registry.context) {
    EXPECT_NE(registry_cc.find(l), std::string::npos) << "context not in registry.cc: " << l;
  }

  // conformance_test.cc: its row, which the suite has.
  const FileDiff& conformance = diff.at("tests/estimators/conformance_test.cc");
  EXPECT_EQ(conformance.removed, 0);
  ASSERT_EQ(conformance.added.size(), 1u);
  EXPECT_NE(ReadSource("tests/estimators/conformance_test.cc").find(conformance.added[0] + "\n"),
            std::string::npos)
      << conformance.added[0];
}

}  // namespace
}  // namespace hosmid
