#include "core/column_map.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

#include "core/file_checks.h"

namespace hosmid {
namespace {

bool IsTrimmed(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '"'; }

std::string Trim(std::string_view s) {
  std::size_t b = 0;
  std::size_t e = s.size();
  while (b < e && IsTrimmed(s[b])) ++b;
  while (e > b && IsTrimmed(s[e - 1])) --e;
  return std::string(s.substr(b, e - b));
}

std::invalid_argument EntryError(std::string_view entry, const std::string& what) {
  return std::invalid_argument(fmt::format("column map entry '{}': {}", QuoteForMessage(entry), what));
}

// The unit of column `key` (its factor to SI, or the divisor of a time unit). Throws
// naming the known units.
void ApplyUnit(RecordColumn key, std::string_view unit, std::string_view entry, ColumnSource* s) {
  constexpr double kPi = std::numbers::pi;
  switch (key) {
    case RecordColumn::kTime:
      if (unit == "s") return;
      if (unit == "ms") s->divisor = 1e3;
      else if (unit == "us" || unit == "\u00b5s") s->divisor = 1e6;
      else throw EntryError(entry, fmt::format("unknown unit '{}' for t (known: s, ms, us)", unit));
      return;
    case RecordColumn::kTheta:
    case RecordColumn::kPsi:
      if (unit == "rad") return;
      if (unit == "deg") {
        s->factor *= kPi / 180.0;
        return;
      }
      if (unit.starts_with("counts:")) {
        double per_revolution = 0.0;
        if (!ParseCellNumber(std::string(unit.substr(7)), &per_revolution) || !(per_revolution > 0.0) ||
            !std::isfinite(per_revolution)) {
          throw EntryError(entry, fmt::format("'{}': counts:N needs N, the counts per revolution, a positive "
                                              "number", unit));
        }
        s->factor *= 2.0 * kPi / per_revolution;
        return;
      }
      throw EntryError(entry, fmt::format("unknown unit '{}' for {} (known: rad, deg, counts:N)", unit,
                                          kRecordColumnNames[static_cast<std::size_t>(key)]));
    case RecordColumn::kTau1:
    case RecordColumn::kTau2:
      if (unit == "N\u00b7m" || unit == "Nm" || unit == "N.m" || unit == "V" || unit == "A") return;
      throw EntryError(entry, fmt::format("unknown unit '{}' for {} (known: N\u00b7m or Nm, V*SCALE, A*SCALE)",
                                          unit, kRecordColumnNames[static_cast<std::size_t>(key)]));
    case RecordColumn::kRotor:
      if (unit == "rad/s") return;
      if (unit == "rpm") {
        s->factor *= 2.0 * kPi / 60.0;
        return;
      }
      throw EntryError(entry, fmt::format("unknown unit '{}' for rotor (known: rad/s, rpm)", unit));
  }
}

// One entry KEY=[-]SOURCE[:UNIT][*SCALE] into *key and *source.
void ParseEntry(const std::string& entry, RecordColumn* key, ColumnSource* source) {
  const std::size_t equals = entry.find('=');
  if (equals == std::string::npos) {
    throw EntryError(entry, "expected KEY=SOURCE[:UNIT][*SCALE], e.g. 'theta=4:deg'");
  }
  const std::string name = Trim(std::string_view(entry).substr(0, equals));
  std::size_t k = 0;
  while (k < kRecordColumnCount && name != kRecordColumnNames[k]) ++k;
  if (k == kRecordColumnCount) {
    throw EntryError(entry, fmt::format("unknown key '{}' (known: t, theta, psi, tau1, tau2, rotor)",
                                        QuoteForMessage(name)));
  }
  *key = static_cast<RecordColumn>(k);
  ColumnSource& s = *source;
  s.entry = entry;
  std::string rest = Trim(std::string_view(entry).substr(equals + 1));
  if (rest.starts_with('-')) {
    if (*key == RecordColumn::kTime) throw EntryError(entry, "t takes no sign (time runs forward)");
    s.factor = -1.0;
    rest = Trim(std::string_view(rest).substr(1));
  }
  const std::size_t star = rest.find('*');
  std::string scale_text;
  if (star != std::string::npos) {
    scale_text = Trim(std::string_view(rest).substr(star + 1));
    rest = Trim(std::string_view(rest).substr(0, star));
  }
  const std::size_t colon = rest.find(':');
  s.unit = colon == std::string::npos ? "" : Trim(std::string_view(rest).substr(colon + 1));
  const std::string column = Trim(std::string_view(rest).substr(0, colon));
  if (column.empty()) throw EntryError(entry, "no column (a 0-based index or a header name)");
  if (column.find_first_not_of("0123456789") == std::string::npos) {
    std::size_t index = 0;
    const auto [end, error] = std::from_chars(column.data(), column.data() + column.size(), index);
    if (error != std::errc() || end != column.data() + column.size()) {
      throw EntryError(entry, fmt::format("column index '{}' is too large", column));
    }
    s.index = index;
  } else {
    s.name = column;
  }
  if (colon != std::string::npos && s.unit.empty()) throw EntryError(entry, "empty unit after ':'");
  if (!s.unit.empty()) ApplyUnit(*key, s.unit, entry, &s);
  if (star != std::string::npos) {
    double scale = 0.0;
    if (!ParseCellNumber(scale_text, &scale) || !std::isfinite(scale) || scale == 0.0) {
      throw EntryError(entry, fmt::format("scale '{}' is not a finite nonzero number", QuoteForMessage(scale_text)));
    }
    s.factor *= scale;
  } else if (s.unit == "V" || s.unit == "A") {
    throw EntryError(entry, fmt::format("a torque in {} needs its torque constant as a scale, N\u00b7m per {} "
                                        "(e.g. '{}*0.03')",
                                        s.unit, s.unit, entry));
  }
}

// The index of `name` among `cells`; nullopt if absent. Throws if it appears twice.
std::optional<std::size_t> FindInHeader(const std::vector<std::string>& cells, const std::string& name) {
  std::optional<std::size_t> found;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (cells[i] != name) continue;
    if (found) throw std::invalid_argument(fmt::format("column '{}' appears twice", name));
    found = i;
  }
  return found;
}

}  // namespace

