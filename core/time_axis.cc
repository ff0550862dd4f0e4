#include "core/time_axis.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace hosmid {
namespace {

constexpr double kEpsilon = std::numeric_limits<double>::epsilon();

double Median(std::vector<double> v) {
  const auto middle = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), middle, v.end());
  return *middle;
}

// The q-quantile (nearest rank below) of v, not empty.
double Quantile(std::vector<double> v, double q) {
  const auto rank = v.begin() + static_cast<std::ptrdiff_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), rank, v.end());
  return *rank;
}

// Logged rows [begin, end) of a log: one piece between its gaps.
struct Range {
  std::size_t begin = 0;
  std::size_t end = 0;
  std::size_t size() const { return end - begin; }
};

// The weighted least-squares line t ≈ t̄ + slope (n − n̄) through a piece's stamps over
// their grid indices n, each stamp weighted by 1/q² (q its decimal quantum: %.9g stamps
// near 0 are 10⁴ times finer than those near 10 s), centred (stamps of 1e4 s keep their µs).
struct GridLine {
  double mean_index = 0.0, mean_time = 0.0, slope = 0.0;
  double At(double index) const { return mean_time + slope * (index - mean_index); }
};

GridLine FitGridLine(const std::vector<double>& index, const std::vector<double>& t,
                     const std::vector<double>& quantum, Range r) {
  double finest = std::numeric_limits<double>::infinity();
  for (std::size_t k = r.begin; k < r.end; ++k) {
    if (quantum[k] > 0.0) finest = std::min(finest, quantum[k]);
  }
  std::vector<double> weight(r.size(), 1.0);
  if (std::isfinite(finest)) {
    for (std::size_t k = r.begin; k < r.end; ++k) {
      weight[k - r.begin] = quantum[k] > 0.0 && std::isfinite(quantum[k]) ? std::pow(finest / quantum[k], 2) : 0.0;
    }
  }
  double total = 0.0;
  for (double w : weight) total += w;
  if (!(total > 0.0)) {  // no stamp with a quantum: equal weights
    std::fill(weight.begin(), weight.end(), 1.0);
    total = static_cast<double>(r.size());
  }
  GridLine line;
  for (std::size_t k = r.begin; k < r.end; ++k) {
    line.mean_index += weight[k - r.begin] * index[k] / total;
    line.mean_time += weight[k - r.begin] * t[k] / total;
  }
  double sxy = 0.0, sxx = 0.0;
  for (std::size_t k = r.begin; k < r.end; ++k) {
    const double x = index[k] - line.mean_index;
    sxy += weight[k - r.begin] * x * (t[k] - line.mean_time);
    sxx += weight[k - r.begin] * x * x;
  }
  line.slope = sxx > 0.0 ? sxy / sxx : 0.0;
  return line;
}

// What one piece's stamps are (the header's three cases); *line receives the grid of a
// rounded piece. periods[k]: the step from row k − 1 to k in periods T; index: the grid
// index of each row; quantum: StampQuantum of each stamp.
TimeStamps ClassifyPiece(const std::vector<double>& t, Range r, const std::vector<long>& periods,
                         const std::vector<double>& index, const std::vector<double>& quantum, double step,
                         GridLine* line) {
  const double round_off = 8.0 * kEpsilon * std::max(std::abs(t[r.begin]), std::abs(t[r.end - 1]));
  const double tolerance = kMaxRelativeJitter * step + round_off;
  bool uniform = true;
  for (std::size_t k = r.begin + 1; k < r.end && uniform; ++k) {
    const double m = static_cast<double>(periods[k]);
    uniform = std::abs(t[k] - t[k - 1] - m * step) <= m * tolerance;
  }
  if (uniform) return TimeStamps::kUniform;
  if (r.size() < 3) return TimeStamps::kJittered;
  *line = FitGridLine(index, t, quantum, r);
  // Rounding errors are within ½ q; the fitted line's own error adds ~2/√N q at most.
  const double factor = 0.5 + 2.0 / std::sqrt(static_cast<double>(r.size()));
  for (std::size_t k = r.begin; k < r.end; ++k) {
    if (std::isinf(quantum[k])) continue;  // t = 0: a multiple of any quantum
    const double allowed = quantum[k] * factor + 4.0 * kEpsilon * std::abs(t[k]);
    if (quantum[k] == 0.0 || std::abs(t[k] - line->At(index[k])) > allowed) return TimeStamps::kJittered;
  }
  return TimeStamps::kRounded;
}

