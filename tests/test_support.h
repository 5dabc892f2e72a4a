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

// A fresh, empty directory under the system temp dir for one test, removed when the test program
// exits (kept when REFLECTOR_KEEP_TEST_DIRS is set).
std::filesystem::path freshTempDir(const std::string& name);

struct CommandResult {
  int exitCode = -1;  // -1 when killed by a signal
  int signal = 0;
  std::string output;  // stdout and stderr together
};
// Runs the reflector binary with arguments (a shell-quoted string) and captures its output.
// shellPrefix: shell words run first in the same shell ("ulimit -v 1500000; ").
CommandResult runReflector(const std::string& arguments, const std::string& shellPrefix = "");

// A path in single quotes for runReflector's command line.
inline std::string quoted(const std::filesystem::path& path) { return "'" + path.string() + "'"; }

// An optimizer block's JSON ("{...}", or empty for none) with "algorithm": "paper" when it names
// none: the fixtures written when the paper's search was the default keep it (the default is
// continuation since 2026-12-23).
inline std::string paperUnlessNamed(const std::string& optimizer) {
  if (optimizer.empty()) return R"({"algorithm": "paper"})";
  if (optimizer.find("\"algorithm\"") != std::string::npos) return optimizer;
  const std::size_t brace = optimizer.find('{');
  if (brace == std::string::npos) return optimizer;
  const bool empty = optimizer.find_first_not_of(" \t\n", brace + 1) == optimizer.find('}', brace);
  return optimizer.substr(0, brace + 1) + R"("algorithm": "paper")" + (empty ? "" : ", ") + optimizer.substr(brace + 1);
}
// A whole file as text ("" when it cannot be read).
std::string slurp(const std::filesystem::path& path);

}  // namespace reflector::test
