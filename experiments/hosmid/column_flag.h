#ifndef HOSMID_EXPERIMENTS_HOSMID_COLUMN_FLAG_H_
#define HOSMID_EXPERIMENTS_HOSMID_COLUMN_FLAG_H_

// `--columns MAP`, the column map of every command that reads a record (identify,
// validate, differentiate, simulate --excitation): which column holds t, theta, psi, tau1,
// tau2 (and rotor), in which unit, with which sign and scale (core/column_map.h).

#include <string>

#include <CLI/CLI.hpp>

#include "core/column_map.h"

namespace hosmid::cli {

/// Registers `--columns MAP` on `command`, its text into *text.
CLI::Option* AddColumnsFlag(CLI::App* command, std::string* text, const char* what = "the record");

/// The map of the flag's text ("" = none); a bad map throws std::invalid_argument
/// "--columns: column map entry '…': …".
ColumnMap ColumnsFromFlag(const std::string& text);

}  // namespace hosmid::cli

#endif  // HOSMID_EXPERIMENTS_HOSMID_COLUMN_FLAG_H_
