#ifndef HOSMID_SOLVERS_FIT_SEGMENTS_H_
#define HOSMID_SOLVERS_FIT_SEGMENTS_H_

// Multiple shooting (docs/output_error.md, "Segments"): a record cut into shooting
// intervals, each simulated from its own x(t_begin), all sharing the gyroscope's
// parameters and their log's offsets. The segments of a record are FitRecords of the
// one several-record fit (solvers/output_error_fit.h), not a second fit problem.

#include <cstddef>
#include <span>
#include <utility>
#include <vector>

#include "core/dynamics.h"
#include "core/parameters.h"
#include "solvers/output_error_fit.h"

namespace hosmid {

/// Samples of the quadratic fit that estimates a state from the measured angles.
inline constexpr std::size_t kStateFromAnglesSamples = 8;

/// The sample ranges [begin, end) of a record cut into n pieces of equal duration, n the
/// nearest whole number of segment_s in its duration (at least 1), fewer where a piece
/// would hold less than kMinOutputErrorSamples samples. segment_s ≤ 0: the record whole.
std::vector<std::pair<std::size_t, std::size_t>> SegmentBounds(const FitRecord& record, double segment_s);

/// x(t_begin) from the measured angles alone: per channel a quadratic least-squares fit
/// over the first `samples` samples of [begin, end) (glitch samples left out), its value
/// less the offset and its slope. A start, not an estimate: the fit refines it.
State4d StateFromAngles(const OutputErrorData& data, std::size_t begin, std::size_t end, double theta_offset,
                        double psi_offset, std::size_t samples = kStateFromAnglesSamples);

/// The records cut into their segments (SegmentBounds), in order: each segment keeps its
/// record's log, weight and offsets' start; the first of a record starts from the
/// record's start_state, the others from the record's segment_states where one begins
/// there, else from StateFromAngles (offsets of `start` or the record's). `owner[i]` is
/// the index of segment i's record.
std::vector<FitRecord> SplitIntoSegments(std::span<const FitRecord> records, double segment_s,
                                         const Parameters& start, std::vector<std::size_t>* owner);

/// The starts of a whole record's segments after the first (SegmentBounds of the record
/// [0, N)), each x from StateFromAngles with p's offsets; empty for segment_s ≤ 0.
std::vector<SegmentStart> SegmentStartsFromAngles(const OutputErrorData& data, double segment_s, const Parameters& p);

/// RMS of the residuals of OutputErrorResiduals(data, p, x0, substeps, segments,
/// disturbance) over the included samples, rad; +∞ if the model diverges.
double SegmentedResidualRms(const OutputErrorData& data, const Parameters& p, const State4d& x0, int substeps,
                            std::span<const SegmentStart> segments,
                            const std::optional<Eigen::Vector2d>& disturbance = std::nullopt);

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_FIT_SEGMENTS_H_
