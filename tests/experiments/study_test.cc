// Tests of experiments/support/study.h: the grid expands outer axes × noise levels × seeds
// × inner axes in that order with seed base_seed + i (σ = 0 once), cells group the seeds of
// one point, RunStudy gives the same results whatever the thread count, tables come from
// their columns and the verdict from its criteria; RefinesStart is the one test of a
// start-refining estimator.

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "experiments/support/experiment.h"
#include "experiments/support/pipelines.h"
#include "experiments/support/study.h"
#include "experiments/support/trials.h"

namespace hosmid::experiments {
namespace {

TEST(ExpandGridTest, OuterNoiseSeedsInnerInOrder) {
  Grid grid;
  grid.outer = {{"excitation", 2}};
  grid.noise = {{0.0, 1e-6}, 3, true};
  grid.inner = {{"variant", 2}};
  const std::vector<GridPoint> points = ExpandGrid(grid, 10);
  // Per excitation: σ = 0 once, σ = 1e-6 three seeds; two variants each.
  ASSERT_EQ(points.size(), 2u * (1 + 3) * 2);
  EXPECT_EQ(points[0].outer, (std::vector<std::size_t>{0}));
  EXPECT_EQ(points[0].inner, (std::vector<std::size_t>{0}));
  EXPECT_EQ(points[1].inner, (std::vector<std::size_t>{1}));
  EXPECT_EQ(points[0].sigma_rad, 0.0);
  EXPECT_EQ(points[0].seed, 10u);
  EXPECT_EQ(points[2].noise, 1u);
  EXPECT_EQ(points[2].seed, 10u);
  EXPECT_EQ(points[4].seed, 11u);
  EXPECT_EQ(points[6].seed, 12u);
  EXPECT_EQ(points[6].seed_index, 2);
  EXPECT_EQ(points[8].outer, (std::vector<std::size_t>{1}));
  EXPECT_EQ(points[8].seed, 10u);
}

TEST(ExpandGridTest, NoiselessRunsEverySeedWhenAsked) {
  Grid grid;
  grid.noise = {{0.0, 1e-5}, 2, false};
  EXPECT_EQ(ExpandGrid(grid, 1).size(), 4u);
  grid.noise.noiseless_once = true;
  EXPECT_EQ(ExpandGrid(grid, 1).size(), 3u);
}

TEST(ExpandGridTest, CellsGroupTheSeedsOfOnePoint) {
  Grid grid;
  grid.outer = {{"order", 2}, {"discretization", 2}};
  grid.noise = {{0.0, 1e-6}, 2, true};
  const std::vector<GridPoint> points = ExpandGrid(grid, 1);
  const std::vector<std::vector<std::size_t>> cells = CellsOf(points);
  ASSERT_EQ(cells.size(), 2u * 2 * 2);
  for (const std::vector<std::size_t>& cell : cells) {
    for (std::size_t i : cell) {
      EXPECT_EQ(points[i].outer, points[cell.front()].outer);
      EXPECT_EQ(points[i].noise, points[cell.front()].noise);
    }
    EXPECT_EQ(cell.size(), points[cell.front()].sigma_rad == 0.0 ? 1u : 2u);
  }
  EXPECT_EQ(CellOf(points, {1, 0}, 1, {}), cells[2 * 2 + 1]);
}

GridStudy<double> SeedStudy() {
  Grid grid;
  grid.outer = {{"record", 3}};
  grid.noise = {{1e-6, 1e-5}, 4, true};
  return {"study-test", "trials", grid,
          [](const GridPoint& p) {
            return std::sin(static_cast<double>(p.seed)) * p.sigma_rad + static_cast<double>(p.outer[0]);
          },
          [](const double& v) { return nlohmann::json(v); }, TrialDouble};
}

TEST(RunStudyTest, ResultsDoNotDependOnTheThreads) {
  const std::filesystem::path out = std::filesystem::temp_directory_path() / "hosmid_study_test";
  std::vector<double> results[2];
  for (int threads : {1, 3}) {
    CommonOptions common;
    common.name = "study_test";
    common.out = out;
    common.threads = threads;
    common.base_seed = 5;
    common.git_revision = "test";
    std::filesystem::remove_all(out);
    std::filesystem::create_directories(out);
    const StudyResults<double> r = RunStudy(common, SeedStudy());
    ASSERT_EQ(r.points.size(), r.results.size());
    for (std::size_t i = 0; i < r.points.size(); ++i) {
      EXPECT_EQ(r.results[i], SeedStudy().trial(r.points[i]));
    }
    results[threads == 1 ? 0 : 1] = r.results;
  }
  EXPECT_EQ(results[0], results[1]);
  std::filesystem::remove_all(out);
}

struct TestRow {
  std::string name;
  ParameterVector value;
};

TEST(MakeTableTest, ColumnsGiveHeaderAndCells) {
  Columns<TestRow> columns{{"name", [](const TestRow& r) { return r.name; }}};
  AddParameterColumns<TestRow>(&columns, "rel_", [](const TestRow& r) { return r.value; }, CsvNumber);
  const std::vector<TestRow> rows{{"a", ParameterVector::Constant(0.5)}, {"b", ParameterVector::Zero()}};
  const Table table = MakeTable(columns, rows);
  ASSERT_EQ(table.header.size(), 8u);
  EXPECT_EQ(table.header[1], "rel_h");
  EXPECT_EQ(table.header[7], "rel_k4");
  ASSERT_EQ(table.rows.size(), 2u);
  EXPECT_EQ(table.rows[0][0], "a");
  EXPECT_EQ(table.rows[0][3], "0.5");
  EXPECT_EQ(table.rows[1][7], "0");
}

TEST(EvaluateTest, EveryCriterionIsOneCheckInOrder) {
  const std::vector<double> rows{1.0, 2.0, 3.0};
  const std::vector<Criterion<std::vector<double>>> criteria{
      {"largest below 5", [](const std::vector<double>& r) { return Measured{r.back() < 5.0, "3"}; }},
      {"smallest above 2", [](const std::vector<double>& r) { return Measured{r.front() > 2.0, "1"}; }}};
  const Verdict verdict = Evaluate(criteria, rows);
  EXPECT_FALSE(verdict.passed());
  const nlohmann::json json = verdict.ToJson();
  ASSERT_EQ(json["checks"].size(), 2u);
  EXPECT_EQ(json["checks"][0]["criterion"], "largest below 5");
  EXPECT_TRUE(json["checks"][0]["passed"].get<bool>());
  EXPECT_FALSE(json["checks"][1]["passed"].get<bool>());
  EXPECT_EQ(json["checks"][1]["measured"], "1");
}

TEST(ErrorMomentsTest, BiasAndRmsPerParameter) {
  ErrorMoments m;
  EXPECT_TRUE(m.Rms().array().isNaN().all());
  m.Add(ParameterVector::Constant(1.0));
  m.Add(ParameterVector::Constant(-3.0));
  EXPECT_EQ(m.count, 2);
  EXPECT_DOUBLE_EQ(m.Mean()[0], -1.0);
  EXPECT_DOUBLE_EQ(m.Rms()[6], std::sqrt(5.0));
}

TEST(ParameterMedianTest, MedianOfTheFiniteValues) {
  const std::vector<ParameterVector> values{ParameterVector::Constant(1.0), ParameterVector::Constant(std::nan("")),
                                            ParameterVector::Constant(3.0)};
  EXPECT_DOUBLE_EQ(ParameterMedian(values)[2], 2.0);
  EXPECT_DOUBLE_EQ(ParameterRootMeanSquare(values)[2], std::sqrt(5.0));
}

TEST(RefinesStartTest, OutputErrorRefinesItsStart) {
  EXPECT_TRUE(RefinesStart("output-error"));
  EXPECT_FALSE(RefinesStart("separated"));
  EXPECT_TRUE(RefinesStart(OutputErrorPipeline().estimator));
}

}  // namespace
}  // namespace hosmid::experiments
