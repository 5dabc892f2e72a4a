#include "test_support.h"

#include <fstream>
#include <sstream>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <random>
#include <system_error>
#include <vector>

namespace reflector::test {

namespace {

// The directories freshTempDir made, removed when the test program exits (a test that ends
// early on a failed REQUIRE, or forgets to, leaves none behind); REFLECTOR_KEEP_TEST_DIRS set
// keeps them for a look.
class TempDirRegistry {
 public:
  ~TempDirRegistry() {
    if (std::getenv("REFLECTOR_KEEP_TEST_DIRS")) return;
    for (const auto& dir : dirs_) {
      std::error_code ignored;
      std::filesystem::remove_all(dir, ignored);
    }
  }
  void add(const std::filesystem::path& dir) {
    std::lock_guard<std::mutex> lock(mutex_);
    dirs_.push_back(dir);
  }

 private:
  std::mutex mutex_;
  std::vector<std::filesystem::path> dirs_;
};

TempDirRegistry& tempDirRegistry() {
  static TempDirRegistry registry;
  return registry;
}

}  // namespace

std::filesystem::path freshTempDir(const std::string& name) {
  std::random_device entropy;
  auto dir = std::filesystem::temp_directory_path() / ("reflector-test-" + name + "-" + std::to_string(entropy()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  tempDirRegistry().add(dir);
  return dir;
}

CommandResult runReflector(const std::string& arguments, const std::string& shellPrefix) {
  CommandResult result;
  std::string command = shellPrefix + "'" + reflectorBinary().string() + "' " + arguments + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer;
  std::size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) result.output.append(buffer.data(), n);
  int status = ::pclose(pipe);
  if (WIFEXITED(status)) result.exitCode = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
  return result;
}

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace reflector::test
