#include "core/recording.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <type_traits>
#include <utility>

#include <fmt/format.h>

#include "core/file_checks.h"

namespace hosmid {
namespace {

std::string FormatDouble(double v) { return fmt::format("{}", v); }  // shortest round trip

}  // namespace

double Recording::sample_time_s() const {
  if (t.size() < 2) throw std::invalid_argument("recording needs at least 2 samples");
  return (t.back() - t.front()) / static_cast<double>(t.size() - 1);
}

void Recording::Validate() const {
  const std::size_t n = t.size();
  if (theta.size() != n || psi.size() != n || tau1.size() != n || tau2.size() != n) {
    throw std::invalid_argument("recording columns t, theta, psi, tau1, tau2 differ in length");
  }
  for (const ExtraColumn& c : extra) {
    if (c.cells.size() != n) {
      throw std::invalid_argument(fmt::format("extra column '{}' differs in length", c.name));
    }
  }
  if (n < 2) {
    throw std::invalid_argument(
        fmt::format("too few samples: {} (at least 2 needed)", n));
  }
  const std::vector<double>* columns[5] = {&t, &theta, &psi, &tau1, &tau2};
  const char* names[5] = {"t", "theta", "psi", "tau1", "tau2"};
  for (std::size_t k = 0; k < n; ++k) {
    for (int c = 0; c < 5; ++c) {
      const double v = (*columns[c])[k];
      if (!std::isfinite(v)) {
        throw std::invalid_argument(
            fmt::format("row {}: column '{}' is not finite ({})", k + 1, names[c], v));
      }
    }
  }
  for (std::size_t k = 1; k < n; ++k) {
    if (t[k] < t[k - 1]) {
      throw std::invalid_argument(fmt::format(
          "row {}: time is not strictly increasing: it runs backwards (t = {} s after {} s)", k + 1, t[k],
          t[k - 1]));
    }
    if (!(t[k] > t[k - 1])) {
      throw std::invalid_argument(fmt::format(
          "row {}: time is not strictly increasing: it stands still (t = {} s in rows {} and {})", k + 1, t[k], k,
          k + 1));
    }
  }
  if (!rotor_speed_rad_s.empty()) {
    if (rotor_speed_rad_s.size() != n) throw std::invalid_argument("recording column rotor differs in length");
    for (std::size_t k = 0; k < n; ++k) {
      if (!std::isfinite(rotor_speed_rad_s[k])) {
        throw std::invalid_argument(
            fmt::format("row {}: column 'rotor' is not finite ({})", k + 1, rotor_speed_rad_s[k]));
      }
    }
  }
}

Recording SliceRecording(const Recording& r, std::size_t begin, std::size_t end) {
  end = std::min(end, r.size());
  begin = std::min(begin, end);
  const auto b = static_cast<std::ptrdiff_t>(begin);
  const auto e = static_cast<std::ptrdiff_t>(end);
  auto slice = [b, e](const auto& v) { return std::decay_t<decltype(v)>(v.begin() + b, v.begin() + e); };
  Recording out;
  out.t = slice(r.t);
  out.theta = slice(r.theta);
  out.psi = slice(r.psi);
  out.tau1 = slice(r.tau1);
  out.tau2 = slice(r.tau2);
  for (const ExtraColumn& c : r.extra) out.extra.push_back({c.name, slice(c.cells)});
  if (!r.rotor_speed_rad_s.empty()) out.rotor_speed_rad_s = slice(r.rotor_speed_rad_s);
  return out;
}

namespace {

// Memory the extra columns' text may take (std::string objects and their heap buffers):
// a file of many empty extra columns would otherwise cost 32 bytes per one-byte cell.
constexpr std::size_t kMaxExtraColumnBytes = std::size_t{1} << 30;

// One line of `buffer` without its '\n' into *line; false at the end of the input. A
// line longer than kMaxCsvLineLength is reported without reading the rest of it.
enum class LineRead { kLine, kEnd, kTooLong };
LineRead ReadLine(std::streambuf* buffer, std::string* line, std::uintmax_t* bytes) {
  line->clear();
  if (buffer == nullptr) return LineRead::kEnd;
  bool any = false;
  for (int c = buffer->sbumpc(); c != std::char_traits<char>::eof(); c = buffer->sbumpc()) {
    any = true;
    ++*bytes;
    if (c == '\n') return LineRead::kLine;
    if (line->size() == kMaxCsvLineLength) return LineRead::kTooLong;
    line->push_back(static_cast<char>(c));
  }
  return any ? LineRead::kLine : LineRead::kEnd;
}

// The record filled row by row from the cells of a file of layout `layout`: the numbers of
// its columns (converted to SI by the column map), zeros for the angles of a torque file,
// the extra columns as text. Throws std::invalid_argument naming the row (not the file).
class RowReader {
 public:
  RowReader(ColumnLayout layout, std::size_t expected_lines, Recording* rec)
      : layout_(std::move(layout)), rec_(*rec) {
    for (std::vector<double>* column : Columns()) column->reserve(expected_lines);
    for (const std::string& name : layout_.extra_names) {
      rec_.extra.push_back({name, {}});
      rec_.extra.back().cells.reserve(expected_lines);
    }
  }

