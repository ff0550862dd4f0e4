#ifndef HOSMID_CORE_FILE_CHECKS_H_
#define HOSMID_CORE_FILE_CHECKS_H_

// Checks at the file boundary (docs/conventions.md §5, "Limits"): what an input file may
// be before it is read, the size cap on small text files (parameters and options JSON),
// whether an output path can be written before any work is done, and the quoting of
// file contents in error messages.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace hosmid {

/// Largest parameters or estimator options JSON file read, bytes (16 MiB; an identify
/// result is a few kB).
inline constexpr std::uintmax_t kMaxJsonFileBytes = std::uintmax_t{16} << 20;

/// Throws std::invalid_argument "cannot open <what> '<path>'" if `path` does not exist
/// and "<what> '<path>' is a directory, not a file" if it is a folder. Anything else (a
/// regular file, a pipe, a device) is left to the reader and its limits.
void CheckInputFile(const std::filesystem::path& path, std::string_view what);

/// The whole of a small text file: CheckInputFile, then at most `max_bytes` bytes, else
/// std::invalid_argument "<what> '<path>' is larger than <max_bytes> bytes (the limit)".
std::string ReadSmallTextFile(const std::filesystem::path& path, std::string_view what,
                              std::uintmax_t max_bytes = kMaxJsonFileBytes);

/// Whether a file can be written at `path` (atomically, through `path`.tmp, as
/// WriteFileAtomically does), checked before any work: throws std::invalid_argument
/// "<option>: …" if the path is empty or a folder, its folder is missing or not a folder,
/// the file exists without any write permission bit (read-only; refused even for root,
/// whom the permission bits do not stop), or the folder does not accept a new file (a
/// probe file is created and removed: a read-only file system, /proc, no permission).
void CheckOutputFile(const std::filesystem::path& path, std::string_view option);

/// `text` for an error message: at most `max_chars` characters (then "…"), control and
/// non-ASCII bytes as \xNN, so that one line of binary garbage stays one readable line.
std::string QuoteForMessage(std::string_view text, std::size_t max_chars = 40);

}  // namespace hosmid

#endif  // HOSMID_CORE_FILE_CHECKS_H_
