#include "solvers/fit_segments.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "solvers/fit_coordinates.h"

namespace hosmid {

std::vector<std::pair<std::size_t, std::size_t>> SegmentBounds(const FitRecord& record, double segment_s) {
  const std::size_t begin = record.begin, end = record.End();
  const std::vector<double>& t = record.data->t;
  const double duration = t[end - 1] - t[begin];
  std::size_t pieces = 1;
  if (segment_s > 0.0 && duration > 0.0) {
    pieces = static_cast<std::size_t>(std::max(1.0, std::floor(duration / segment_s + 0.5)));
    pieces = std::max<std::size_t>(1, std::min(pieces, (end - begin) / kMinOutputErrorSamples));
  }
  std::vector<std::pair<std::size_t, std::size_t>> bounds;
  std::size_t from = begin;
  for (std::size_t j = 1; j <= pieces; ++j) {
    std::size_t to = end;
    if (j < pieces) {
      // The first sample at or beyond the piece's end time, keeping every piece long enough.
      const double edge = t[begin] + duration * static_cast<double>(j) / static_cast<double>(pieces);
      to = static_cast<std::size_t>(std::lower_bound(t.begin() + static_cast<std::ptrdiff_t>(from),
                                                     t.begin() + static_cast<std::ptrdiff_t>(end), edge) -
                                    t.begin());
      to = std::clamp(to, from + kMinOutputErrorSamples, end - (pieces - j) * kMinOutputErrorSamples);
    }
    bounds.emplace_back(from, to);
    from = to;
  }
  return bounds;
}

State4d StateFromAngles(const OutputErrorData& data, std::size_t begin, std::size_t end, double theta_offset,
                        double psi_offset, std::size_t samples) {
  // Rows [1, τ, τ²] of the included samples among the first few, τ = t − t_begin.
  std::vector<std::size_t> rows;
  for (std::size_t k = begin; k < end && rows.size() < samples; ++k) {
    if (data.excluded.empty() || data.excluded[k] == 0) rows.push_back(k);
  }
  State4d x(data.theta_measured[begin] - theta_offset, 0.0, data.psi_measured[begin] - psi_offset, 0.0);
  if (rows.size() < 2) return x;
  const int columns = rows.size() >= 4 ? 3 : 2;
  Eigen::MatrixXd a(static_cast<Eigen::Index>(rows.size()), columns);
  Eigen::MatrixXd y(static_cast<Eigen::Index>(rows.size()), 2);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double tau = data.t[rows[i]] - data.t[begin];
    const auto r = static_cast<Eigen::Index>(i);
    a(r, 0) = 1.0;
    a(r, 1) = tau;
    if (columns == 3) a(r, 2) = tau * tau;
    y(r, 0) = data.theta_measured[rows[i]];
    y(r, 1) = data.psi_measured[rows[i]];
  }
  const Eigen::MatrixXd c = a.colPivHouseholderQr().solve(y);
  if (!c.allFinite()) return x;
  return State4d(c(0, 0) - theta_offset, c(1, 0), c(0, 1) - psi_offset, c(1, 1));
}

std::vector<FitRecord> SplitIntoSegments(std::span<const FitRecord> records, double segment_s,
                                         const Parameters& start, std::vector<std::size_t>* owner) {
  std::vector<FitRecord> pieces;
  owner->clear();
  for (std::size_t r = 0; r < records.size(); ++r) {
    const FitRecord& record = records[r];
    const double theta_offset = record.theta_offset.value_or(start.theta_offset.value_or(0.0));
    const double psi_offset = record.psi_offset.value_or(start.psi_offset.value_or(0.0));
    const double motion = MotionAmplitude(record);
    for (const auto& [begin, end] : SegmentBounds(record, segment_s)) {
      FitRecord piece = record;
      piece.begin = begin;
      piece.end = end;
      piece.motion_scale_rad = motion;
      piece.segment_states.clear();
      const std::size_t first = begin;  // (clang before 16 cannot capture a structured binding)
      const auto warm = std::find_if(record.segment_states.begin(), record.segment_states.end(),
                                     [first](const SegmentStart& s) { return s.begin == first; });
      if (begin != record.begin) {
        piece.start_state = warm != record.segment_states.end()
                                ? warm->state
                                : StateFromAngles(*record.data, begin, end, theta_offset, psi_offset);
      }
      pieces.push_back(piece);
      owner->push_back(r);
    }
  }
  return pieces;
}

std::vector<SegmentStart> SegmentStartsFromAngles(const OutputErrorData& data, double segment_s, const Parameters& p) {
  std::vector<SegmentStart> starts;
  if (!(segment_s > 0.0)) return starts;
  FitRecord whole;
  whole.data = &data;
  for (const auto& [begin, end] : SegmentBounds(whole, segment_s)) {
    if (begin == 0) continue;
    starts.push_back({begin, StateFromAngles(data, begin, end, p.theta_offset.value_or(0.0), p.psi_offset.value_or(0.0))});
  }
  return starts;
}

double SegmentedResidualRms(const OutputErrorData& data, const Parameters& p, const State4d& x0, int substeps,
                            std::span<const SegmentStart> segments, const std::optional<Eigen::Vector2d>& disturbance) {
  const std::vector<double> r = OutputErrorResiduals(data, p, x0, substeps, segments, disturbance);
  if (r.empty()) return std::numeric_limits<double>::infinity();
  double squares = 0.0;
  std::size_t counted = 0;
  for (std::size_t k = 0; k < data.size(); ++k) {
    if (!data.excluded.empty() && data.excluded[k] != 0) continue;
    squares += r[2 * k] * r[2 * k] + r[2 * k + 1] * r[2 * k + 1];
    counted += 2;
  }
  const double rms = std::sqrt(squares / static_cast<double>(std::max<std::size_t>(counted, 1)));
  return std::isfinite(rms) ? rms : std::numeric_limits<double>::infinity();
}

}  // namespace hosmid
