// hosmid differentiate: a recording CSV in, the differentiated angles out (docs/conventions.md §5):
// columns t, theta, theta_d, theta_dd, psi, psi_d, psi_dd, the estimates at each sample.

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "core/differentiate_recording.h"
#include "core/differentiator.h"
#include "core/file_checks.h"
#include "core/recording.h"
#include "experiments/hosmid/commands.h"
#include "experiments/hosmid/differentiator_flags.h"

namespace hosmid::cli {
namespace {

struct DifferentiateArguments {
  std::string input;
  std::string output;
  DifferentiatorOptions options;
};

void RunDifferentiate(const DifferentiateArguments& a) {
  CheckOutputFile(a.output, "--output");
  const Recording recording = ReadRecordingCsv(a.input);
  const DifferentiatedDataset d = DifferentiateRecording(recording, a.options);
  const std::size_t n = d.size();
  std::vector<double> columns[6];
  for (auto& c : columns) c.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    columns[0][k] = d.x[k][0];
    columns[1][k] = d.x[k][1];
    columns[2][k] = d.acceleration[k][0];
    columns[3][k] = d.x[k][2];
    columns[4][k] = d.x[k][3];
    columns[5][k] = d.acceleration[k][1];
  }
  WriteCsvColumns(a.output, {"t", "theta", "theta_d", "theta_dd", "psi", "psi_d", "psi_dd"},
                  {&d.t, &columns[0], &columns[1], &columns[2], &columns[3], &columns[4],
                   &columns[5]});
  std::cout << fmt::format("differentiated {} samples with {}\n", n, d.differentiator);
  if (d.valid_size() == 0) {
    std::cout << "  warning: the estimates did not converge within the record (empty valid window)\n";
  } else {
    std::cout << fmt::format("  valid window: samples [{}, {}), t in [{:.6g}, {:.6g}] s\n",
                             d.valid_begin, d.valid_end, d.t[d.valid_begin], d.t[d.valid_end - 1]);
  }
  std::cout << fmt::format("  wrote {}\n", a.output);
}

}  // namespace

void AddDifferentiateCommand(CLI::App& app) {
  auto args = std::make_shared<DifferentiateArguments>();
  CLI::App* cmd = app.add_subcommand(
      "differentiate",
      "Differentiate theta and psi of a recording CSV; writes t,theta,theta_d,theta_dd,psi,"
      "psi_d,psi_dd");
  cmd->add_option("--input", args->input, "Recording CSV (t, theta, psi, tau1, tau2)")
      ->required();
  cmd->add_option("--output", args->output, "CSV to write")->required();
  AddDifferentiatorFlags(cmd, &args->options);
  cmd->callback([args] { RunDifferentiate(*args); });
}

}  // namespace hosmid::cli
