#include <doctest/doctest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "test_support.h"

using namespace reflector::test;

TEST_CASE("usage errors exit 2 and help exits 0") {
  CHECK(runReflector("").exitCode == 2);
  const CommandResult unknown = runReflector("no-such-command");
  CHECK(unknown.exitCode == 2);
  CHECK(unknown.output.find("unknown command 'no-such-command' (one of info, mesh,") != std::string::npos);
  auto help = runReflector("--help");
  CHECK(help.exitCode == 0);
  CHECK(help.output.find("info") != std::string::npos);
  for (const char* sub : {"info", "convert", "mesh", "simulate", "design", "bench"}) {
    auto result = runReflector(std::string(sub) + " --help");
    CHECK(result.exitCode == 0);
    CHECK(result.output.find("Example") != std::string::npos);
  }
}

TEST_CASE("a floating-point option refuses NaN, infinities and text with exit 2, naming the option") {
  // (CLI11's Range lets NaN through: --max-seconds nan ran with no time limit.) Each is refused
  // while the command line is read, before any file is opened or written.
  const std::string problem = quoted(sourceDir() / "assets" / "problems" / "coarse" / "paper-A.json");
  auto dir = freshTempDir("cli-nan");
  struct Case {
    std::string arguments, option;
  };
  const std::vector<Case> cases = {
      {"design " + problem + " --out " + quoted(dir / "d") + " --max-seconds nan", "--max-seconds"},
      {"design " + problem + " --out " + quoted(dir / "d") + " --max-seconds inf", "--max-seconds"},
      {"demo --out " + quoted(dir / "d") + " --max-seconds NaN", "--max-seconds"},
      {"experiment unseen --out " + quoted(dir / "d") + " --ray-scale nan", "--ray-scale"},
      {"experiment unseen --out " + quoted(dir / "d") + " --manufacturing-mm -nan", "--manufacturing-mm"},
      {"experiment table1 --out " + quoted(dir / "d") + " --max-seconds abc", "--max-seconds"},
      {"convert in.ies " + quoted(dir / "x.ldt") + " --gamma-step nan", "--gamma-step"},
      {"convert in.ies " + quoted(dir / "x.ldt") + " --c-step nan", "--c-step"},
      {"info in.obj --case-height nan", "--case-height"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.arguments);
    const CommandResult result = runReflector(c.arguments);
    CHECK(result.exitCode == 2);
    CHECK(result.output.find(c.option) != std::string::npos);
    CHECK((result.output.find("finite") != std::string::npos || result.output.find("no number") != std::string::npos));
  }
  CHECK(std::filesystem::is_empty(dir));  // nothing written
  std::filesystem::remove_all(dir);
}
