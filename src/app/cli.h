#pragma once
// The `reflector` command line: one binary, one subcommand per job.
// Each subcommand registers itself in cli.cpp; run() parses, runs, and maps errors to exit codes
// (0 success, 2 bad input or usage, 1 internal failure).

namespace CLI {
class App;
}

namespace reflector {

int runCommandLine(int argc, char** argv);

// Subcommand registration (one file each).
void addInfoCommand(CLI::App& app);
void addMeshCommand(CLI::App& app);
void addConvertCommand(CLI::App& app);
void addBenchCommand(CLI::App& app);
void addSimulateCommand(CLI::App& app);
void addDesignCommand(CLI::App& app);
void addDemoCommand(CLI::App& app);
void addExperimentCommand(CLI::App& app);

}  // namespace reflector
