// hosmid: simulate, differentiate and identify gimbaled gyroscopes (docs/conventions.md §5).
//   hosmid simulate --output FILE.csv [...]
//   hosmid differentiate --input FILE.csv --output FILE.csv [...]
//   hosmid identify --input FILE.csv --output FILE.json [...]
//   hosmid list
//   hosmid tune-differentiator [...]
//   hosmid design-excitation --output TORQUES.csv [...]
// Any error ends with one line on stderr and exit code 1 (2 for command-line misuse).

#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "core/process_heap.h"
#include "experiments/hosmid/commands.h"

int main(int argc, char** argv) {
  hosmid::PrepareProcessHeap();  // docs/architecture.md, "The process heap"
  CLI::App app{"hosmid: identification of gimbaled gyroscopes with higher-order sliding-mode "
               "differentiators"};
  hosmid::cli::AddCommands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "hosmid: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "hosmid: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
