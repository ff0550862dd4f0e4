#include "experiments/support/study.h"

#include <cmath>
#include <stdexcept>
#include <variant>

#include <fmt/format.h>

#include "core/check.h"

namespace hosmid::experiments {

int RunDeclaredExperiment(int argc, char** argv, const ExperimentInfo& info,
                          const std::function<void(CLI::App*)>& add_options,
                          const std::function<void(CommonOptions*)>& quick,
                          const std::function<void()>& validate,
                          const std::function<Report(const CommonOptions&)>& run) {
  CommonOptions common;
  common.name = info.name;
  CLI::App app{info.description};
  AddCommonOptions(&app, &common, info.default_seeds);
  add_options(&app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (common.quick) quick(&common);
  FinishCommonOptions(&common);
  validate();
  Report report = run(common);
  return FinishExperiment(common, std::move(report.json), report.verdict, report.markdown);
}

void ValidateSigmas(std::string_view option, const std::vector<double>& sigmas, bool positive) {
  for (double s : sigmas) {
    if (positive && !(s > 0.0 && std::isfinite(s))) {
      throw std::invalid_argument(fmt::format("{} must be > 0, got {}", option, s));
    }
    if (!(s >= 0.0) || !std::isfinite(s)) {
      throw std::invalid_argument(fmt::format("{} must be finite and ≥ 0, got {}", option, s));
    }
  }
}

int NoiseLevels::SeedsAt(std::size_t noise) const {
  return noiseless_once && sigmas_rad.at(noise) == 0.0 ? 1 : seeds;
}

namespace {

std::size_t Count(const std::vector<Axis>& axes) {
  std::size_t n = 1;
  for (const Axis& a : axes) n *= a.size;
  return n;
}

// The indices of `flat` along `axes` (the last axis varies fastest).
std::vector<std::size_t> Unflatten(std::size_t flat, const std::vector<Axis>& axes) {
  std::vector<std::size_t> index(axes.size());
  for (std::size_t a = axes.size(); a-- > 0;) {
    index[a] = flat % axes[a].size;
    flat /= axes[a].size;
  }
  return index;
}

}  // namespace

std::vector<GridPoint> ExpandGrid(const Grid& grid, std::uint64_t base_seed) {
  const std::size_t outer = Count(grid.outer), inner = Count(grid.inner);
  const std::size_t levels = grid.noise.sigmas_rad.size();
  std::vector<GridPoint> points;
  for (std::size_t o = 0; o < outer; ++o) {
    for (std::size_t s = 0; s < levels; ++s) {
      for (int i = 0; i < grid.noise.SeedsAt(s); ++i) {
        for (std::size_t n = 0; n < inner; ++n) {
          GridPoint p;
          p.outer = Unflatten(o, grid.outer);
          p.inner = Unflatten(n, grid.inner);
          p.noise = s;
          p.sigma_rad = grid.noise.sigmas_rad[s];
          p.seed_index = i;
          p.seed = base_seed + static_cast<std::uint64_t>(i);
          p.cell = (o * levels + s) * inner + n;
          points.push_back(std::move(p));
        }
      }
    }
  }
  return points;
}

std::vector<std::vector<std::size_t>> CellsOf(const std::vector<GridPoint>& points) {
  std::vector<std::vector<std::size_t>> cells;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (points[i].cell >= cells.size()) cells.resize(points[i].cell + 1);
    cells[points[i].cell].push_back(i);
  }
  return cells;
}

std::vector<std::size_t> CellOf(const std::vector<GridPoint>& points,
                                const std::vector<std::size_t>& outer, std::size_t noise,
                                const std::vector<std::size_t>& inner) {
  std::vector<std::size_t> trials;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (points[i].outer == outer && points[i].noise == noise && points[i].inner == inner) {
      trials.push_back(i);
    }
  }
  return trials;
}

PipelineResults RunPipelineStudy(const CommonOptions& common, const PipelineStudy& study,
                                 std::span<const Recording> clean, const Parameters& truth) {
  HOSMID_CHECK(study.grid.inner.empty());
  HOSMID_CHECK(study.grid.outer.empty() ? clean.size() == 1
                                        : clean.size() == study.grid.outer.front().size);
  GridStudy<std::vector<PipelineRun>> grid_study{
      study.stage, study.label, study.grid,
      [&](const GridPoint& p) {
        const Recording& record = clean[p.outer.empty() ? 0 : p.outer.front()];
        return RunPipelines(study.pipelines, AddNoise(record, p.sigma_rad, p.seed), truth,
                            study.output_error);
      },
      PipelineRunsToJson, PipelineRunsFromJson};
  return RunStudy(common, grid_study);
}

std::string ShortNumber(double value) { return FormatNumber(value); }

void ErrorMoments::Add(const ParameterVector& error) {
  sum += error;
  sum_of_squares += error.cwiseProduct(error);
  ++count;
}

ParameterVector ErrorMoments::Mean() const {
  if (count == 0) return ParameterVector::Constant(std::nan(""));
  return sum / static_cast<double>(count);
}

ParameterVector ErrorMoments::Rms() const {
  if (count == 0) return ParameterVector::Constant(std::nan(""));
  return (sum_of_squares / static_cast<double>(count)).cwiseSqrt();
}

ParameterVector ParameterMedian(const std::vector<ParameterVector>& values) {
  ParameterVector m;
  for (int k = 0; k < 7; ++k) {
    std::vector<double> column;
    column.reserve(values.size());
    for (const ParameterVector& v : values) column.push_back(v[k]);
    m[k] = Median(std::move(column));
  }
  return m;
}

ParameterVector ParameterRootMeanSquare(const std::vector<ParameterVector>& values) {
  ParameterVector m;
  for (int k = 0; k < 7; ++k) {
    std::vector<double> column;
    column.reserve(values.size());
    for (const ParameterVector& v : values) column.push_back(v[k]);
    m[k] = RootMeanSquare(column);
  }
  return m;
}

nlohmann::json ParameterObjectJson(const ParameterVector& v) {
  nlohmann::json j;
  for (int i = 0; i < 7; ++i) j[std::string(kParameterNames[i])] = v[i];
  return j;
}

nlohmann::json PipelinesConfigJson(const std::vector<Pipeline>& pipelines, bool details) {
  nlohmann::json list;
  for (const Pipeline& p : pipelines) {
    nlohmann::json j{{"key", p.key}, {"label", p.label}};
    if (details) {
      j["estimator"] = p.estimator;
      j["differentiator"] = std::string(ToString(p.differentiator.kind));
      const auto* fixed = std::get_if<FixedOrder>(&p.differentiator.order);
      j["order"] = fixed != nullptr ? nlohmann::json(fixed->order)
                                    : nlohmann::json(ToString(p.differentiator.order));
      j["discretization"] = std::string(ToString(p.differentiator.hosm.discretization));
      j["mode"] = std::string(ToString(p.differentiator.mode));
    }
    list.push_back(j);
  }
  return list;
}

}  // namespace hosmid::experiments
