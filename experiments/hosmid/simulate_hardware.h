#ifndef HOSMID_EXPERIMENTS_HOSMID_SIMULATE_HARDWARE_H_
#define HOSMID_EXPERIMENTS_HOSMID_SIMULATE_HARDWARE_H_

// `hosmid simulate --hardware quanser|FILE.json`: a hardware-like record
// (solvers/hardware_record.h) written as a recording CSV or in the raw Quanser layout
// (solvers/quanser_log.h). docs/model.md, "Hardware-like records".

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "core/parameters.h"

namespace hosmid::cli {

/// How the record is written.
enum class RecordFormat {
  kCsv,      // t, theta, psi, tau1, tau2 (SI, the stamps as logged)
  kQuanser,  // the 16 tab-separated columns of the Quanser logs
};

/// "csv" | "quanser"; else std::invalid_argument naming --format.
RecordFormat RecordFormatFromString(const std::string& text);

struct HardwareRequest {
  // "quanser" (the defaults) or a JSON file of HardwareRecordOptions.
  std::string hardware;
  std::filesystem::path output;
  RecordFormat format = RecordFormat::kCsv;
  // --params and --seed, when given, replace the options' parameters and seed.
  std::optional<Parameters> parameters;
  std::optional<std::uint64_t> seed;
};

/// Reads the options, generates the record, writes it atomically and prints a summary.
/// Throws std::invalid_argument naming the option or the file on bad input.
void RunSimulateHardware(const HardwareRequest& request);

}  // namespace hosmid::cli

#endif  // HOSMID_EXPERIMENTS_HOSMID_SIMULATE_HARDWARE_H_
