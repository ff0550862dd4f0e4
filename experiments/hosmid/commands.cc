#include "experiments/hosmid/commands.h"

namespace hosmid::cli {

void AddCommands(CLI::App& app) {
  app.require_subcommand(1);
  AddSimulateCommand(app);
  AddDifferentiateCommand(app);
  AddIdentifyCommand(app);
  AddValidateCommand(app);
  AddListCommand(app);
  AddTuneDifferentiatorCommand(app);
  AddDesignExcitationCommand(app);
}

}  // namespace hosmid::cli
