#include "test_support.h"

#include <fstream>
#include <sstream>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <random>

namespace reflector::test {

std::filesystem::path freshTempDir(const std::string& name) {
  std::random_device entropy;
  auto dir = std::filesystem::temp_directory_path() / ("reflector-test-" + name + "-" + std::to_string(entropy()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

CommandResult runReflector(const std::string& arguments) {
  CommandResult result;
  std::string command = "'" + reflectorBinary().string() + "' " + arguments + " 2>&1";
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
