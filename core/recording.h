#ifndef HOSMID_CORE_RECORDING_H_
#define HOSMID_CORE_RECORDING_H_

// A recording: sampled gimbal angles and the known control torques (docs/conventions.md §5).
// Torque sample k is zero-order held over [t_k, t_{k+1}) (docs/conventions.md §1). Its
// time stamps are kept as logged; what they are — uniform, rounded to their printed
// digits, jittered, with missed samples or gaps — is core/time_axis.h's to say. Logs in
// other layouts (no header, tabs, degrees, volts, µs) are read through a column map
// (core/column_map.h).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <istream>
#include <string>
#include <string_view>
#include <vector>

#include "core/column_map.h"

namespace hosmid {

/// One column kept from the CSV that hosmid does not use, as the original text.
struct ExtraColumn {
  std::string name;
  std::vector<std::string> cells;
};

/// A record of θ, ψ (rad) and τ1, τ2 (N·m) at times t (s), as logged.
struct Recording {
  std::vector<double> t;
  std::vector<double> theta;
  std::vector<double> psi;
  std::vector<double> tau1;
  std::vector<double> tau2;
  std::vector<ExtraColumn> extra;  // kept and ignored (docs/conventions.md §5)
  // The rotor's spin speed Ω, rad/s, when a column map names a rotor column
  // (core/rotor_momentum.h); empty otherwise. Not written by WriteRecordingCsv (the
  // logged column is kept among the extra ones).
  std::vector<double> rotor_speed_rad_s;

  std::size_t size() const { return t.size(); }
  /// (t_last − t_first) / (N − 1), s: the mean step. Requires size() ≥ 2.
  double sample_time_s() const;
  /// Checks the docs/conventions.md §5 invariants (equal lengths, ≥ 2 rows, finite values, t strictly
  /// increasing). Throws std::invalid_argument with the problem and the data row
  /// (1-based: the first row after the header, or the first line of a file without one);
  /// time that runs backwards or stands still is "row k: time is not strictly increasing:
  /// it runs backwards (…)" / "…: it stands still (…)". Non-uniform stamps are valid:
  /// core/time_axis.h handles them.
  void Validate() const;
};

/// Steps within kMaxRelativeJitter × T (+ the round-off of the stamps) of the median step
/// T are uniform: such stamps are kept bit for bit (core/time_axis.h).
inline constexpr double kMaxRelativeJitter = 1e-9;

/// Rows [begin, end) of `recording`, every column (extra and rotor ones included).
Recording SliceRecording(const Recording& recording, std::size_t begin, std::size_t end);

/// Limits of a recording CSV (docs/conventions.md §5, "Limits"), checked before anything
/// is allocated for the data: a longer line, more lines or a bigger file is rejected with
/// std::invalid_argument naming the limit. Memory: ~0.85 kB per sample for identify
/// (docs/output_error.md), so the row limit bounds it near 3.4 GB.
inline constexpr std::size_t kMaxCsvLineLength = 65536;         // characters per line
inline constexpr std::size_t kMaxRecordingRows = 4'000'000;     // lines after the header
inline constexpr std::uintmax_t kMaxRecordingFileBytes = std::uintmax_t{512} << 20;  // 512 MiB

/// Reads a recording CSV: a header row naming the columns (t, theta, psi, tau1, tau2
/// required, in any order, extra columns kept), then one row per sample. Validates it.
/// With a column map (core/column_map.h) the columns it names are read from where it
/// says, in its units; the separator (comma, tab, semicolon, whitespace) is detected
/// from the first line, and a first line of numbers only is data (no header: then the
/// map must name every column). Without a map a plain CSV reads bit for bit as it always
/// has. Throws std::invalid_argument naming the file, the problem and the row; a folder,
/// a file over the limits above or binary garbage is one such message too.
Recording ReadRecordingCsv(const std::filesystem::path& path, const ColumnMap& columns = {});

/// Reads only the time grid and the torques of a CSV: columns t, tau1, tau2 required
/// (theta, psi and any other columns may be present and are ignored; theta and psi of
/// the result are zero). Same checks, messages and column map as ReadRecordingCsv.
Recording ReadTorqueCsv(const std::filesystem::path& path, const ColumnMap& columns = {});

/// ReadRecordingCsv and ReadTorqueCsv from a stream (e.g. a string): `name` stands for
/// the file name in the messages. The line, row and byte limits hold as they are read.
Recording ParseRecordingCsv(std::istream& in, std::string_view name, const ColumnMap& columns = {});
Recording ParseTorqueCsv(std::istream& in, std::string_view name, const ColumnMap& columns = {});

/// Writes t, theta, psi, tau1, tau2, then the extra columns, with round-trip precision.
/// The file appears atomically (written to a temporary, then renamed).
void WriteRecordingCsv(const std::filesystem::path& path, const Recording& recording);

/// Writes named numeric columns of equal length as CSV, atomically.
void WriteCsvColumns(const std::filesystem::path& path, const std::vector<std::string>& names,
                     const std::vector<const std::vector<double>*>& columns);

/// Writes `contents` to `path` through a temporary file in the same folder, then renames
/// it: readers never see a half-written file. Throws std::runtime_error on I/O failure.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& contents);

}  // namespace hosmid

#endif  // HOSMID_CORE_RECORDING_H_