// y at `at` by the Lagrange polynomial through the logged samples left − 1 … left + 2
// that lie in the piece (the cubic through the four nearest; fewer at its ends).
double Interpolate(const std::vector<double>& t, const std::vector<double>& y, std::size_t left, Range r,
                   double at) {
  const std::size_t first = left > r.begin ? left - 1 : r.begin;
  const std::size_t last = std::min(left + 3, r.end);
  double value = 0.0;
  for (std::size_t i = first; i < last; ++i) {
    double weight = 1.0;
    for (std::size_t j = first; j < last; ++j) {
      if (j != i) weight *= (at - t[j]) / (t[i] - t[j]);
    }
    value += weight * y[i];
  }
  return value;
}

// The piece of rows r as a record: the stamps `t` (as logged, or the exact grid), and,
// with `insert`, the missed samples of each bridged step inserted after the row before.
RecordPiece MakePiece(const Recording& log, const std::vector<double>& t, Range r, const std::vector<long>& periods,
                      bool insert) {
  RecordPiece piece;
  piece.first_row = r.begin + 1;
  piece.last_row = r.end;
  bool bridged = false;
  for (std::size_t k = r.begin + 1; k < r.end; ++k) bridged = bridged || periods[k] > 1;
  Recording& out = piece.recording;
  if (!insert || !bridged) {
    out = SliceRecording(log, r.begin, r.end);
    std::copy(t.begin() + static_cast<std::ptrdiff_t>(r.begin), t.begin() + static_cast<std::ptrdiff_t>(r.end),
              out.t.begin());
    return piece;
  }
  const bool rotor = !log.rotor_speed_rad_s.empty();
  for (const ExtraColumn& c : log.extra) out.extra.push_back({c.name, {}});
  auto push = [&](std::size_t row, double time, double theta, double psi, bool inserted) {
    out.t.push_back(time);
    out.theta.push_back(theta);
    out.psi.push_back(psi);
    out.tau1.push_back(log.tau1[row]);  // an inserted sample holds the torque of the row before
    out.tau2.push_back(log.tau2[row]);
    if (rotor) out.rotor_speed_rad_s.push_back(log.rotor_speed_rad_s[row]);
    for (std::size_t e = 0; e < log.extra.size(); ++e) {
      out.extra[e].cells.push_back(inserted ? std::string() : log.extra[e].cells[row]);
    }
    piece.inserted.push_back(inserted ? 1 : 0);
  };
  for (std::size_t k = r.begin; k < r.end; ++k) {
    if (k > r.begin && periods[k] > 1) {
      const auto m = static_cast<double>(periods[k]);
      for (long i = 1; i < periods[k]; ++i) {
        const double at = t[k - 1] + static_cast<double>(i) * (t[k] - t[k - 1]) / m;
        push(k - 1, at, Interpolate(t, log.theta, k - 1, r, at), Interpolate(t, log.psi, k - 1, r, at), true);
      }
    }
    push(k, t[k], log.theta[k], log.psi[k], false);
  }
  return piece;
}

