#include "experiments/hosmid/commands.h"

namespace hosmid::cli {

void AddCommands(CLI::App& app, IdentifyAction identify) {
  app.require_subcommand(1);
  AddSimulateCommand(app);
  AddDifferentiateCommand(app);
  AddIdentifyCommand(app, identify);
  AddValidateCommand(app);
  AddListCommand(app);
  AddTuneDifferentiatorCommand(app);
  AddDesignExcitationCommand(app);
}

}  // namespace hosmid::cli
