#ifndef HOSMID_CORE_RECORDING_H_
#define HOSMID_CORE_RECORDING_H_

// A recording: sampled gimbal angles and the known control torques (docs/conventions.md §5).
// Torque sample k is zero-order held over [t_k, t_{k+1}) (docs/conventions.md §1).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <istream>
#include <string>
#include <string_view>
#include <vector>

namespace hosmid {

/// One column kept from the CSV that hosmid does not use, as the original text.
struct ExtraColumn {
  std::string name;
  std::vector<std::string> cells;
};

/// Uniformly sampled record of θ, ψ (rad) and τ1, τ2 (N·m) at times t (s).
struct Recording {
  std::vector<double> t;
  std::vector<double> theta;
  std::vector<double> psi;
  std::vector<double> tau1;
  std::vector<double> tau2;
  std::vector<ExtraColumn> extra;  // kept and ignored (docs/conventions.md §5)

  std::size_t size() const { return t.size(); }
  /// (t_last − t_first) / (N − 1), s. Requires size() ≥ 2.
  double sample_time_s() const;
  /// Checks the docs/conventions.md §5 invariants (equal lengths, ≥ 2 rows, finite values, t strictly
  /// increasing, uniform up to kMaxRelativeJitter). Throws std::invalid_argument with
  /// the problem and the data row (1-based, the header is row 0 of the file).
  void Validate() const;
};

/// Largest allowed |Δt_k − Δt| / Δt (docs/conventions.md §5).
inline constexpr double kMaxRelativeJitter = 1e-9;

/// Limits of a recording CSV (docs/conventions.md §5, "Limits"), checked before anything
/// is allocated for the data: a longer line, more lines or a bigger file is rejected with
/// std::invalid_argument naming the limit. Memory: ~0.85 kB per sample for identify
/// (docs/output_error.md), so the row limit bounds it near 3.4 GB.
inline constexpr std::size_t kMaxCsvLineLength = 65536;         // characters per line
inline constexpr std::size_t kMaxRecordingRows = 4'000'000;     // lines after the header
inline constexpr std::uintmax_t kMaxRecordingFileBytes = std::uintmax_t{512} << 20;  // 512 MiB

/// Reads a recording CSV: a header row naming the columns (t, theta, psi, tau1, tau2
/// required, in any order, extra columns kept), then one row per sample. Validates it.
/// Throws std::invalid_argument naming the file, the problem and the row; a folder, a
/// file over the limits above or binary garbage is one such message too.
Recording ReadRecordingCsv(const std::filesystem::path& path);

/// Reads only the time grid and the torques of a CSV: columns t, tau1, tau2 required
/// (theta, psi and any other columns may be present and are ignored; theta and psi of
/// the result are zero). Same checks and messages as ReadRecordingCsv.
Recording ReadTorqueCsv(const std::filesystem::path& path);

/// ReadRecordingCsv and ReadTorqueCsv from a stream (e.g. a string): `name` stands for
/// the file name in the messages. The line, row and byte limits hold as they are read.
Recording ParseRecordingCsv(std::istream& in, std::string_view name);
Recording ParseTorqueCsv(std::istream& in, std::string_view name);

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