ColumnMap ColumnMap::Parse(std::string_view text) {
  ColumnMap map;
  const std::string all = Trim(text);
  if (all.empty()) return map;
  std::size_t start = 0;
  while (start <= all.size()) {
    const std::size_t comma = std::min(all.find(',', start), all.size());
    const std::string entry = Trim(std::string_view(all).substr(start, comma - start));
    if (entry.empty()) {
      throw std::invalid_argument(fmt::format("column map '{}': an empty entry (entries are separated by ',')",
                                              QuoteForMessage(all)));
    }
    RecordColumn key{};
    ColumnSource source;
    ParseEntry(entry, &key, &source);
    std::optional<ColumnSource>& slot = map.sources_[static_cast<std::size_t>(key)];
    if (slot) {
      throw EntryError(entry, fmt::format("{} is mapped twice (also '{}')",
                                          kRecordColumnNames[static_cast<std::size_t>(key)], slot->entry));
    }
    slot = std::move(source);
    start = comma + 1;
  }
  map.text_ = all;
  return map;
}

const char* ToString(Separator separator) {
  switch (separator) {
    case Separator::kComma: return "comma";
    case Separator::kTab: return "tab";
    case Separator::kSemicolon: return "semicolon";
    case Separator::kWhitespace: return "whitespace";
  }
  return "?";
}

Separator DetectSeparator(std::string_view first_line) {
  if (first_line.find(',') != std::string_view::npos) return Separator::kComma;
  if (first_line.find('\t') != std::string_view::npos) return Separator::kTab;
  if (first_line.find(';') != std::string_view::npos) return Separator::kSemicolon;
  return Separator::kWhitespace;
}

std::vector<std::string> SplitCells(std::string_view line, Separator separator) {
  std::vector<std::string> cells;
  if (separator == Separator::kWhitespace) {
    std::size_t k = 0;
    while (true) {
      while (k < line.size() && (line[k] == ' ' || line[k] == '\t' || line[k] == '\r')) ++k;
      if (k == line.size()) break;
      const std::size_t begin = k;
      while (k < line.size() && line[k] != ' ' && line[k] != '\t' && line[k] != '\r') ++k;
      cells.push_back(Trim(line.substr(begin, k - begin)));
    }
    if (cells.empty()) cells.emplace_back();  // a blank line is one empty cell, as with a separator
    return cells;
  }
  const char c = separator == Separator::kComma ? ',' : separator == Separator::kTab ? '\t' : ';';
  std::size_t start = 0;
  while (true) {
    const std::size_t next = line.find(c, start);
    cells.push_back(Trim(line.substr(start, next == std::string_view::npos ? std::string_view::npos : next - start)));
    if (next == std::string_view::npos) break;
    start = next + 1;
  }
  return cells;
}

std::string TrimCell(std::string_view text) { return Trim(text); }

bool ParseCellNumber(const std::string& cell, double* value) {
  if (cell.empty()) return false;
  const char* first = cell.data();
  const char* last = cell.data() + cell.size();
  if (*first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, last, *value);
  return ec == std::errc() && ptr == last;
}