// The log's ranges between its gaps, the short ones dropped (with their notes).
std::vector<Range> PieceRanges(const std::vector<double>& t, const std::vector<long>& periods, double step,
                               std::size_t min_samples, TimeAxisReport* report) {
  std::vector<Range> ranges{{0, t.size()}};
  for (std::size_t k = 1; k < t.size(); ++k) {
    if (periods[k] <= kMaxBridgedSteps) continue;
    ++report->gaps;
    report->notes.push_back(fmt::format("gap of {:.6g} s ({:.4g} T) after row {}: the log is split there",
                                        t[k] - t[k - 1], (t[k] - t[k - 1]) / step, k));
    ranges.back().end = k;
    ranges.push_back({k, t.size()});
  }
  if (ranges.size() == 1) return ranges;
  std::vector<Range> kept;
  for (const Range& r : ranges) {
    if (r.size() >= min_samples) kept.push_back(r);
  }
  if (kept.empty()) {
    kept.push_back(*std::max_element(ranges.begin(), ranges.end(),
                                     [](const Range& a, const Range& b) { return a.size() < b.size(); }));
  }
  for (const Range& r : ranges) {
    if (std::find_if(kept.begin(), kept.end(), [&](const Range& k) { return k.begin == r.begin; }) != kept.end()) {
      continue;
    }
    ++report->dropped_pieces;
    report->dropped_rows += r.size();
    report->notes.push_back(fmt::format("rows {}-{} ({} samples) left out: too short for a fit (fewer than {})",
                                        r.begin + 1, r.end, r.size(), min_samples));
  }
  return kept;
}

}  // namespace

const char* ToString(TimeStamps stamps) {
  switch (stamps) {
    case TimeStamps::kUniform: return "uniform";
    case TimeStamps::kRounded: return "rounded";
    case TimeStamps::kJittered: return "jittered";
  }
  return "?";
}

double StampQuantum(double t) {
  if (t == 0.0) return std::numeric_limits<double>::infinity();
  for (int p = 3; p >= -18; --p) {
    const double q = std::pow(10.0, p);
    const double multiple = std::abs(t) / q;
    const double slack = 16.0 * kEpsilon * multiple;
    if (slack > 1e-3) return 0.0;  // more digits than a double tells apart from rounding
    if (std::abs(multiple - std::nearbyint(multiple)) <= slack) return q;
  }
  return 0.0;
}

std::vector<RecordPiece> PiecesOfLog(const Recording& log, const std::string& name, const TimeAxisOptions& options) {
  log.Validate();
  const std::size_t n = log.size();
  const std::vector<double>& t = log.t;
  std::vector<double> steps(n - 1);
  for (std::size_t k = 1; k < n; ++k) steps[k - 1] = t[k] - t[k - 1];
  TimeAxisReport report;
  report.rows = n;
  const double step = Median(steps);
  report.nominal_step_s = step;
  std::vector<long> periods(n, 1);  // periods[k]: the step into row k, in periods T
  std::vector<double> index(n, 0.0);  // the grid index of each row within its piece
  for (std::size_t k = 1; k < n; ++k) periods[k] = std::max(1L, std::lround(std::min(steps[k - 1] / step, 1e9)));
  std::vector<double> quantum(n);
  std::vector<double> quanta;
  for (std::size_t k = 0; k < n; ++k) {
    quantum[k] = StampQuantum(t[k]);
    if (quantum[k] > 0.0 && std::isfinite(quantum[k])) quanta.push_back(quantum[k]);
  }
  // The finest quantum most stamps need (a stamp that happens to be round has a coarser
  // one). Full-precision stamps (shortest round trip of a double) have none; a few of
  // them fall near a multiple of 10⁻¹⁵ by chance.
  report.resolution_s = 2 * quanta.size() < n ? 0.0 : Quantile(quanta, 0.1);
  const std::vector<Range> ranges = PieceRanges(t, periods, step, options.min_piece_samples, &report);
  std::vector<double> used = t;  // the stamps as used: the exact grid of rounded pieces
  std::vector<RecordPiece> pieces;
  double jitter_sum = 0.0;
  std::size_t jitter_count = 0;
  for (const Range& r : ranges) {
    for (std::size_t k = r.begin + 1; k < r.end; ++k) index[k] = index[k - 1] + static_cast<double>(periods[k]);
    GridLine line;
    const TimeStamps stamps = ClassifyPiece(t, r, periods, index, quantum, step, &line);
    report.stamps = std::max(report.stamps, stamps);
    for (std::size_t k = r.begin + 1; k < r.end; ++k) {
      if (periods[k] > 1) {
        ++report.bridged_steps;
        report.bridged_samples += static_cast<std::size_t>(periods[k] - 1);
      } else if (stamps == TimeStamps::kJittered) {
        const double jitter = steps[k - 1] - step;
        jitter_sum += jitter * jitter;
        ++jitter_count;
        report.max_jitter_s = std::max(report.max_jitter_s, std::abs(jitter));
      }
    }
    if (stamps == TimeStamps::kRounded) {
      for (std::size_t k = r.begin; k < r.end; ++k) used[k] = line.At(index[k]);
    }
    pieces.push_back(MakePiece(log, used, r, periods, options.insert_missed_samples));
  }
  report.jitter_rms_s = jitter_count > 0 ? std::sqrt(jitter_sum / static_cast<double>(jitter_count)) : 0.0;
  report.pieces = pieces.size();
  for (RecordPiece& piece : pieces) {
    piece.log = name;
    piece.name = pieces.size() == 1 ? name : fmt::format("{} (rows {}-{})", name, piece.first_row, piece.last_row);
    piece.time_axis = report;
  }
  return pieces;
}

