#include "app/cli.h"

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <exception>
#include <iostream>
#include <new>
#include <string>

#include "app/design_run.h"
#include "core/error.h"

namespace reflector {

int runCommandLine(int argc, char** argv) {
  CLI::App app{"reflector: inverse reflector design from far-field C-gamma intensity distributions", "reflector"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("reflector ") + REFLECTOR_VERSION);
  app.footer("Run 'reflector SUBCOMMAND --help' for a subcommand's options and an example.");
  addInfoCommand(app);
  addMeshCommand(app);
  addConvertCommand(app);
  addSimulateCommand(app);
  addDesignCommand(app);
  addDemoCommand(app);
  addExperimentCommand(app);
  addBenchCommand(app);

  // An unknown first word is named (CLI11 says only "A subcommand is required").
  if (argc > 1 && argv[1][0] != '-') {
    std::string names;
    bool known = false;
    for (const CLI::App* command : app.get_subcommands([](const CLI::App*) { return true; })) {
      known = known || command->get_name() == argv[1];
      names += (names.empty() ? "" : ", ") + command->get_name();
    }
    if (!known) {
      std::cerr << "reflector: unknown command '" << argv[1] << "' (one of " << names << ")\n"
                << "Run with --help for more information.\n";
      return static_cast<int>(ExitCode::BadInput);
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, as every other refusal: "reflector: design: --max-seconds: Value -1 not in range …"
    // (CLI11's own printed the message bare and a second line of usage hint).
    std::string command;
    for (const CLI::App* sub : app.get_subcommands()) command = sub->get_name();
    std::cerr << "reflector: " << (command.empty() ? "" : command + ": ") << e.what() << " (reflector "
              << (command.empty() ? "" : command + " ") << "--help lists the options)\n";
    return static_cast<int>(ExitCode::BadInput);
  } catch (const InputError& e) {
    std::cerr << "reflector: " << e.what() << "\n";
    return static_cast<int>(ExitCode::BadInput);
  } catch (const Interrupted& e) {
    std::cerr << "reflector: " << e.what() << "\n";
    const int signal = stopSignalNumber();
    return 128 + (signal != 0 ? signal : SIGINT);
  } catch (const std::bad_alloc&) {
    // What the input asked for did not fit (a 3600 x 1801 grid takes 5.5 GB with the fast method):
    // said so, not "internal error: std::bad_alloc" (helper-72).
    std::cerr << "reflector: out of memory: the grid, lattice, batches or rays asked for need more memory than this "
                 "machine gives (coarser grids, fewer batches or a smaller lattice need less; README: 'Counts and exit codes')\n";
    return static_cast<int>(ExitCode::BadInput);
  } catch (const std::exception& e) {
    std::cerr << "reflector: internal error: " << e.what() << "\n";
    return static_cast<int>(ExitCode::Internal);
  }
  // A run stopped by Ctrl-C (or SIGTERM) wrote its best so far; it exits as shells report an
  // interrupted program (130, 143), not as a finished one.
  if (const int signal = stopSignalNumber(); signal != 0) return 128 + signal;
  return static_cast<int>(ExitCode::Success);
}

}  // namespace reflector
