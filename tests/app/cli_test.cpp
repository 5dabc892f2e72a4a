#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <utility>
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

TEST_CASE("a command line CLI11 refuses is one line naming the command and the option") {
  // (It was the bare message and a second line of usage hint, without "reflector:".)
  const std::string problem = quoted(sourceDir() / "assets" / "problems" / "example.json");
  const CommandResult range = runReflector("design " + problem + " --out /nonexistent/x --max-seconds -1");
  CHECK(range.exitCode == 2);
  CHECK(range.output.rfind("reflector: design: --max-seconds: ", 0) == 0);
  CHECK(std::count(range.output.begin(), range.output.end(), '\n') == 1);
  const CommandResult twice = runReflector("design " + problem + " --out /nonexistent/x --method fast --method trace");
  CHECK(twice.exitCode == 2);
  CHECK(twice.output.rfind("reflector: design: --method: ", 0) == 0);
  const CommandResult missing = runReflector("info");
  CHECK(missing.exitCode == 2);
  CHECK(missing.output == "reflector: info: FILE is required (reflector info --help lists the options)\n");
}

TEST_CASE("a path given empty is refused naming the option, exit 2, by every command") {
  // (A script's unset variable: design said "cannot create directory ''", convert and simulate
  // "an output path is empty", mesh "'' ends in a separator", none naming the option.)
  const std::string problem = quoted(sourceDir() / "assets" / "problems" / "example.json");
  const std::pair<std::string, std::string> cases[] = {
      {"mesh " + problem + " --out ''", "reflector: mesh: --out: is empty: name a file (.obj, .ply, .stl or .csv)"},
      {"design " + problem + " --out ''", "reflector: design: --out: is empty: name a directory"},
      {"design " + problem + " --out /nonexistent/x --log ''",
       "reflector: design: --log: is empty: name a file, or '-' for stdout"},
      {"demo --out ''", "reflector: demo: --out: is empty: name a directory"},
      {"experiment table1 --out ''", "reflector: experiment: --out: is empty: name a directory"},
      {"simulate " + problem + " --out ''", "reflector: simulate: --out: is empty: name a file (.cgamma, .ies or .ldt)"},
      {"convert " + problem + " ''", "reflector: convert: OUT: is empty: name a file (.cgamma, .ies or .ldt)"},
      // Inputs: ": no such file", or (--reflector, --problem) the default taken silently.
      {"info ''", "reflector: info: FILE: is empty: name a file"},
      {"convert '' x.ies", "reflector: convert: IN: is empty: name a file (.cgamma, .ies or .ldt)"},
      {"design '' --out /nonexistent/x", "reflector: design: PROBLEM: is empty: name a problem file (.json)"},
      {"mesh '' --out x.obj", "reflector: mesh: PROBLEM: is empty: name a problem file (.json)"},
      {"simulate '' --out x.ies", "reflector: simulate: PROBLEM: is empty: name a problem file (.json)"},
      {"simulate " + problem + " --reflector '' --out /nonexistent/x.ies",
       "reflector: simulate: --reflector: is empty: name a mesh (.obj, .ply, .stl) or a heights or profile .csv"},
      {"experiment unseen --out /nonexistent/x --problem ''",
       "reflector: experiment: --problem: is empty: name a problem file (.json)"},
      {"experiment table1 --out /nonexistent/x --problems ''", "reflector: experiment: --problems: is empty: name a directory"},
  };
  for (const auto& entry : cases) {
    const CommandResult result = runReflector(entry.first);
    const std::string said = entry.first + " said " + result.output;
    CHECK_MESSAGE(result.exitCode == 2, said);
    CHECK_MESSAGE(result.output.rfind(entry.second, 0) == 0, said);
  }
  // Blanks only (a legal file name, a script's variable holding a space): refused alike, before
  // anything is written (`--out ' '` made a directory named ' ', helper-75).
  auto dir = freshTempDir("cli-blank");
  const std::pair<std::string, std::string> blanks[] = {
      {"design " + problem + " --out ' '", "reflector: design: --out: is only blanks: name a directory"},
      {"simulate " + problem + " --out '  '", "reflector: simulate: --out: is only blanks: name a file (.cgamma, .ies or .ldt)"},
      {"info ' '", "reflector: info: FILE: is only blanks: name a file"},
  };
  for (const auto& entry : blanks) {
    const CommandResult result = runReflector(entry.first, "cd " + quoted(dir) + " && ");
    const std::string said = entry.first + " said " + result.output;
    CHECK_MESSAGE(result.exitCode == 2, said);
    CHECK_MESSAGE(result.output.rfind(entry.second, 0) == 0, said);
  }
  CHECK(std::filesystem::is_empty(dir));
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

TEST_CASE("a count option takes whole numbers as digits or as 1e5, and refuses anything else with exit 2") {
  // (CLI11 alone refused "--max-rays 2e8", the default its help gave, as "not in range".)
  const std::string example = quoted(sourceDir() / "assets" / "problems" / "example.json");
  auto dir = freshTempDir("cli-count");
  {
    const CommandResult traced =
        runReflector("simulate " + example + " --method trace --rays 4e4 --seed 7E0 --out " + quoted(dir / "s.cgamma"));
    INFO(traced.output);
    CHECK(traced.exitCode == 0);
    CHECK(traced.output.find("trace (40000 paths, 10 batches, seed 7,") != std::string::npos);
  }
  std::filesystem::remove_all(dir);
  struct Case {
    std::string arguments, message;
  };
  const std::string problem = quoted(sourceDir() / "assets" / "problems" / "coarse" / "paper-A.json");
  const std::vector<Case> cases = {
      {"simulate " + example + " --rays 1.25e1", "--rays: must be a whole number in [2, 1000000000000], got 1.25e1"},
      // (The help said [1, ...] where 1 was refused: the tracer needs two batches.)
      {"simulate " + example + " --rays 1", "--rays: must be a whole number in [2, 1000000000000], got 1"},
      {"simulate " + example + " --rays 2e12", "--rays: must be a whole number in [2, 1000000000000], got 2e12"},
      {"simulate " + example + " --rays -3", "got -3"},
      {"simulate " + example + " --rays 0x10", "--rays: must be a whole number in [2, 1000000000000], got '0x10' (decimal digits"},
      {"simulate " + example + " --rays 99999999999999999999999", "got 99999999999999999999999"},
      {"simulate " + example + " --seed -1", "--seed: must be a whole number in [0, 9223372036854775807], got -1"},
      {"simulate " + example + " --seed 1e23", "got 1e23"},
      {"design " + problem + " --max-evaluations 1e3.5", "--max-evaluations: must be a whole number in ["},
      {"experiment optimizers --max-rays 2.5", "--max-rays: must be a whole number"},
      {"bench --rays 1e3", "--rays: must be a whole number in [10000, 10000000], got 1e3"},
      {"mesh " + problem + " --nx 2e3", "--nx: must be a whole number in [1, 1024], got 2e3"},
      {"simulate " + example + " --threads -1", "--threads: must be a whole number in [0, 1024], got -1"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.arguments);
    const bool bench = c.arguments.rfind("bench", 0) == 0;
    const CommandResult result = runReflector(c.arguments + (bench ? "" : " --out " + quoted(dir / "x")));
    CHECK(result.exitCode == 2);
    CHECK(result.output.find(c.message) != std::string::npos);
  }
  CHECK_FALSE(std::filesystem::exists(dir));  // nothing written
}
