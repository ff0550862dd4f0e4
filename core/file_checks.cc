#include "core/file_checks.h"

#include <fstream>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

namespace hosmid {

namespace fs = std::filesystem;

void CheckInputFile(const fs::path& path, std::string_view what) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) {
    throw std::invalid_argument(fmt::format("cannot open {} '{}'", what, path.string()));
  }
  if (fs::is_directory(status)) {
    throw std::invalid_argument(
        fmt::format("{} '{}' is a directory, not a file", what, path.string()));
  }
}

std::string ReadSmallTextFile(const fs::path& path, std::string_view what,
                              std::uintmax_t max_bytes) {
  CheckInputFile(path, what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(fmt::format("cannot open {} '{}'", what, path.string()));
  // Read in chunks up to one byte past the cap: a pipe or device has no size to ask.
  std::string text;
  char chunk[1 << 16];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes) {
      throw std::invalid_argument(fmt::format("{} '{}' is larger than {} bytes (the limit)", what,
                                              path.string(), max_bytes));
    }
  }
  if (in.bad()) throw std::invalid_argument(fmt::format("cannot read {} '{}'", what, path.string()));
  return text;
}

void CheckOutputFile(const fs::path& path, std::string_view option) {
  if (path.empty()) throw std::invalid_argument(fmt::format("{} must name a file", option));
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (fs::is_directory(status)) {
    throw std::invalid_argument(
        fmt::format("{}: '{}' is a directory, not a file", option, path.string()));
  }
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  const fs::file_status folder_status = fs::status(folder, ec);
  if (!fs::exists(folder_status)) {
    throw std::invalid_argument(
        fmt::format("{}: the folder '{}' does not exist", option, folder.string()));
  }
  if (!fs::is_directory(folder_status)) {
    throw std::invalid_argument(
        fmt::format("{}: '{}' is not a folder", option, folder.string()));
  }
  if (fs::exists(status) &&
      (status.permissions() & (fs::perms::owner_write | fs::perms::group_write |
                               fs::perms::others_write)) == fs::perms::none) {
    throw std::invalid_argument(
        fmt::format("{}: '{}' is read-only", option, path.string()));
  }
  // The probe: the temporary WriteFileAtomically will use, created and removed again.
  fs::path probe = path;
  probe += ".tmp";
  const bool existed = fs::exists(probe, ec);
  {
    std::ofstream out(probe, std::ios::binary | std::ios::app);
    if (!out) {
      throw std::invalid_argument(
          fmt::format("{}: cannot write a file in '{}'", option, folder.string()));
    }
  }
  if (!existed) fs::remove(probe, ec);
}

std::string QuoteForMessage(std::string_view text, std::size_t max_chars) {
  std::string out;
  std::size_t shown = 0;
  for (const char ch : text) {
    if (shown == max_chars) {
      out += "…";
      break;
    }
    const auto byte = static_cast<unsigned char>(ch);
    if (byte < 0x20 || byte >= 0x7f) {
      out += fmt::format("\\x{:02x}", byte);
    } else {
      out += ch;
    }
    ++shown;
  }
  return out;
}

}  // namespace hosmid
