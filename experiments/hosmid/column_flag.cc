#include "experiments/hosmid/column_flag.h"

#include <stdexcept>

#include <fmt/format.h>

namespace hosmid::cli {

CLI::Option* AddColumnsFlag(CLI::App* command, std::string* text, const char* what) {
  return command->add_option(
      "--columns", *text,
      fmt::format("Column map of {}: KEY=[-]COLUMN[:UNIT][*SCALE],… with KEY t|theta|psi|tau1|tau2|rotor, COLUMN a "
                  "0-based index or a header name, UNIT s|ms|us, rad|deg|counts:N, N·m|Nm|V|A (V, A need *SCALE, "
                  "N·m per unit), rpm|rad/s; e.g. 't=11:us,theta=4:deg,psi=-2:deg,tau1=10:V*0.030272,"
                  "tau2=-9:V*0.045408'. Separator (comma, tab, semicolon, spaces) and header row are detected; "
                  "without a header every column must be mapped",
                  what));
}

ColumnMap ColumnsFromFlag(const std::string& text) {
  try {
    return ColumnMap::Parse(text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("--columns: {}", e.what()));
  }
}

}  // namespace hosmid::cli