  void Add(std::vector<std::string>& cells, std::size_t row) {
    if (cells.size() != layout_.cells) {
      throw std::invalid_argument(fmt::format("row {}: {} cells, {} has {}", row, cells.size(),
                                              layout_.header ? "the header" : "row 1", layout_.cells));
    }
    const std::array<std::vector<double>*, kRecordColumnCount> columns = Columns();
    for (std::size_t c = 0; c < kRecordColumnCount; ++c) {
      const std::optional<std::size_t>& index = layout_.index[c];
      if (!index) {
        if (c != static_cast<std::size_t>(RecordColumn::kRotor)) columns[c]->push_back(0.0);  // a torque file's angles
        continue;
      }
      double v = 0.0;
      const std::string& cell = cells[*index];
      if (!ParseCellNumber(cell, &v)) {
        throw std::invalid_argument(fmt::format("row {}: column '{}' is not a number ('{}')", row,
                                                kRecordColumnNames[c], QuoteForMessage(cell)));
      }
      columns[c]->push_back(layout_.conversion[c] ? layout_.conversion[c]->ToSi(v) : v);
    }
    for (std::size_t e = 0; e < layout_.extra_index.size(); ++e) {
      std::string& cell = cells[layout_.extra_index[e]];
      extra_bytes_ += sizeof(std::string) + (cell.size() >= sizeof(std::string) ? cell.size() + 1 : 0);
      if (extra_bytes_ > kMaxExtraColumnBytes) {
        throw std::invalid_argument(fmt::format(
            "row {}: the {} extra columns take more than {} bytes in memory (the limit; remove "
            "the columns hosmid does not use)",
            row, layout_.extra_index.size(), kMaxExtraColumnBytes));
      }
      rec_.extra[e].cells.push_back(std::move(cell));
    }
  }

  const ColumnLayout& layout() const { return layout_; }

 private:
  std::array<std::vector<double>*, kRecordColumnCount> Columns() {
    return {&rec_.t, &rec_.theta, &rec_.psi, &rec_.tau1, &rec_.tau2, &rec_.rotor_speed_rad_s};
  }

  ColumnLayout layout_;
  Recording& rec_;
  std::size_t extra_bytes_ = 0;
};

// Reads the CSV; with torques_only, only t, tau1, tau2 are required and read (theta and
// psi are then ignored if present and left zero). `expected_lines` (0 if unknown) sizes
// the columns once.
Recording ParseCsv(std::istream& in, std::string_view name, bool torques_only, std::size_t expected_lines,
                   const ColumnMap& map) {
  auto fail = [name](const std::string& what) {
    return std::invalid_argument(fmt::format("{}: {}", name, what));
  };
  std::streambuf* buffer = in.rdbuf();
  std::uintmax_t bytes = 0;
  std::size_t line_number = 0;  // lines read after the header, blank ones included
  std::size_t row = 0;          // data rows read (1-based in messages, blank lines skipped)
  std::string line;
  // Reads the next line into `line`, enforcing the line, row and byte limits.
  auto next = [&](bool header) {
    const LineRead r = ReadLine(buffer, &line, &bytes);
    if (r == LineRead::kEnd) return false;
    if (!header) ++line_number;
    if (r == LineRead::kTooLong) {
      throw fail(fmt::format("{}: line longer than {} characters (the limit; is this a CSV?)",
                             header ? std::string("header") : fmt::format("row {}", row + 1),
                             kMaxCsvLineLength));
    }
    if (line_number > kMaxRecordingRows) {
      throw fail(fmt::format("more than {} rows (the limit)", kMaxRecordingRows));
    }
    if (bytes > kMaxRecordingFileBytes) {
      throw fail(fmt::format("more than {} bytes (the limit)", kMaxRecordingFileBytes));
    }
    return true;
  };
  if (!next(true)) throw fail("empty file (no rows)");
  if (line.starts_with("\xEF\xBB\xBF")) line.erase(0, 3);  // a UTF-8 byte order mark
  Recording rec;
  std::optional<RowReader> reader;
  try {
    reader.emplace(ResolveColumnLayout(line, map, torques_only), expected_lines, &rec);
    if (!reader->layout().header) {  // the first line is data row 1
      std::vector<std::string> cells = SplitCells(line, reader->layout().separator);
      reader->Add(cells, ++row);
    }
  } catch (const std::invalid_argument& e) {
    throw fail(e.what());
  }
  while (next(false)) {
    if (TrimCell(line).empty()) continue;
    std::vector<std::string> cells = SplitCells(line, reader->layout().separator);
    try {
      reader->Add(cells, ++row);
    } catch (const std::invalid_argument& e) {
      throw fail(e.what());
    }
  }
  if (in.bad()) throw fail(fmt::format("read error after line {}", line_number + 1));
  try {
    rec.Validate();
  } catch (const std::invalid_argument& e) {
    throw fail(e.what());
  }
  return rec;
}

// Opens the file, rejects it early if it is a folder, bigger than the byte limit or has
// more lines than the row limit (one fast pass counting newlines), then parses it with
// the columns sized once.
Recording ReadCsv(const std::filesystem::path& path, bool torques_only, const ColumnMap& map) {
  const std::string name = path.string();
  CheckInputFile(path, "recording");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(fmt::format("cannot open recording '{}'", name));
  std::size_t newlines = 0;
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) {
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    if (!ec && size > kMaxRecordingFileBytes) {
      throw std::invalid_argument(fmt::format(
          "{}: file too large: {} bytes (the limit is {} bytes, about {} rows)", name, size,
          kMaxRecordingFileBytes, kMaxRecordingRows));
    }
    std::vector<char> chunk(std::size_t{1} << 20);
    while (in.read(chunk.data(), static_cast<std::streamsize>(chunk.size())) || in.gcount() > 0) {
      newlines += static_cast<std::size_t>(
          std::count(chunk.data(), chunk.data() + in.gcount(), '\n'));
    }
    // The header's newline, then one per row.
    if (newlines > kMaxRecordingRows + 1) {
      throw std::invalid_argument(fmt::format(
          "{}: more than {} rows (the limit): the file has {} lines", name, kMaxRecordingRows,
          newlines));
    }
    in.clear();
    in.seekg(0);
    if (!in) throw std::invalid_argument(fmt::format("cannot read recording '{}'", name));
  }
  return ParseCsv(in, name, torques_only, newlines, map);
}

}  // namespace