RecordPiece LongestPiece(const Recording& log, const std::string& name) {
  std::vector<RecordPiece> pieces = PiecesOfLog(log, name, {.insert_missed_samples = false});
  std::size_t longest = 0;
  for (std::size_t i = 1; i < pieces.size(); ++i) {
    if (pieces[i].recording.size() > pieces[longest].recording.size()) longest = i;
  }
  return std::move(pieces[longest]);
}

std::string TimeAxisReport::Describe() const {
  std::string out;
  const double t = nominal_step_s;
  switch (stamps) {
    case TimeStamps::kUniform:
      out = fmt::format("stamps uniform (T = {:.6g} s)", t);
      break;
    case TimeStamps::kRounded:
      out = fmt::format("stamps rounded to {:.3g} s: replaced by the exact grid (T = {:.6g} s)", resolution_s, t);
      break;
    case TimeStamps::kJittered:
      out = fmt::format("stamps jittered (RMS {:.3g} s = {:.3g} % of T = {:.6g} s, at most {:.3g} s): kept as logged",
                        jitter_rms_s, 100.0 * jitter_rms_s / t, t, max_jitter_s);
      break;
  }
  if (bridged_samples > 0) {
    out += fmt::format("; {} missed sample{} bridged", bridged_samples, bridged_samples == 1 ? "" : "s");
  }
  if (gaps > 0) out += fmt::format("; {} gap{}: {} records", gaps, gaps == 1 ? "" : "s", pieces);
  if (dropped_pieces > 0) {
    out += fmt::format(" ({} piece{} of {} rows left out: too short)", dropped_pieces, dropped_pieces == 1 ? "" : "s",
                       dropped_rows);
  }
  return out;
}

std::string TimeAxisReport::ToJson() const {
  const nlohmann::json object = {{"stamps", ToString(stamps)},
                                 {"rounded", rounded()},
                                 {"nominal_step_s", nominal_step_s},
                                 {"resolution_s", resolution_s},
                                 {"jitter_rms_s", jitter_rms_s},
                                 {"max_jitter_s", max_jitter_s},
                                 {"rows", rows},
                                 {"bridged_steps", bridged_steps},
                                 {"bridged_samples", bridged_samples},
                                 {"gaps", gaps},
                                 {"pieces", pieces},
                                 {"dropped_pieces", dropped_pieces},
                                 {"dropped_rows", dropped_rows},
                                 {"notes", notes}};
  return object.dump();
}

}  // namespace hosmid
