#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/file_io.h"
#include "core/math.h"
#include "test_support.h"

using namespace reflector::test;

namespace {
std::string example() { return "'" + (sourceDir() / "assets/problems/example.json").string() + "'"; }

// An OBJ fan of `segments` triangles from a centre at (0, 0, centreZ) to a regular polygon of
// radius 40 mm at rimZ: a flat disc (both 30) or a cone.
std::string fanObj(double centreZ, double rimZ, int segments) {
  std::string obj = "v 0 0 " + std::to_string(centreZ) + "\n";
  for (int k = 0; k < segments; ++k) {
    const double angle = 2.0 * reflector::kPi * k / segments;
    obj += "v " + std::to_string(40.0 * std::cos(angle)) + " " + std::to_string(40.0 * std::sin(angle)) + " " +
           std::to_string(rimZ) + "\n";
  }
  for (int k = 0; k < segments; ++k) obj += "f 1 " + std::to_string(2 + (k + 1) % segments) + " " + std::to_string(2 + k) + "\n";
  return obj;
}
// Whether every warning line of output is the fast method's split check (coarse meshes: a 2 x 4
// lattice's pieces are up to 46 degrees across), i.e. no other rule warned.
bool onlySplitWarnings(const std::string& output) {
  std::istringstream lines(output);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("warning: ", 0) == 0 && line.rfind("warning: the fast far field moves by", 0) != 0) return false;
  }
  return true;
}

// The JSON object in output (stdout and stderr come together: what lies between its braces).
nlohmann::json jsonIn(const std::string& output) {
  const std::size_t open = output.find('{'), close = output.rfind('}');
  REQUIRE(open != std::string::npos);
  return nlohmann::json::parse(output.substr(open, close - open + 1));
}
}  // namespace

