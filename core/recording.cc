#include "core/recording.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

#include "core/file_checks.h"

namespace hosmid {
namespace {

std::string Trim(std::string_view s) {
  std::size_t b = 0;
  std::size_t e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r' || s[b] == '"')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r' || s[e - 1] == '"')) --e;
  return std::string(s.substr(b, e - b));
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(Trim(std::string_view(line).substr(
        start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return cells;
}

// Parses a whole cell as a double; false if it is not a number.
bool ParseDouble(const std::string& cell, double* value) {
  if (cell.empty()) return false;
  const char* first = cell.data();
  const char* last = cell.data() + cell.size();
  if (*first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, last, *value);
  return ec == std::errc() && ptr == last;
}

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
    if (!(t[k] > t[k - 1])) {
      throw std::invalid_argument(fmt::format(
          "row {}: time is not strictly increasing (t = {} after {})", k + 1, t[k], t[k - 1]));
    }
  }
  // The reference step is the median step, so that one gap or glitch is reported at its
  // own row (the mean would shift by it and flag the first row instead).
  std::vector<double> steps(n - 1);
  for (std::size_t k = 1; k < n; ++k) steps[k - 1] = t[k] - t[k - 1];
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2),
                   steps.end());
  const double dt = steps[steps.size() / 2];
  // Round-off of the printed times is allowed on top of the relative jitter.
  const double round_off = 8.0 * 2.220446049250313e-16 * std::max(std::abs(t.front()),
                                                                   std::abs(t.back()));
  const double tolerance = kMaxRelativeJitter * dt + round_off;
  for (std::size_t k = 1; k < n; ++k) {
    const double step = t[k] - t[k - 1];
    if (std::abs(step - dt) > tolerance) {
      throw std::invalid_argument(fmt::format(
          "row {}: non-uniform sampling (step {:.9g} s, the record's usual step is {:.9g} s)",
          k + 1, step, dt));
    }
  }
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

// Reads the CSV; with torques_only, only t, tau1, tau2 are required and read (theta and
// psi are then ignored if present and left zero). `expected_lines` (0 if unknown) sizes
// the columns once.
Recording ParseCsv(std::istream& in, std::string_view name, bool torques_only,
                   std::size_t expected_lines) {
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
  if (!next(true)) throw fail("empty file (a header row is required)");
  if (line.starts_with("\xEF\xBB\xBF")) line.erase(0, 3);  // a UTF-8 byte order mark
  const std::vector<std::string> header = SplitCsvLine(line);
  const char* names[5] = {"t", "theta", "psi", "tau1", "tau2"};
  const bool required[5] = {true, !torques_only, !torques_only, true, true};
  int index[5] = {-1, -1, -1, -1, -1};
  std::vector<int> extra_index;
  Recording rec;
  for (int i = 0; i < static_cast<int>(header.size()); ++i) {
    bool known = false;
    for (int c = 0; c < 5; ++c) {
      if (header[i] == names[c]) {
        if (index[c] >= 0) throw fail(fmt::format("column '{}' appears twice", names[c]));
        index[c] = i;
        known = true;
      }
    }
    if (!known && !torques_only) {
      extra_index.push_back(i);
      rec.extra.push_back({header[i], {}});
    }
  }
  for (int c = 0; c < 5; ++c) {
    if (required[c] && index[c] < 0) {
      throw fail(fmt::format("missing column '{}' (the header is '{}')", names[c],
                             QuoteForMessage(line)));
    }
  }
  std::vector<double>* columns[5] = {&rec.t, &rec.theta, &rec.psi, &rec.tau1, &rec.tau2};
  for (std::vector<double>* column : columns) column->reserve(expected_lines);
  for (ExtraColumn& column : rec.extra) column.cells.reserve(expected_lines);
  std::size_t extra_bytes = 0;
  while (next(false)) {
    if (Trim(line).empty()) continue;
    ++row;
    std::vector<std::string> cells = SplitCsvLine(line);
    if (cells.size() != header.size()) {
      throw fail(fmt::format("row {}: {} cells, the header has {}", row, cells.size(),
                             header.size()));
    }
    for (int c = 0; c < 5; ++c) {
      if (!required[c]) {
        columns[c]->push_back(0.0);
        continue;
      }
      double v = 0.0;
      const std::string& cell = cells[static_cast<std::size_t>(index[c])];
      if (!ParseDouble(cell, &v)) {
        throw fail(fmt::format("row {}: column '{}' is not a number ('{}')", row, names[c],
                               QuoteForMessage(cell)));
      }
      columns[c]->push_back(v);
    }
    for (std::size_t e = 0; e < extra_index.size(); ++e) {
      std::string& cell = cells[static_cast<std::size_t>(extra_index[e])];
      extra_bytes += sizeof(std::string) + (cell.size() >= sizeof(std::string) ? cell.size() + 1 : 0);
      if (extra_bytes > kMaxExtraColumnBytes) {
        throw fail(fmt::format(
            "row {}: the {} extra columns take more than {} bytes in memory (the limit; remove "
            "the columns hosmid does not use)",
            row, extra_index.size(), kMaxExtraColumnBytes));
      }
      rec.extra[e].cells.push_back(std::move(cell));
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
Recording ReadCsv(const std::filesystem::path& path, bool torques_only) {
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
  return ParseCsv(in, name, torques_only, newlines);
}

}  // namespace

Recording ReadRecordingCsv(const std::filesystem::path& path) { return ReadCsv(path, false); }

Recording ReadTorqueCsv(const std::filesystem::path& path) { return ReadCsv(path, true); }

Recording ParseRecordingCsv(std::istream& in, std::string_view name) {
  return ParseCsv(in, name, false, 0);
}

Recording ParseTorqueCsv(std::istream& in, std::string_view name) {
  return ParseCsv(in, name, true, 0);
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
