// hosmid list: the registered differentiators and estimators.

#include <iostream>
#include <string>

#include <fmt/format.h>

#include "core/differentiator.h"
#include "estimators/registry.h"
#include "experiments/hosmid/commands.h"

namespace hosmid::cli {
namespace {

void RunList() {
  std::cout << "differentiators:\n";
  for (const std::string& name : KnownDifferentiatorNames()) {
    DifferentiatorOptions options;
    options.kind = DifferentiatorKindFromString(name);
    // The rts-smoother's model order, like the HOSM order of `differentiate`, is automatic.
    if (!IsHosm(options.kind)) options.order = AutomaticOrder{};
    std::cout << fmt::format("  {:<20} {}\n", name, MakeDifferentiator(options)->Describe());
  }
  std::cout << "estimators:\n";
  const std::string default_estimator = DefaultEstimatorName();
  for (const std::string& name : KnownEstimatorNames()) {
    std::cout << fmt::format("  {:<20} {}{}\n", name, EstimatorDescription(name),
                             name == default_estimator ? " (default)" : "");
  }
}

}  // namespace

void AddListCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("list", "List the registered differentiators and estimators");
  cmd->callback([] { RunList(); });
}

}  // namespace hosmid::cli
