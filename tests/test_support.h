#pragma once
// Helpers shared by the test suites: where the shared photometric data and the built binary are.

#include <filesystem>
#include <string>

namespace reflector::test {

inline std::filesystem::path sharedData(const std::string& relative) {
  return std::filesystem::path(REFLECTOR_SHARED_DATA) / relative;
}
inline std::filesystem::path sourceDir() { return REFLECTOR_SOURCE_DIR; }
inline std::filesystem::path reflectorBinary() { return REFLECTOR_BINARY; }

// A fresh, empty directory under the system temp dir for one test.
std::filesystem::path freshTempDir(const std::string& name);

struct CommandResult {
  int exitCode = -1;  // -1 when killed by a signal
  int signal = 0;
  std::string output;  // stdout and stderr together
};
// Runs the reflector binary with arguments (a shell-quoted string) and captures its output.
CommandResult runReflector(const std::string& arguments);

// A path in single quotes for runReflector's command line.
inline std::string quoted(const std::filesystem::path& path) { return "'" + path.string() + "'"; }
// A whole file as text ("" when it cannot be read).
std::string slurp(const std::filesystem::path& path);

}  // namespace reflector::test