namespace {

// The column of record column `c` under `map`, or nullopt when the file does not give it
// (and it is not required). Throws naming the problem.
std::optional<std::size_t> ResolveOne(RecordColumn c, bool required, const ColumnMap& map,
                                      const std::vector<std::string>& cells, bool header,
                                      const std::string& first_line) {
  const char* key = kRecordColumnNames[static_cast<std::size_t>(c)];
  if (const std::optional<ColumnSource>& s = map.source(c)) {
    if (s->index) {
      if (*s->index >= cells.size()) {
        throw EntryError(s->entry, fmt::format("column {} does not exist (the {} has {} columns, 0 to {})",
                                               *s->index, header ? "header" : "first row", cells.size(),
                                               cells.size() - 1));
      }
      return s->index;
    }
    if (!header) {
      throw EntryError(s->entry, fmt::format("the file has no header row (its first row is numbers), so '{}' "
                                             "must be a 0-based column index",
                                             QuoteForMessage(s->name)));
    }
    const std::optional<std::size_t> found = FindInHeader(cells, s->name);
    if (!found) {
      throw EntryError(s->entry, fmt::format("no column '{}' in the header ('{}')", QuoteForMessage(s->name),
                                             QuoteForMessage(first_line)));
    }
    return found;
  }
  if (c == RecordColumn::kRotor) return std::nullopt;  // only from the map
  if (!header) {
    if (!required) return std::nullopt;
    if (map.empty()) {
      throw std::invalid_argument(
          "no header row (the first row is numbers): say which column is which with a column map "
          "(--columns, config 'columns', Python columns=), e.g. 't=0,theta=1:deg,psi=2:deg,tau1=3,tau2=4'");
    }
    throw std::invalid_argument(fmt::format(
        "the file has no header row, so the column map must name {} (it is '{}')", key, QuoteForMessage(map.text())));
  }
  const std::optional<std::size_t> found = FindInHeader(cells, key);
  if (!found && required) {
    throw std::invalid_argument(fmt::format("missing column '{}' (the header is '{}')", key,
                                            QuoteForMessage(first_line)));
  }
  return required ? found : std::nullopt;
}

}  // namespace

ColumnLayout ResolveColumnLayout(const std::string& first_line, const ColumnMap& map, bool torques_only) {
  ColumnLayout layout;
  layout.separator = DetectSeparator(first_line);
  const std::vector<std::string> cells = SplitCells(first_line, layout.separator);
  layout.cells = cells.size();
  bool numbers_only = true;
  for (const std::string& cell : cells) {
    double unused = 0.0;
    numbers_only = numbers_only && ParseCellNumber(cell, &unused);
  }
  // A first row of numbers is data; so is one whose cells are numbers in every column
  // the map names by index, when it names all it needs so (text in other columns).
  bool indexed_numbers = !map.empty();
  for (std::size_t c = 0; c < kRecordColumnCount && indexed_numbers; ++c) {
    const auto column = static_cast<RecordColumn>(c);
    const bool needed = column != RecordColumn::kRotor &&
                        !(torques_only && (column == RecordColumn::kTheta || column == RecordColumn::kPsi));
    const std::optional<ColumnSource>& s = map.source(column);
    double unused = 0.0;
    if (s && s->index) {
      indexed_numbers = *s->index < cells.size() && ParseCellNumber(cells[*s->index], &unused);
    } else {
      indexed_numbers = !needed && !s;
    }
  }
  layout.header = !numbers_only && !indexed_numbers;
  std::vector<int> owner(cells.size(), -1);  // the record column reading each column
  for (std::size_t c = 0; c < kRecordColumnCount; ++c) {
    const auto column = static_cast<RecordColumn>(c);
    const bool angle = column == RecordColumn::kTheta || column == RecordColumn::kPsi;
    if (torques_only && (angle || column == RecordColumn::kRotor)) {
      // A torque file: the angles are not read; a header's duplicates are still refused.
      if (layout.header && !map.source(column) && angle) FindInHeader(cells, kRecordColumnNames[c]);
      continue;
    }
    const std::optional<std::size_t> index =
        ResolveOne(column, column != RecordColumn::kRotor, map, cells, layout.header, first_line);
    if (!index) continue;
    layout.index[c] = index;
    layout.conversion[c] = map.source(column);
    if (column == RecordColumn::kRotor) continue;  // its logged column stays among the extra ones
    if (owner[*index] >= 0) {
      throw std::invalid_argument(fmt::format("columns {} and {} both read column {} ('{}')",
                                              kRecordColumnNames[static_cast<std::size_t>(owner[*index])],
                                              kRecordColumnNames[c], *index, QuoteForMessage(cells[*index])));
    }
    owner[*index] = static_cast<int>(c);
  }
  if (torques_only) return layout;  // a torque file keeps no extra columns
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (owner[i] >= 0) continue;
    std::string name = layout.header ? cells[i] : fmt::format("column_{}", i);
    // A header column named like a record column that the map reads elsewhere: written
    // back under its own name it would read as that column.
    for (std::size_t c = 0; c < static_cast<std::size_t>(RecordColumn::kRotor); ++c) {
      if (layout.header && name == kRecordColumnNames[c]) name += "_unmapped";
    }
    layout.extra_index.push_back(i);
    layout.extra_names.push_back(std::move(name));
  }
  return layout;
}

}  // namespace hosmid
