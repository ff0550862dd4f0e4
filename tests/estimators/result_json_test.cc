#include "estimators/result_json.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "core/parameters.h"
#include "estimators/output_error_details.h"

namespace hosmid {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A result with everything an estimator can report: D, standard errors (one unknown),
// the CRLB, the initial state, stages and details (one figure NaN).
Summary FullSummary() {
  Summary s;
  s.estimator = "output-error";
  s.status = StatusCode::kNotConverged;
  s.message = "iteration limit reached";
  s.estimate.parameters = Parameters::Paper();
  s.estimate.parameters.k2 = 3.1000000000000003e-3;  // needs all 17 digits
  s.estimate.parameters.D = 5.5e-4;
  ParameterVector se;
  se << 1e-6, 2e-7, kNaN, 4e-5, 5e-6, 6e-5, 7e-6;
  s.estimate.standard_errors = se;
  s.estimate.crlb_standard_deviations = 0.5 * se;
  s.estimate.initial_state = State4d(1e-3, -2e-2, 3e-4, 0.0);
  s.iterations = 7;
  s.residual_rms_rad = 1.0000001e-6;
  s.wall_time_s = 0.25;
  s.samples_used = 2000;
  OutputErrorDetails details;
  details.fit_ran = true;
  details.cost_final = 1.5e-8;
  details.bic = kNaN;
  details.angle_noise_sigma_rad = kNaN;  // a figure that is not finite: null
  s.details.Set(details);
  Estimate stage;
  stage.parameters = Parameters::Paper();
  stage.parameters.k1 = kNaN;
  s.stages.emplace_back("separated", stage);
  s.stages.emplace_back("output-error", s.estimate);
  return s;
}

// The identification of one record around a Summary.
Identification Document(Summary s) {
  Identification id;
  id.estimator = "output-error";
  id.summary = std::move(s);
  IdentifiedRecord r;
  r.input = "record.csv";
  r.data.differentiator = "levant-4-forward-backward";
  r.samples = 3001;
  r.data.valid_begin = 500;
  r.data.valid_end = 3001;
  r.sample_time_s = 1.0 / 3000.0;
  r.differentiation_wall_time_s = 0.125;
  id.records.push_back(r);
  id.total_wall_time_s = 0.5;
  return id;
}

void ExpectSameVector(const ParameterVector& a, const ParameterVector& b) {
  for (int i = 0; i < 7; ++i) {
    if (std::isnan(a[i])) {
      EXPECT_TRUE(std::isnan(b[i])) << kParameterNames[i];
    } else {
      EXPECT_EQ(a[i], b[i]) << kParameterNames[i];
    }
  }
}

TEST(ResultJsonTest, EstimateRoundTripsExactly) {
  const Summary s = FullSummary();
  const std::string text = ResultToJson(Document(s));
  const Estimate e = EstimateFromResultJson(text);
  ExpectSameVector(ToVector(e.parameters), ToVector(s.estimate.parameters));
  ASSERT_TRUE(e.parameters.D.has_value());
  EXPECT_EQ(*e.parameters.D, *s.estimate.parameters.D);
  ASSERT_TRUE(e.standard_errors.has_value());
  ExpectSameVector(*e.standard_errors, *s.estimate.standard_errors);
  ASSERT_TRUE(e.crlb_standard_deviations.has_value());
  ExpectSameVector(*e.crlb_standard_deviations, *s.estimate.crlb_standard_deviations);
  ASSERT_TRUE(e.initial_state.has_value());
  EXPECT_EQ(*e.initial_state, *s.estimate.initial_state);
  // The plain-parameters reader (simulate --params result.json) agrees.
  const Parameters p = ParametersFromJson(text);
  ExpectSameVector(ToVector(p), ToVector(s.estimate.parameters));
  EXPECT_EQ(p.D, s.estimate.parameters.D);
}

TEST(ResultJsonTest, WritesTheDocumentedLayout) {
  const std::string text = ResultToJson(Document(FullSummary()));
  for (const char* fragment :
       {"{\n  \"crlb\": {\n    \"Jy\": ", "\"estimator\": \"output-error\"",
        "\"status\": \"not-converged\"", "\"message\": \"iteration limit reached\"",
        "\"input\": \"record.csv\"", "\"k2\": 0.0031000000000000003",
        "\"Jz\": null", "\"D\": 0.00055", "\"theta_d\": -0.02", "\"converged\": false",
        "\"iterations\": 7", "\"condition_number\": null", "\"cost_final\": 1.5e-08",
        "\"angle_noise_sigma_rad\": null", "\"bic\": null", "\"samples\": 3001", "\"valid_window\": [\n      500,\n      3001\n    ]",
        "\"total_wall_time_s\": 0.5", "\"name\": \"separated\"", "\"k1\": null",
        "\"estimator_options\": {", "\"output_error\": {"}) {
    EXPECT_NE(text.find(fragment), std::string::npos) << fragment << " missing in\n" << text;
  }
  EXPECT_EQ(text.back(), '\n');
}

TEST(ResultJsonTest, UnknownUncertaintiesStayUnknown) {
  Summary s = FullSummary();
  s.estimate = Estimate{};
  s.estimate.parameters = Parameters::Paper();
  s.stages.clear();
  const std::string text = ResultToJson(Document(s));
  EXPECT_NE(text.find("\"standard_errors\": {}"), std::string::npos) << text;
  EXPECT_EQ(text.find("\"crlb\""), std::string::npos) << text;
  EXPECT_EQ(text.find("\"initial_state\""), std::string::npos) << text;
  const Estimate e = EstimateFromResultJson(text);
  EXPECT_FALSE(e.parameters.D.has_value());
  EXPECT_FALSE(e.standard_errors.has_value());
  EXPECT_FALSE(e.crlb_standard_deviations.has_value());
  EXPECT_FALSE(e.initial_state.has_value());
}

// A fit without any standard error (no covariance) still shows every fitted extension
// parameter in the report, "—" for its error; with the core errors known, an extension
// value without its own error is not shown (not fitted there).
TEST(ResultJsonTest, ReportShowsTheExtensionsOfAFitWithoutStandardErrors) {
  Summary s = FullSummary();
  s.estimate.standard_errors.reset();
  s.estimate.parameters.coulomb1 = 3.5e-3;
  s.estimate.parameters.tau2_limit = 0.45;
  const std::string report = Document(s).Report();
  EXPECT_NE(report.find("coulomb1  3.50000000e-03             —"), std::string::npos) << report;
  EXPECT_NE(report.find("tau2_limit  4.50000000e-01             —"), std::string::npos) << report;
  Summary known = FullSummary();
  known.estimate.parameters.coulomb1 = 3.5e-3;
  EXPECT_EQ(Document(known).Report().find("coulomb1"), std::string::npos) << Document(known).Report();
}

TEST(ResultJsonTest, RejectsMalformedResults) {
  auto expect_rejected = [](const std::string& text, const std::string& fragment) {
    try {
      EstimateFromResultJson(text);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  const std::string parameters =
      R"("parameters": {"h": 0.44, "Jy": 7e-4, "Jz": 9e-4, "k1": 4e-3, "k2": 3.1e-3, "k3": 4e-3, "k4": 3.1e-3})";
  expect_rejected("{", "does not parse");
  expect_rejected(R"({"h": 0.44})", "\"parameters\"");
  expect_rejected(R"({"parameters": {"h": 0.44}})", "lacks the key 'Jy'");
  expect_rejected("{" + parameters + R"(, "standard_errors": {"hh": 1}})", "standard_errors.hh");
  expect_rejected("{" + parameters + R"(, "crlb": {"h": "x"}})", "crlb.h");
  expect_rejected("{" + parameters + R"(, "initial_state": {"theta": 0}})", "initial_state");
}

}  // namespace
}  // namespace hosmid