Recording ReadRecordingCsv(const std::filesystem::path& path, const ColumnMap& columns) {
  return ReadCsv(path, false, columns);
}

Recording ReadTorqueCsv(const std::filesystem::path& path, const ColumnMap& columns) {
  return ReadCsv(path, true, columns);
}

Recording ParseRecordingCsv(std::istream& in, std::string_view name, const ColumnMap& columns) {
  return ParseCsv(in, name, false, 0, columns);
}

Recording ParseTorqueCsv(std::istream& in, std::string_view name, const ColumnMap& columns) {
  return ParseCsv(in, name, true, 0, columns);
}

void WriteFileAtomically(const std::filesystem::path& path, const std::string& contents) {
  std::filesystem::path temporary = path;
  temporary += ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) {
      throw std::runtime_error(fmt::format("cannot write '{}'", temporary.string()));
    }
    out << contents;
    out.flush();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
      throw std::runtime_error(fmt::format("cannot write '{}'", temporary.string()));
    }
  }
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec) {
    std::filesystem::remove(temporary, ec);
    throw std::runtime_error(fmt::format("cannot rename to '{}'", path.string()));
  }
}

void WriteRecordingCsv(const std::filesystem::path& path, const Recording& recording) {
  recording.Validate();
  std::string out = "t,theta,psi,tau1,tau2";
  for (const ExtraColumn& c : recording.extra) out += "," + c.name;
  out += '\n';
  for (std::size_t k = 0; k < recording.size(); ++k) {
    out += FormatDouble(recording.t[k]) + ',' + FormatDouble(recording.theta[k]) + ',' +
           FormatDouble(recording.psi[k]) + ',' + FormatDouble(recording.tau1[k]) + ',' +
           FormatDouble(recording.tau2[k]);
    for (const ExtraColumn& c : recording.extra) out += ',' + c.cells[k];
    out += '\n';
  }
  WriteFileAtomically(path, out);
}

void WriteCsvColumns(const std::filesystem::path& path, const std::vector<std::string>& names,
                     const std::vector<const std::vector<double>*>& columns) {
  if (names.size() != columns.size() || columns.empty()) {
    throw std::invalid_argument("WriteCsvColumns: names and columns must match and be non-empty");
  }
  const std::size_t n = columns.front()->size();
  for (const auto* c : columns) {
    if (c->size() != n) throw std::invalid_argument("WriteCsvColumns: columns differ in length");
  }
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) out += (i ? "," : "") + names[i];
  out += '\n';
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t i = 0; i < columns.size(); ++i) {
      if (i) out += ',';
      out += FormatDouble((*columns[i])[k]);
    }
    out += '\n';
  }
  WriteFileAtomically(path, out);
}

}  // namespace hosmid
