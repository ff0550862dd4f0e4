#ifndef HOSMID_CORE_COLUMN_MAP_H_
#define HOSMID_CORE_COLUMN_MAP_H_

// Records in other layouts (docs/conventions.md §5, "Column map"): which column of a
// log holds t, θ, ψ, τ1, τ2 (and the rotor's speed), by header name or 0-based index, in
// which unit, with which sign and scale — and the layout of the text itself: the
// separator (comma, tab, semicolon or runs of whitespace) and whether the first row is a
// header (a first row of numbers only is data, and so is one with numbers in every
// column the map names by index when it names all it needs so).
//
//   t=11:us,theta=4:deg,psi=-2:deg,tau1=10:V*0.030272,tau2=-9:V*0.045408,rotor=7:rpm
//
// Entry KEY=[-]SOURCE[:UNIT][*SCALE]; SI value = sign × SCALE × unit factor × cell.
// Units: t s (default) | ms | us; theta, psi rad (default) | deg | counts:N (N per
// revolution); tau1, tau2 N·m (default; also Nm, N.m) | V | A (V and A need a *SCALE,
// the N·m per volt or ampere); rotor rad/s (default) | rpm. SOURCE is a 0-based column
// index (digits) or a header name (without ',', '=', ':', '*' and not starting with '-').

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hosmid {

/// The columns a record file can give, in the order of kRecordColumnNames.
enum class RecordColumn : std::size_t { kTime, kTheta, kPsi, kTau1, kTau2, kRotor };
inline constexpr std::size_t kRecordColumnCount = 6;
/// Their keys in a column map and their names in a header.
inline constexpr std::array<const char*, kRecordColumnCount> kRecordColumnNames = {
    "t", "theta", "psi", "tau1", "tau2", "rotor"};

/// Where one record column comes from and how its cells become SI values.
struct ColumnSource {
  std::string entry;                 // the map's entry as written, for messages
  std::string name;                  // the header name, or "" when given by index
  std::optional<std::size_t> index;  // the 0-based column, when given by index
  std::string unit;                  // as written ("us", "deg", "counts:4096", "V", …)
  double divisor = 1.0;  // the cell is divided by it first (ms 1e3, us 1e6: decimal stamps stay decimal)
  double factor = 1.0;   // then multiplied by sign × scale × the unit's factor to SI

  /// The SI value of a cell's number: (cell / divisor) × factor.
  double ToSi(double cell) const { return (cell / divisor) * factor; }
};

/// A parsed column map; empty (the default) reads the columns by their header names in SI
/// units, as a plain recording CSV (docs/conventions.md §5).
class ColumnMap {
 public:
  ColumnMap() = default;
  /// Parses `text` (the syntax above; "" = empty). Throws std::invalid_argument naming the
  /// entry and the problem: an unknown key or unit, a key given twice, V or A without a
  /// scale, a sign on t, a scale that is not a finite nonzero number.
  static ColumnMap Parse(std::string_view text);

  bool empty() const { return text_.empty(); }
  const std::string& text() const { return text_; }
  const std::optional<ColumnSource>& source(RecordColumn column) const {
    return sources_[static_cast<std::size_t>(column)];
  }

 private:
  std::array<std::optional<ColumnSource>, kRecordColumnCount> sources_;
  std::string text_;
};

/// The separator of a file's cells.
enum class Separator { kComma, kTab, kSemicolon, kWhitespace };
const char* ToString(Separator separator);  // "comma", "tab", "semicolon", "whitespace"

/// The separator of a file from its first line: a comma if it has one, else a tab, else
/// a semicolon, else runs of spaces and tabs.
Separator DetectSeparator(std::string_view first_line);

/// The cells of `line`, each without surrounding spaces, tabs, '\r' and '"'. Whitespace:
/// runs of spaces and tabs separate, leading and trailing ones are ignored.
std::vector<std::string> SplitCells(std::string_view line, Separator separator);

/// `text` without surrounding spaces, tabs, '\r' and '"' (a cell as SplitCells gives it).
std::string TrimCell(std::string_view text);

/// Parses a whole cell as a double ('+' allowed); false if it is not a number.
bool ParseCellNumber(const std::string& cell, double* value);

/// Where each record column is in the rows of a file, resolved from its first line.
struct ColumnLayout {
  Separator separator = Separator::kComma;
  bool header = true;     // the first line names the columns (else it is data row 1)
  std::size_t cells = 0;  // cells per row
  // The 0-based column of each RecordColumn, nullopt when the file does not give it.
  std::array<std::optional<std::size_t>, kRecordColumnCount> index;
  // The map's conversion of each column (nullopt: the cell is the SI value itself).
  std::array<std::optional<ColumnSource>, kRecordColumnCount> conversion;
  std::vector<std::size_t> extra_index;  // the other columns, kept as text
  std::vector<std::string> extra_names;  // their header names, or "column_N" without a header
};

/// The layout of a file whose first line is `first_line`, under `map`. Required: t, tau1,
/// tau2 and, unless `torques_only`, theta and psi — from the map, else by their names in
/// the header; the rotor only from the map. Throws std::invalid_argument: a missing or
/// duplicated column, a map entry naming a column the file lacks, two entries on one
/// column, and a file without a header and without a map ("no header row … --columns").
ColumnLayout ResolveColumnLayout(const std::string& first_line, const ColumnMap& map, bool torques_only);

}  // namespace hosmid

#endif  // HOSMID_CORE_COLUMN_MAP_H_