TEST_CASE("simulate traces the start, prints the balance and Error_2, and writes the far field") {
  auto dir = freshTempDir("simulate");
  CommandResult result = runReflector("simulate " + example() + " --rays 40000 --threads 2 --out '" +
                                      (dir / "start.ies").string() + "'");
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  CHECK(result.output.find("escaped downward") != std::string::npos);
  CHECK(result.output.find("paths/s") != std::string::npos);
  CHECK(result.output.find("Error_2") != std::string::npos);
  auto info = nlohmann::json::parse(runReflector("info --json '" + (dir / "start.ies").string() + "'").output);
  CHECK(info["c_angles"]["count"] == 34);  // the problem's target grid
  // The isotropic 1000 lm lamp under a Phong reflector: the escaped flux is at most the lamp's.
  CHECK(info["flux_lm"]["total"].get<double>() > 300);
  CHECK(info["flux_lm"]["total"].get<double>() < 1000);
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate runs the fast method and a user's own mesh on a chosen grid") {
  auto dir = freshTempDir("simulate");
  auto obj = (dir / "mine.obj").string();
  REQUIRE(runReflector("mesh " + example() + " --shape target --nx 16 --ny 32 --out '" + obj + "'").exitCode == 0);
  for (const std::string method : {"fast", "trace"}) {
    CommandResult result = runReflector("simulate " + example() + " --reflector '" + obj + "' --method " + method +
                                        " --rays 40000 --grid 36x37 --out '" + (dir / (method + ".cgamma")).string() + "'");
    INFO(result.output);
    CHECK(result.exitCode == 0);
    // --rays does not act on the fast method, and the run says so (not ignored silently).
    CHECK((result.output.find("note: --rays does not act here: --method fast (deterministic, no rays)") != std::string::npos) ==
          (method == "fast"));
    auto info = nlohmann::json::parse(runReflector("info --json '" + (dir / (method + ".cgamma")).string() + "'").output);
    CHECK(info["c_angles"]["count"] == 36);
    CHECK(info["gamma_angles"]["count"] == 37);
    // A paraboloid with the lamp at its focus sends its light down: the peak is near nadir.
    CHECK(info["max_intensity_cd"]["gamma_deg"].get<double>() <= 10.0);
    CHECK(result.output.find("slender") == std::string::npos);  // a lattice's triangles are not
  }
  // A flat disc at z = 30 as a fan of 64 triangles from its centre (each 40 mm long, 3.9 mm
  // wide): the fast method says its footprints may ring there; the tracer needs no warning.
  reflector::writeFileAtomic(dir / "fan.obj", fanObj(30.0, 30.0, 64));
  for (const std::string method : {"fast", "trace"}) {
    CommandResult result = runReflector("simulate " + example() + " --reflector " + quoted(dir / "fan.obj") + " --method " +
                                        method + " --rays 20000 --grid 36x19 --out " + quoted(dir / "fan.cgamma"));
    INFO(result.output);
    CHECK(result.exitCode == 0);
    CHECK((result.output.find("100 % of its area is in slender triangles") != std::string::npos) == (method == "fast"));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate --method fast checks its split against a finer one and warns when the far field moves") {
  // A 200 mm square mirror of 4 x 4 cells 30 mm over example.json's lamp, straight under its
  // middle vertex: the fixed 3 x 3 split leaves pieces up to 25 degrees across, and its far
  // field is far from the image lamp's (no reflected light at the nadir: helper-79).
  auto dir = freshTempDir("simulate-split");
  std::string obj;
  for (int j = 0; j <= 4; ++j)
    for (int i = 0; i <= 4; ++i) obj += "v " + std::to_string(-100 + 50 * i) + " " + std::to_string(-100 + 50 * j) + " 40\n";
  for (int j = 0; j < 4; ++j) {
    for (int i = 0; i < 4; ++i) {
      const int a = 1 + j * 5 + i, b = a + 1, c = a + 5, d = a + 6;
      obj += "f " + std::to_string(a) + " " + std::to_string(d) + " " + std::to_string(b) + "\n";
      obj += "f " + std::to_string(a) + " " + std::to_string(c) + " " + std::to_string(d) + "\n";
    }
  }
  reflector::writeFileAtomic(dir / "plane.obj", obj);
  const std::string text = reflector::readFile(sourceDir() / "assets/problems/example.json");
  const auto finer = dir / "finer.json";
  const std::string batches = "\"batches\": 10}";
  REQUIRE(text.find(batches) != std::string::npos);
  reflector::writeFileAtomic(finer, std::string(text).replace(text.find(batches), batches.size(),
                                                              "\"batches\": 10, \"fast_subtriangle_deg\": 2.5}"));
  struct Case {
    std::string problem, method;
    bool warned;
  };
  for (const Case& c : {Case{example(), "fast", true}, Case{example(), "trace", false}, Case{quoted(finer), "fast", false}}) {
    const CommandResult result = runReflector("simulate " + c.problem + " --reflector " + quoted(dir / "plane.obj") +
                                              " --method " + c.method + " --rays 20000 --grid 36x37 --json --out " +
                                              quoted(dir / "plane.cgamma"));
    INFO(c.problem, " ", c.method, ": ", result.output);
    REQUIRE(result.exitCode == 0);
    CHECK((result.output.find("warning: the fast far field moves by") != std::string::npos) == c.warned);
    const std::string json = result.output.substr(result.output.find("\n{") + 1);
    const auto report = nlohmann::json::parse(json);
    CHECK(report.contains("fast_split_check") == c.warned);
    if (c.warned) {
      CHECK(report["fast_split_check"]["widest_piece_deg"].get<double>() > 20.0);
      CHECK(report["fast_split_check"]["finer_piece_deg"].get<double>() <= 2.5);
      CHECK(report["fast_split_check"]["relative_change"].get<double>() > 0.1);
      CHECK(report["fast_split_check"]["worst_cell"]["finer_cd"].get<double>() > 0.0);
    }
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate warns of a reflector of the user's steeper than the problem's max_slope_deg") {
  // A cone of 45° (apex 40 mm up, a 32-gon of 40 mm at z = 0: its faces 45.1°) against limits of 40° and 50°.
  auto dir = freshTempDir("simulate");
  reflector::writeFileAtomic(dir / "cone.obj", fanObj(40.0, 0.0, 32));
  const std::string text = reflector::readFile(sourceDir() / "assets/problems/example.json");
  for (const int limit : {40, 50}) {
    const auto problem = dir / ("limited" + std::to_string(limit) + ".json");
    reflector::writeFileAtomic(problem, "{\"max_slope_deg\": " + std::to_string(limit) + ", " + text.substr(text.find('{') + 1));
    CommandResult result = runReflector("simulate " + quoted(problem) + " --reflector " + quoted(dir / "cone.obj") +
                                        " --method fast --grid 36x19 --out " + quoted(dir / "cone.cgamma"));
    INFO(result.output);
    CHECK(result.exitCode == 0);
    CHECK((result.output.find("are steeper than the problem's max_slope_deg 40") != std::string::npos) == (limit == 40));
    CHECK((result.output.find("faces up to 45.1 deg (100 % of its area)") != std::string::npos) == (limit == 40));  // (the 32-gon's apothem)
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate does not call a face steeper than max_slope_deg for what its float32 vertices can tilt it") {
  // Two faces at 45.02 deg against a 45 deg limit: a 10 mm one at the origin, which floats tilt
  // by 2e-5 deg, and a 0.02 mm sliver 80 mm out (a design's rim triangle), which they tilt by up
  // to 0.09 deg and which reads 45.025 deg from floats (a 45-limited design's own reflector.obj
  // was warned about at 45.0002).
  auto dir = freshTempDir("simulate-float-slope");
  const double rise = std::tan(45.02 * reflector::kPi / 180.0);
  auto face = [&](const char* name, double x, double edge) {
    std::ofstream(dir / name) << std::setprecision(17) << "v " << x << " 0 10\nv " << x + edge << " 0 " << 10 + edge * rise << "\nv " << x << " " << edge
                              << " 10\nf 1 3 2\n";
  };
  face("big.obj", 0.0, 10.0);
  face("sliver.obj", 80.0, 0.02);
  // A vertical wall (no plan at all): steeper whatever the rounding.
  std::ofstream(dir / "wall.obj") << "v 0 0 0\nv 10 0 0\nv 0 0 10\nf 1 2 3\n";
  std::string text = reflector::readFile(sourceDir() / "assets/problems/example.json");
  reflector::writeFileAtomic(dir / "p.json", "{\"max_slope_deg\": 45, " + text.substr(text.find('{') + 1));
  for (const char* name : {"big.obj", "sliver.obj", "wall.obj"}) {
    CAPTURE(name);
    CommandResult result = runReflector("simulate " + quoted(dir / "p.json") + " --reflector " + quoted(dir / name) +
                                        " --method fast --grid 36x19 --out " + quoted(dir / "f.cgamma"));
    INFO(result.output);
    CHECK(result.exitCode == 0);
    CHECK((result.output.find("are steeper than the problem's max_slope_deg 45") != std::string::npos) ==
          (std::string(name) != "sliver.obj"));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate's --rays act on the tracer, whichever method the problem names") {
  auto dir = freshTempDir("simulate-rays");
  nlohmann::json problem = nlohmann::json::parse(slurp(sourceDir() / "assets/problems/example.json"));
  problem["simulation"]["method"] = "fast";
  std::ofstream(dir / "fast.json") << problem.dump();
  // --method trace on a fast problem: the rays are traced, no note.
  CommandResult traced = runReflector("simulate " + quoted(dir / "fast.json") + " --method trace --rays 20000 --out " + quoted(dir / "t.cgamma"));
  INFO(traced.output);
  CHECK(traced.exitCode == 0);
  CHECK(traced.output.find("trace (20000 paths") != std::string::npos);
  CHECK(traced.output.find("note:") == std::string::npos);
  // The problem's fast method: the note names where it comes from.
  CommandResult fast = runReflector("simulate " + quoted(dir / "fast.json") + " --rays 20000 --seed 3 --out " + quoted(dir / "f.cgamma"));
  INFO(fast.output);
  CHECK(fast.exitCode == 0);
  CHECK(fast.output.find("note: --rays and --seed do not act here: the problem's simulation.method is fast") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate warns of a heights CSV outside the case or the border's bounds, and refuses heights past 10 m") {
  auto dir = freshTempDir("simulate-csv");
  const std::string header = "# reflector heights nx=2 ny=4 xmin=-100 xmax=100 ymin=-50 ymax=50\n";
  auto run = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return runReflector("simulate " + example() + " --method fast --reflector " + quoted(dir / name) + " --out " +
                        quoted(dir / "x.ies"));
  };
  CommandResult low = run("low.csv", header + "30,30\n-500,30\n30,30\n30,30\n");
  INFO(low.output);
  CHECK(low.exitCode == 0);
  CHECK(low.output.find("low.csv: 1 height lies outside the case [0, 60] mm (1 below 0, the lowest -500 mm at (-50, -12.5) mm): "
                        "simulated as given") != std::string::npos);
  // Both sides, each with its worst (the range of all the heights was given, the good ones' with the bad).
  CommandResult both = run("both.csv", header + "30,30\n-500,-2\n30,70\n30,65\n");
  INFO(both.output);
  CHECK(both.exitCode == 0);
  CHECK(both.output.find("both.csv: 4 heights lie outside the case [0, 60] mm (2 below 0, the lowest -500 mm at (-50, -12.5) mm; "
                         "2 above 60, the highest 70 mm at (50, 12.5) mm): simulated as given") != std::string::npos);
  CommandResult shifted = run("shifted.csv", "# reflector heights nx=2 ny=4 xmin=-50 xmax=100 ymin=-50 ymax=50\n30,30\n30,30\n30,30\n30,30\n");
  INFO(shifted.output);
  CHECK(shifted.exitCode == 0);
  CHECK(shifted.output.find("are not the border's (x -100..100, y -50..50): resampled onto the border's lattice") != std::string::npos);
  CommandResult inside = run("inside.csv", header + "30,30\n30,30\n30,30\n30,30\n");
  INFO(inside.output);
  CHECK(inside.exitCode == 0);
  CHECK(onlySplitWarnings(inside.output));
  CommandResult huge = run("huge.csv", header + "30,1e300\n30,30\n30,30\n30,30\n");
  INFO(huge.output);
  CHECK(huge.exitCode == 2);
  CHECK(huge.output.find("huge.csv: the height 1e+300 mm at column 1, row 0 lies beyond 10000 mm") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate holds a mesh of the user's to the heights CSV's rules: the case warned of, 10 m refused, no area said") {
  // (helper-72: a pyramid 100 mm high in a 60 mm case and a 10 km spike went unsaid; a vertex at
  // 1e30 mm traced with nothing absorbed and a lamp "not under the reflector".)
  auto dir = freshTempDir("simulate-mesh");
  const std::string base = "v -100 -50 0\nv 100 -50 0\nv 100 50 0\nv -100 50 0\n";
  auto run = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return runReflector("simulate " + example() + " --method fast --reflector " + quoted(dir / name) + " --out " +
                        quoted(dir / "x.ies"));
  };
  CommandResult tall = run("tall.obj", base + "v 0 0 100\nv 0 0 -3\nf 1 2 5\nf 2 3 5\nf 3 4 6\nf 4 1 6\n");
  INFO(tall.output);
  CHECK(tall.exitCode == 0);
  CHECK(tall.output.find("tall.obj: 2 vertices lie outside the case [0, 60] mm in z (1 below 0, the lowest at z = -3 mm "
                         "(vertex 6); 1 above 60, the highest at z = 100 mm (vertex 5)): simulated as given") != std::string::npos);
  CommandResult inside = run("inside.obj", base + "v 0 0 40\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n");
  INFO(inside.output);
  CHECK(inside.exitCode == 0);
  CHECK(onlySplitWarnings(inside.output));
  std::ofstream(dir / "huge.obj") << base + "v 0 0 1e30\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n";
  CommandResult huge = runReflector("simulate " + example() + " --method fast --reflector " + quoted(dir / "huge.obj") +
                                    " --out " + quoted(dir / "huge.ies"));
  INFO(huge.output);
  CHECK(huge.exitCode == 2);
  CHECK(huge.output.find("huge.obj: vertex 5 at (0, 0, 1e+30) mm lies beyond 10000 mm") != std::string::npos);
  CHECK(!std::filesystem::exists(dir / "huge.ies"));
  CommandResult flat = run("flat.obj", "v 0 0 30\nv 1 0 30\nv 2 0 30\nf 1 2 3\n");
  INFO(flat.output);
  CHECK(flat.output.find("flat.obj: its triangles have no area: the reflector reflects nothing") != std::string::npos);
  std::filesystem::remove_all(dir);
}

#if defined(__SANITIZE_ADDRESS__)
#define REFLECTOR_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define REFLECTOR_TEST_ASAN 1
#endif
#endif

#ifndef REFLECTOR_TEST_ASAN  // (AddressSanitizer reserves terabytes of address space: no ulimit -v)
TEST_CASE("a run out of memory says so and exits 2, writing nothing") {
  // The largest grid --grid takes, with the fast method, in 1.5 GB of address space (it takes
  // 5.5 GB): "internal error: std::bad_alloc", exit 1, until 2026-12-25 (helper-72).
  auto dir = freshTempDir("simulate-memory");
  CommandResult result = runReflector("simulate " + example() + " --method fast --grid 3600x1801 --out " +
                                      quoted(dir / "x.cgamma"), "ulimit -v 1500000; ");
  INFO(result.output);
  CHECK(result.exitCode == 2);
  CHECK(result.output.find("reflector: out of memory: the grid, lattice, batches or rays asked for need more memory") !=
        std::string::npos);
  CHECK(result.output.find("internal error") == std::string::npos);
  CHECK(!std::filesystem::exists(dir / "x.cgamma"));
  std::filesystem::remove_all(dir);
}
#endif

TEST_CASE("simulate refuses a grid whose batches would not fit, naming --grid or simulation.batches") {
  // (--grid 3600x1801, the largest the option takes, held 5.2 GB at 10 batches.)
  auto dir = freshTempDir("simulate-grid");
  CommandResult big = runReflector("simulate " + example() + " --method trace --grid 3600x1801 --out " + quoted(dir / "x.cgamma"));
  INFO(big.output);
  CHECK(big.exitCode == 2);
  CHECK(big.output.find("key '--grid': 6483600 cells x 10 batches: at most 16777216 for the tracer") != std::string::npos);
  CHECK(!std::filesystem::exists(dir / "x.cgamma"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate says what an IES or EULUMDAT output drops past the horizon, as convert does") {
  // A small triangle far from the lamp: the direct light fills the grid's last cell, half past 90°.
  auto dir = freshTempDir("simulate");
  std::ofstream(dir / "tri.obj") << "v 90 40 1\nv 95 40 1\nv 90 45 1\nf 1 2 3\n";
  for (const char* name : {"tri.ies", "tri.ldt", "tri.cgamma"}) {
    CommandResult result = runReflector("simulate " + example() + " --method fast --reflector " + quoted(dir / "tri.obj") + " --json --out " +
                                        quoted(dir / name));
    INFO(result.output);
    REQUIRE(result.exitCode == 0);
    const std::string warning = (dir / name).string() + ": the grid's gamma cells reach past 90 deg, where an IES or EULUMDAT file "
                                                        "ending there holds one hemisphere: it reads back 500 lm of its 516.36 lm (-3.2 %)";
    // (The .cgamma file keeps the half cell: no warning there.)
    const bool lossy = std::string(name) != "tri.cgamma";
    CHECK((result.output.find("warning: " + warning) != std::string::npos) == lossy);
    const auto json = nlohmann::json::parse(result.output.substr(result.output.find('{'), result.output.rfind('}') - result.output.find('{') + 1));
    bool listed = false;
    for (const auto& entry : json["warnings"]) listed = listed || entry.get<std::string>().rfind(warning, 0) == 0;
    CHECK(listed == lossy);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate says when the fast method's balance does not close: a lamp beside the reflector") {
  // The L-shape with its lamp outside the L (helper-63): 668 direct + 238 intercepted of 800 lm,
  // 882 lm written, unsaid beyond the general warning; under the L it closes and nothing is said.
  auto dir = freshTempDir("simulate");
  nlohmann::json problem = nlohmann::json::parse(slurp(sourceDir() / "assets" / "problems" / "l-shape.json"));
  for (const bool beside : {true, false}) {
    problem["lamp"]["position_mm"] = beside ? nlohmann::json::array({50, 25, 8}) : nlohmann::json::array({-40, -20, 8});
    std::ofstream(dir / "p.json") << problem.dump();
    CommandResult result = runReflector("simulate " + quoted(dir / "p.json") + " --method fast --grid 36x37 --out " + quoted(dir / "f.cgamma"));
    INFO(result.output);
    REQUIRE(result.exitCode == 0);
    CHECK((result.output.find("warning: the fast method's balance does not close: direct ") != std::string::npos) == beside);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate refuses bad options with exit 2 and writes nothing") {
  auto dir = freshTempDir("simulate");
  auto out = (dir / "x.cgamma").string();
  struct Bad {
    std::string arguments, message;
  };
  for (const Bad& bad : {Bad{"--grid 36", "--grid"}, Bad{"--grid 0x10", "--grid"}, Bad{"--method slow", "--method"},
                         Bad{"--reflector '" + (dir / "none.obj").string() + "'", "none.obj"},
                         Bad{"--reflector '" + (dir / "r.txt").string() + "'", "--reflector"},
                         Bad{"--shape side", "--shape"}, Bad{"--rays 0", "--rays"},
                         // (CLI11 read both as 2^64 - 1.)
                         Bad{"--seed -1", "--seed: must be a whole number"}, Bad{"--seed 1e23", "--seed"},
                         // Options that contradict each other: refused, not one ignored.
                         Bad{"--shape start --reflector '" + (dir / "none.obj").string() + "'",
                             "key '--shape': names one of the problem's shapes, and --reflector gives the reflector"}}) {
    INFO(bad.arguments);
    CommandResult result = runReflector("simulate " + example() + " " + bad.arguments + " --out '" + out + "'");
    INFO(result.output);
    CHECK(result.exitCode == 2);
    CHECK(result.output.find(bad.message) != std::string::npos);
  }
  CommandResult png = runReflector("simulate " + example() + " --out '" + (dir / "x.png").string() + "'");
  CHECK(png.exitCode == 2);
  CHECK_FALSE(std::filesystem::exists(out));
  // An output that cannot be written is refused before the simulation, not after it (a
  // 20 M-ray trace used to run to its end first).
  std::filesystem::create_directories(dir / "taken.ies");
  for (const auto& [place, message] : {std::pair<std::filesystem::path, std::string>{dir / "missing" / "x.ies", "does not exist"},
                                       {dir / "taken.ies", "cannot write: is a directory"}}) {
    CommandResult refused = runReflector("simulate " + example() + " --rays 20000000 --out '" + place.string() + "'");
    INFO(refused.output);
    CHECK(refused.exitCode == 2);
    CHECK(refused.output.find(message) != std::string::npos);
    CHECK(refused.output.find("method") == std::string::npos);  // nothing simulated
  }
  // So is a target file that cannot be read (it used to be read after the trace).
  nlohmann::json problem = nlohmann::json::parse(slurp(sourceDir() / "assets/problems/example.json"));
  problem["target"] = {{"file", "t.ies"}};
  std::ofstream(dir / "t.json") << problem.dump();
  std::ofstream(dir / "t.ies") << "IESNA:LM-63-2002\nTILT=NONE\n1 1000 1 3 1 1 2 0 0 0\n1 1 0\n0 45\n";
  CommandResult truncated = runReflector("simulate " + quoted(dir / "t.json") + " --rays 20000000 --out " + quoted(dir / "x.ies"));
  INFO(truncated.output);
  CHECK(truncated.exitCode == 2);
  CHECK(truncated.output.find("t.ies") != std::string::npos);
  CHECK(truncated.output.find("method") == std::string::npos);
  // An output that is the problem's own target file (or a link to it) is refused, the file kept
  // (it was overwritten by the simulation, exit 0).
  std::ofstream(dir / "t.ies") << slurp(sourceDir() / "assets" / "lamps" / "project-downlight.ies");
  const std::string before = slurp(dir / "t.ies");
  std::filesystem::create_symlink("t.ies", dir / "link.ies");
  for (const char* name : {"t.ies", "link.ies"}) {
    CommandResult overwrite = runReflector("simulate " + quoted(dir / "t.json") + " --method fast --out " + quoted(dir / name));
    INFO(overwrite.output);
    CHECK(overwrite.exitCode == 2);
    CHECK(overwrite.output.find("key '--out': '" + (dir / name).string() + "' is the problem's target.file: it would be overwritten") !=
          std::string::npos);
    CHECK(slurp(dir / "t.ies") == before);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("the fast method's flux line says what lies beyond a grid short of the horizon") {
  // paper-A with its target grid cut at γ 30°: the direct light is counted on the grid, the
  // reflected light wherever it goes (the line read direct 69.7 + reflected 541.8 against 201 down).
  auto dir = freshTempDir("simulate-beyond");
  nlohmann::json problem = nlohmann::json::parse(slurp(sourceDir() / "assets/problems/paper-A.json"));
  problem["target_grid"]["gamma_max_deg"] = 30;
  std::ofstream(dir / "short.json") << problem.dump();
  CommandResult result = runReflector("simulate " + quoted(dir / "short.json") + " --method fast --out " + quoted(dir / "s.cgamma"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  const std::size_t at = result.output.find("flux       emitted 1000 lm: direct ");
  REQUIRE(at != std::string::npos);
  double direct = 0, reflected = 0, intercepted = 0, beyond = 0, downward = 0;
  REQUIRE(std::sscanf(result.output.c_str() + at,
                      "flux       emitted 1000 lm: direct %lf on the grid, reflected %lf of %lf intercepted (%lf of it "
                      "beyond the grid); on the grid downward %lf",
                      &direct, &reflected, &intercepted, &beyond, &downward) == 5);
  CHECK(direct + reflected - beyond == doctest::Approx(downward).epsilon(1e-5));
  CHECK(beyond > 100.0);
  // On the problem's own grid (to γ 93.75°) nothing of it lies beyond.
  CommandResult whole = runReflector("simulate " + quoted(sourceDir() / "assets/problems/paper-A.json") + " --method fast --out " +
                                     quoted(dir / "w.cgamma"));
  CHECK(whole.output.find("beyond the grid") == std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a 0-90 degree IES target is measured alike by design and simulate") {
  // The target resampled onto the problem's grid takes the grid's cells: design tallied on the
  // file's hemisphere cells and simulate on the grid's, so their errors differed (281.21 and
  // 285.68 in one run; the 90° row twice as high in design's far field). The lamp at 0.5 mm lights
  // the horizon directly.
  auto dir = freshTempDir("simulate");
  const std::string problem = R"({"name": "ies-target", "border": {"type": "rectangle", "width_mm": 200, "depth_mm": 100},
    "case_height_mm": 60, "grid": {"nx": 2, "ny": 4}, "symmetry": "bilateral",
    "lamp": {"position_mm": [0, 0, 0.5], "flux_lm": 1000},
    "material": {"type": "mirror", "reflectance": 0.9}, "start": {"shape": "plane", "height_mm": 30},
    "target": {"file": ")" + sharedData("photometry/ies/photon-v2_9.IES").string() + R"("},
    "target_grid": {"c_count": 16, "gamma_count": 13, "gamma_max_deg": 90},
    "simulation": {"method": "fast"}, "optimizer": {"algorithm": "paper", "max_evaluations": 5}})";
  reflector::writeFileAtomic(dir / "p.json", problem);
  CommandResult design = runReflector("design " + quoted(dir / "p.json") + " --quiet --threads 1 --out " + quoted(dir / "d"));
  INFO(design.output);
  REQUIRE(design.exitCode == 0);
  const double initial = nlohmann::json::parse(slurp(dir / "d" / "report.json"))["initial_error"]["error_used"].get<double>();
  CommandResult simulated = runReflector("simulate " + quoted(dir / "p.json") + " --threads 1 --out " + quoted(dir / "s.cgamma"));
  INFO(simulated.output);
  REQUIRE(simulated.exitCode == 0);
  const auto at = simulated.output.find("Error_2 ");
  REQUIRE(at != std::string::npos);
  const double error2 = std::stod(simulated.output.substr(at + 8));
  CHECK(error2 == doctest::Approx(initial).epsilon(1e-6));
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate reads a profile CSV: one cut short is warned about, a CSV of neither kind is named so") {
  auto dir = freshTempDir("simulate-profile");
  const auto problem = dir / "round.json";
  std::ofstream(problem) << R"({"name": "round", "border": {"type": "circle", "radius_mm": 50, "segments": 64},
    "case_height_mm": 40, "grid": {"nx": 8, "ny": 8}, "symmetry": "rotational", "lamp": {"position_mm": [0, 0, 8]},
    "material": {"type": "mirror", "reflectance": 0.9}, "start": {"shape": "plane", "height_mm": 20},
    "target": {"shape": {"shape": "plane", "height_mm": 25}}, "simulation": {"method": "fast"}})";
  // Ends at r = 20 mm on a 50 mm circle: its last height holds out to the border.
  std::ofstream(dir / "short.csv") << "# reflector profile axis_x=0 axis_y=0 nx=8 ny=8\n0,30\n20,25\n";
  CommandResult cut = runReflector("simulate " + quoted(problem) + " --reflector " + quoted(dir / "short.csv") + " --out " +
                                   quoted(dir / "s.ies"));
  INFO(cut.output);
  CHECK(cut.exitCode == 0);
  CHECK(cut.output.find("short.csv:3: the profile ends at r = 20 mm") != std::string::npos);
  // The whole radius: no such warning.
  std::ofstream(dir / "whole.csv") << "# reflector profile axis_x=0 axis_y=0 nx=8 ny=8\n0,30\n50,0\n";
  CommandResult whole = runReflector("simulate " + quoted(problem) + " --reflector " + quoted(dir / "whole.csv") + " --out " +
                                     quoted(dir / "w.ies"));
  CHECK(whole.exitCode == 0);
  CHECK(whole.output.find("the profile ends") == std::string::npos);
  // More than a cell's side short (12.5 mm here; the lattice's points reach 47.6 mm): warned
  // about, where the cell's diagonal (17.7 mm) let it pass.
  for (const int end : {34, 36}) {
    CAPTURE(end);
    const std::string name = "end" + std::to_string(end) + ".csv";
    std::ofstream(dir / name) << "# reflector profile axis_x=0 axis_y=0 nx=8 ny=8\n0,30\n" << end << ",25\n";
    CommandResult ended = runReflector("simulate " + quoted(problem) + " --reflector " + quoted(dir / name) + " --out " +
                                       quoted(dir / "e.ies"));
    INFO(ended.output);
    CHECK(ended.exitCode == 0);
    CHECK((ended.output.find(name + ":3: the profile ends at r = " + std::to_string(end) + " mm, the lattice's points reach ") !=
           std::string::npos) == (end == 34));
  }
  // A profile on a problem that is not rotational: said, simulated as given.
  CHECK(whole.output.find("not rotational") == std::string::npos);
  std::string square = slurp(problem);
  square.replace(square.find("\"rotational\""), 12, "\"none\"");
  std::ofstream(dir / "square.json") << square;
  CommandResult unround = runReflector("simulate " + quoted(dir / "square.json") + " --reflector " + quoted(dir / "whole.csv") +
                                       " --out " + quoted(dir / "u.ies"));
  INFO(unround.output);
  CHECK(unround.exitCode == 0);
  CHECK(unround.output.find("whole.csv:1: a rotational design's profile, and the problem's symmetry is none, not rotational") !=
        std::string::npos);
  // Neither header: both kinds named, exit 2, nothing written.
  std::ofstream(dir / "plain.csv") << "radius_mm,height_mm\n0,30\n50,0\n";
  CommandResult plain = runReflector("simulate " + quoted(problem) + " --reflector " + quoted(dir / "plain.csv") + " --out " +
                                     quoted(dir / "p.ies"));
  CHECK(plain.exitCode == 2);
  CHECK(plain.output.find("plain.csv:1: expected a heights CSV ('# reflector heights") != std::string::npos);
  CHECK(plain.output.find("or a profile CSV ('# reflector profile") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "p.ies"));
  // ... with --lattice too, and an empty file (both were told they are "a heights CSV"; helper-72).
  std::ofstream(dir / "empty.csv") << "";
  for (const char* name : {"plain.csv", "empty.csv"}) {
    CAPTURE(name);
    CommandResult latticed = runReflector("simulate " + quoted(problem) + " --reflector " + quoted(dir / name) +
                                          " --lattice 8x8 --out " + quoted(dir / "p.ies"));
    CHECK(latticed.exitCode == 2);
    CHECK(latticed.output.find(std::string(name) + ":1: expected a heights CSV ('# reflector heights") != std::string::npos);
    CHECK(latticed.output.find("is a heights CSV") == std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate --json prints the same facts as one JSON object, for both methods") {
  auto dir = freshTempDir("simulate-json");
  CommandResult text = runReflector("simulate " + example() + " --method fast --out " + quoted(dir / "t.ies"));
  REQUIRE(text.exitCode == 0);
  CommandResult fast = runReflector("simulate " + example() + " --method fast --json --out " + quoted(dir / "f.ies"));
  INFO(fast.output);
  REQUIRE(fast.exitCode == 0);
  CHECK(fast.output.find("Error_2    ") == std::string::npos);  // no text lines
  const auto f = jsonIn(fast.output);
  CHECK(f["method"] == "fast");
  // The 2 x 4 start plane's pieces are coarse: the split check's figures and its warning are in the object.
  CHECK(f["fast_split_check"]["relative_change"].get<double>() > 0.05);
  REQUIRE(f["warnings"].size() == 1);
  CHECK(f["warnings"][0].get<std::string>().find("the fast far field moves by") == 0);
  CHECK(f["error2"]["bar"].is_null());
  const std::size_t at = text.output.find("Error_2    ");
  REQUIRE(at != std::string::npos);
  CHECK(f["error2"]["value"].get<double>() == doctest::Approx(std::stod(text.output.substr(at + 11))).epsilon(1e-5));
  CHECK(f["flux_lm"]["emitted"].get<double>() == 1000.0);
  CHECK(f["grid"]["c_count"].get<int>() > 0);
  CHECK(f["warnings"].is_array());
  CHECK(f["notes"].empty());
  // A note said on stderr is in the object too.
  CommandResult noted = runReflector("simulate " + example() + " --method fast --rays 5 --json --out " + quoted(dir / "n.ies"));
  REQUIRE(noted.exitCode == 0);
  // (stdout and stderr come together here: the object is what lies between its braces.)
  const std::size_t open = noted.output.find('{'), close = noted.output.rfind('}');
  REQUIRE(open != std::string::npos);
  CHECK(noted.output.substr(0, open).find("note: --rays does not act") != std::string::npos);
  const auto n = nlohmann::json::parse(noted.output.substr(open, close - open + 1));
  REQUIRE(n["notes"].size() == 1);
  CHECK(n["notes"][0].get<std::string>().find("--rays does not act here") == 0);
  // … and the note that another --grid moves the target onto its cells (on the terminal only, before).
  CommandResult gridded = runReflector("simulate " + example() + " --method fast --grid 12x10 --json --out " + quoted(dir / "g.cgamma"));
  REQUIRE(gridded.exitCode == 0);
  const auto g = nlohmann::json::parse(gridded.output.substr(gridded.output.find('{'), gridded.output.rfind('}') - gridded.output.find('{') + 1));
  REQUIRE(g["notes"].size() == 1);
  CHECK(g["notes"][0].get<std::string>().find("on the --grid 12x10 cells, the target moved onto them") == 0);
  CHECK(std::filesystem::is_regular_file(dir / "f.ies"));
  CommandResult traced = runReflector("simulate " + example() + " --method trace --rays 20000 --threads 2 --json --out " +
                                      quoted(dir / "r.ies"));
  INFO(traced.output);
  REQUIRE(traced.exitCode == 0);
  const auto t = nlohmann::json::parse(traced.output);
  CHECK(t["method"] == "trace");
  CHECK(t["paths"].get<std::uint64_t>() == 20000);
  CHECK(t["error2"]["bar"].get<double>() > 0.0);
  CHECK(t["paths_per_second"].get<double>() > 0.0);
  const auto& flux = t["flux_lm"];
  CHECK(flux["escaped_downward"].get<double>() + flux["escaped_upward"].get<double>() + flux["absorbed"].get<double>() +
            flux["cut_at_max_bounces"].get<double>() + flux["roulette"].get<double>() ==
        doctest::Approx(flux["emitted"].get<double>()).epsilon(1e-6));
  // Bad input is still one message and exit 2.
  CommandResult bad = runReflector("simulate " + example() + " --json --grid 0x0 --out " + quoted(dir / "b.ies"));
  CHECK(bad.exitCode == 2);
  CHECK(bad.output.find("key '--grid'") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate warns when its trace runs under the target's own seed") {
  // Ray k draws from stream (seed, k): under the target's seed 7 the trace's paths are the
  // target's first ones, and Error_2 reads low.
  const std::string problem = "'" + (sourceDir() / "assets/problems/coarse/paper-A.json").string() + "'";
  auto dir = freshTempDir("simulate-seed");
  const std::string said = "is the target's own seed (target.seed)";
  for (const char* seed : {"7", "8"}) {
    CAPTURE(seed);
    CommandResult result = runReflector("simulate " + problem + " --rays 20000 --seed " + seed + " --out " + quoted(dir / "s.cgamma"));
    INFO(result.output);
    CHECK(result.exitCode == 0);
    CHECK((result.output.find(std::string("--seed ") + seed + " " + said) != std::string::npos) == (std::string(seed) == "7"));
  }
  // The fast method draws no rays: nothing to say.
  CommandResult fast = runReflector("simulate " + problem + " --method fast --seed 7 --out " + quoted(dir / "f.cgamma"));
  CHECK(fast.exitCode == 0);
  CHECK(fast.output.find(said) == std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate says what its IES and EULUMDAT outputs could not hold of the problem's name") {
  // The name is the files' luminaire name: LM-63 text is ASCII, EULUMDAT's Latin-1 of 78
  // characters a field (convert said so; simulate and design wrote them without a word).
  auto dir = freshTempDir("simulate-name");
  nlohmann::json problem = nlohmann::json::parse(slurp(sourceDir() / "assets/problems/example.json"));
  problem["name"] = "Straßenleuchte — " + std::string(70, 'x');
  std::ofstream(dir / "p.json") << problem.dump();
  CommandResult ies = runReflector("simulate " + quoted(dir / "p.json") + " --method fast --out " + quoted(dir / "n.ies"));
  INFO(ies.output);
  CHECK(ies.exitCode == 0);
  CHECK(ies.output.find((dir / "n.ies").string() + ": [LUMINAIRE] written in ASCII, as LM-63 files are: 'Strassenleuchte - xxx") !=
        std::string::npos);
  CommandResult ldt = runReflector("simulate " + quoted(dir / "p.json") + " --method fast --json --out " + quoted(dir / "n.ldt"));
  INFO(ldt.output);
  CHECK(ldt.exitCode == 0);
  CHECK(ldt.output.find((dir / "n.ldt").string() + ": EULUMDAT holds 78 characters in a text field: the luminaire name") !=
        std::string::npos);
  CHECK(ldt.output.find((dir / "n.ldt").string() + ": EULUMDAT text is Latin-1: the luminaire name written with '?' for 1 character") !=
        std::string::npos);
  // A plain name: nothing to say.
  CommandResult plain = runReflector("simulate " + example() + " --method fast --out " + quoted(dir / "e.ldt"));
  CHECK(plain.exitCode == 0);
  CHECK(plain.output.find("EULUMDAT text") == std::string::npos);
  CHECK(plain.output.find("written in ASCII") == std::string::npos);
  std::filesystem::remove_all(dir);
}

namespace {
std::string coarseA() { return quoted(sourceDir() / "assets/problems/coarse/paper-A.json"); }
// The JSON object of a --json run whose stderr (warnings) came with it.
nlohmann::json objectOf(const CommandResult& result) {
  const std::size_t open = result.output.find('{'), close = result.output.rfind('}');
  REQUIRE(open != std::string::npos);
  return nlohmann::json::parse(result.output.substr(open, close - open + 1));
}
}  // namespace

TEST_CASE("simulate --form-error-mm simulates copies as made: seeded, worse than the reflector, more so with sigma") {
  auto dir = freshTempDir("simulate-form");
  auto run = [&](const std::string& sigma, const std::string& more) {
    CommandResult result = runReflector("simulate " + coarseA() + " --shape target --method fast --form-error-mm " + sigma + more +
                                        " --json --out " + quoted(dir / "t.cgamma"));
    INFO(result.output);
    REQUIRE(result.exitCode == 0);
    return objectOf(result)["form_error"];
  };
  const nlohmann::json small = run("0.2", ""), large = run("2", ""), again = run("0.2", "");
  CHECK(small["copies"] == 8);
  REQUIRE(small["error2"].size() == 8);
  CHECK(small["lattice"]["nx"] == 4);  // the start lattice 2 x 4 doubled (the target's own 4 x 8)
  CHECK(small["lattice"]["ny"] == 8);
  CHECK(small["error2"] == again["error2"]);  // seeded
  // The target shape against its own fast far field: 0; every copy is off it, the rougher the more.
  CHECK(small["nominal"].get<double>() == doctest::Approx(0.0).epsilon(1e-9));
  CHECK(small["min"].get<double>() > 0.0);
  CHECK(small["mean"].get<double>() >= small["min"].get<double>());
  CHECK(small["mean"].get<double>() <= small["max"].get<double>());
  CHECK(large["mean"].get<double>() > 2 * small["mean"].get<double>());
  CHECK(small["bars"].is_null());  // the fast method: no Monte Carlo bar
  const nlohmann::json three = run("0.2", " --copies 3 --form-lattice 2x4");
  CHECK(three["error2"].size() == 3);
  CHECK(three["lattice"]["nx"] == 2);
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate --form-error-mm traces the copies under the reflector's seed: a micrometre of form error is no noise") {
  // Common random numbers: each copy traced with the reflector's own paths, so that a form error
  // too small to move a path changes Error_2 far less than its bar (under seeds of their own the
  // copies would differ by the noise, about the bar).
  auto dir = freshTempDir("simulate-form-trace");
  CommandResult result = runReflector("simulate " + coarseA() + " --method trace --rays 40000 --seed 5 --threads 2 "
                                      "--form-error-mm 0.00001 --copies 2 --json --out " + quoted(dir / "t.cgamma"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  const nlohmann::json object = objectOf(result);
  const double nominal = object["error2"]["value"].get<double>(), bar = object["error2"]["bar"].get<double>();
  REQUIRE(bar > 0);
  for (const auto& e : object["form_error"]["error2"]) CHECK(std::abs(e.get<double>() - nominal) < 0.05 * bar);
  CHECK(object["form_error"]["bars"].size() == 2);
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulate --form-error-mm refuses a mesh, a finer form lattice and its companions alone, before writing") {
  auto dir = freshTempDir("simulate-form-bad");
  const std::string out = " --out " + quoted(dir / "t.cgamma");
  REQUIRE(runReflector("mesh " + coarseA() + " --out " + quoted(dir / "r.obj")).exitCode == 0);
  const std::pair<std::string, std::string> cases[] = {
      {" --reflector " + quoted(dir / "r.obj") + " --form-error-mm 0.5", "is a mesh: give its heights .csv"},
      {" --form-error-mm 0.5 --form-lattice 8x8", "is finer than the reflector's 2 x 4 lattice"},
      {" --copies 3", "'--copies': applies with --form-error-mm"},
      {" --form-lattice 2x4", "'--form-lattice': applies with --form-error-mm"},
      {" --form-error-mm 0", "must be above 0 mm"},
  };
  // (An L-shape's 1 x 1 lattice has its one point outside the border: an internal error, exit 1,
  // after the reflector was simulated.)
  CommandResult outside = runReflector("simulate " + quoted(sourceDir() / "assets/problems/l-shape.json") +
                                       " --method fast --form-error-mm 0.5 --form-lattice 1x1" + out);
  INFO(outside.output);
  CHECK(outside.exitCode == 2);
  CHECK(outside.output.find("'--form-lattice': 1x1 has no point inside the border") != std::string::npos);
  CHECK(outside.output.find("Error_2") == std::string::npos);  // refused before any work
  CHECK_FALSE(std::filesystem::exists(dir / "t.cgamma"));
  for (const auto& item : cases) {
    const std::string &arguments = item.first, &message = item.second;  // (not a structured binding: INFO captures it)
    CommandResult result = runReflector("simulate " + coarseA() + " --method fast" + arguments + out);
    INFO(arguments << ": " << result.output);
    CHECK(result.exitCode == 2);
    CHECK(result.output.find(message) != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(dir / "t.cgamma"));
  }
  std::filesystem::remove_all(dir);
}
