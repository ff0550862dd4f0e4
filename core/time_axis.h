#ifndef HOSMID_CORE_TIME_AXIS_H_
#define HOSMID_CORE_TIME_AXIS_H_

// The time axis of a record as logged (docs/conventions.md §5, "Time stamps"; the
// thresholds and why: docs/conventions.md §5, "Time stamps"). With T the median step:
//
//   uniform   every step within kMaxRelativeJitter × T of T (or of m T across m − 1
//             missed samples): the stamps are kept bit for bit;
//   rounded   the stamps are a uniform grid t0 + kT rounded to their printed digits
//             (%.6f at 3 kHz: steps 0.000333 / 0.000334; integer µs; %.9g): every
//             |t_k − (a + b n_k)| of the least-squares line within q_k (½ + 2/√N), q_k
//             the stamp's own decimal quantum (StampQuantum): replaced by that exact grid;
//   jittered  anything else: kept as logged, so that the fit integrates each interval
//             as it happened under the zero-order hold (core/zoh_integrator.h).
//
// A step of m = round(Δt/T) ∈ [2, kMaxBridgedSteps] periods (1.5 T ≤ Δt < 5.5 T) holds
// m − 1 missed samples: bridged — the missing instants are inserted (the angles
// interpolated by the cubic through the four nearest logged samples, the torque of the
// row before held, so the zero-order hold is unchanged) and marked `inserted`, for the
// fit to leave out. A longer step is a gap: the log is split there into pieces, each a
// record of the same log (its own initial state, the log's offsets). Pieces shorter than
// min_piece_samples are dropped with a note (unless none would remain: then the longest
// stays). Time running backwards or standing still is an error naming the row
// (Recording::Validate).
//
// The differentiators take a piece as uniform at its mean step (≈ T): under jitter that
// is an approximation of order the jitter (they only feed the equation-error start; the
// output-error fit integrates the stamps as logged).

#include <cstddef>
#include <string>
#include <vector>

#include "core/recording.h"

namespace hosmid {

/// Steps of round(Δt / T) periods up to this are bridged (missed samples); longer ones are gaps.
inline constexpr long kMaxBridgedSteps = 5;
/// Pieces of a split log with fewer samples than this are dropped: too short for a
/// differentiator to converge and for an initial state of their own.
inline constexpr std::size_t kMinPieceSamples = 100;

struct TimeAxisOptions {
  // Insert the missed samples of each bridged step (identify, differentiate: the
  // differentiators need a uniform step). Off (validate): a bridged step stays one long
  // interval, integrated as it happened.
  bool insert_missed_samples = true;
  std::size_t min_piece_samples = kMinPieceSamples;  // samples (logged rows)
};

enum class TimeStamps { kUniform, kRounded, kJittered };
const char* ToString(TimeStamps stamps);  // "uniform", "rounded", "jittered"

/// What a log's time axis is and what was done to it.
struct TimeAxisReport {
  TimeStamps stamps = TimeStamps::kUniform;  // the log's worst piece (jittered > rounded > uniform)
  double nominal_step_s = 0.0;    // T, the median step, s
  double resolution_s = 0.0;      // print resolution: 10th percentile of the stamps' decimal quanta, s (0: full precision)
  double jitter_rms_s = 0.0;      // RMS of Δt − T over the regular steps of jittered pieces, s (0 otherwise)
  double max_jitter_s = 0.0;      // the largest |Δt − T| among them, s
  std::size_t rows = 0;           // logged rows
  std::size_t bridged_steps = 0;  // steps of 2–5 T
  std::size_t bridged_samples = 0;  // the samples missing in them (inserted when bridging)
  std::size_t gaps = 0;           // steps over 5 T: the log was split there
  std::size_t pieces = 1;         // records the log became
  std::size_t dropped_pieces = 0;  // pieces too short, left out
  std::size_t dropped_rows = 0;    // their rows
  std::vector<std::string> notes;  // one line per gap and per dropped piece

  bool rounded() const { return stamps == TimeStamps::kRounded; }
  /// Whether anything but uniform stamps in one piece was seen (the report prints it then).
  bool Remarkable() const { return stamps != TimeStamps::kUniform || bridged_steps > 0 || gaps > 0; }
  /// One line: "stamps jittered (RMS 0.45 ms = 2.2 % of T = 20 ms; kept as logged), 31 missed samples bridged".
  std::string Describe() const;
  /// A JSON object: {"stamps", "rounded", "nominal_step_s", "resolution_s", "jitter_rms_s",
  /// "max_jitter_s", "rows", "bridged_steps", "bridged_samples", "gaps", "pieces",
  /// "dropped_pieces", "dropped_rows", "notes"}.
  std::string ToJson() const;
};

/// One record of a log: a piece between its gaps.
struct RecordPiece {
  std::string name;     // the log's name, with " (rows F-L)" when the log has several pieces
  std::string log;      // the log's name: pieces of one log share its sensor offsets
  Recording recording;  // its rows: stamps as used (the exact grid when rounded), missed samples inserted
  std::vector<unsigned char> inserted;  // per sample of `recording`: nonzero = inserted (not logged); empty = none
  std::size_t first_row = 1;  // its first and last logged rows in the log (1-based data rows)
  std::size_t last_row = 0;
  TimeAxisReport time_axis;   // the log's report
};

/// The time axis of `log` analysed and arranged as above: its pieces in order (at least
/// one), each named after `name`. Throws std::invalid_argument as Recording::Validate.
std::vector<RecordPiece> PiecesOfLog(const Recording& log, const std::string& name,
                                     const TimeAxisOptions& options = {});

/// validate's record of a log: its longest piece (the first of equal ones), missed samples
/// not inserted (the model is simulated over each interval as it happened).
RecordPiece LongestPiece(const Recording& log, const std::string& name);

/// The coarsest power of ten (10³ … 10⁻¹⁸ s) of which t is a multiple to within its double
/// rounding — the print resolution of a stamp written in decimal and read back (µs and ms
/// are divided, not multiplied, into s by the column map so that this survives); 0 for a
/// stamp with more than ~11 significant digits (full precision); +∞ for t = 0 (any).
double StampQuantum(double t);

}  // namespace hosmid

#endif  // HOSMID_CORE_TIME_AXIS_H_
