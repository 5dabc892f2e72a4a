#include <doctest/doctest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/file_io.h"
#include "geometry/heights_csv.h"
#include "geometry/mesh_checks.h"
#include "geometry/mesh_io.h"
#include "problem/problem.h"
#include "test_support.h"

using namespace reflector;
using namespace reflector::test;

TEST_CASE("reflector mesh writes watertight-bordered meshes for every border kind, 2x4 to 128x128") {
  auto dir = freshTempDir("mesh-command");
  for (const char* name : {"example.json", "circle.json", "ellipse.json", "l-shape.json"}) {
    auto problemPath = sourceDir() / "assets/problems" / name;
    Problem problem = loadProblem(problemPath);
    for (auto [nx, ny] : {std::pair{2, 4}, {17, 9}, {128, 128}}) {
      for (const char* shape : {"start", "target"}) {
        auto out = dir / (std::string(name) + "-" + shape + "-" + std::to_string(nx) + ".obj");
        auto result = runReflector("mesh " + quoted(problemPath) + " --shape " + shape + " --nx " + std::to_string(nx) +
                                   " --ny " + std::to_string(ny) + " --out " + quoted(out));
        INFO(result.output);
        REQUIRE(result.exitCode == 0);
        TriangleMesh mesh = readMesh(out);
        Lattice lattice = problem.lattice(nx, ny);
        // OBJ stores floats: the boundary lies on the border to float rounding.
        checkReflectorMesh(mesh, *problem.border, lattice.snapTolerance() + 1e-4, std::string(name) + " " + shape);
        CHECK(-mesh.signedProjectedArea() == doctest::Approx(problem.border->area()).epsilon(1e-3));
        Bounds3 bounds = mesh.bounds();
        CHECK(bounds.min.z >= 0.0);
        CHECK(bounds.max.z <= problem.caseHeightMm + 1e-4);
      }
    }
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("mesh says why a rotational start moved: the profile's fit, not an asymmetry of the sphere") {
  // circle.json's start is a sphere about the lamp's axis, clamped at 0 inside the border: exactly
  // rotational, yet the knots' least-squares profile moves it at the kink.
  auto dir = freshTempDir("mesh-symmetrized");
  auto result = runReflector("mesh " + quoted(sourceDir() / "assets/problems/circle.json") + " --nx 16 --ny 16 --out " +
                             quoted(dir / "c.csv"));
  INFO(result.output);
  CHECK(result.exitCode == 0);
  CHECK(result.output.find("warning: the start shape, taken as the rotational profile of 9 knots") != std::string::npos);
  CHECK(result.output.find("not rotational-symmetric") == std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("mesh warns of an asymmetric start, not of a float mesh's rounding") {
  // coarse paper-A is bilateral (y -> -y): its 2 x 4 start's rows 0 and 3 are mirror images.
  auto dir = freshTempDir("mesh-rounding");
  nlohmann::json problem = nlohmann::json::parse(slurp(sourceDir() / "assets/problems/coarse/paper-A.json"));
  problem["start"] = {{"shape", "heights"}, {"file", "start.csv"}};
  std::ofstream(dir / "p.json") << problem.dump();
  for (const auto& rowAndWarned : {std::pair{"30.000005", false}, std::pair{"30.01", true}}) {
    const std::string row3 = rowAndWarned.first;
    const bool warned = rowAndWarned.second;
    INFO(row3);
    std::ofstream(dir / "start.csv") << "# reflector heights nx=2 ny=4 xmin=-100 xmax=100 ymin=-50 ymax=50\n"
                                     << "30.000001,30.000001\n30,30\n30,30\n" << row3 << "," << row3 << "\n";
    auto result = runReflector("mesh " + quoted(dir / "p.json") + " --out " + quoted(dir / "s.obj"));
    INFO(result.output);
    CHECK(result.exitCode == 0);
    CHECK((result.output.find("warning: the start shape is not bilateral-symmetric; symmetrized") != std::string::npos) == warned);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("reflector mesh writes PLY, STL and heights CSV; info reads meshes") {
  auto dir = freshTempDir("mesh-formats");
  auto problemPath = sourceDir() / "assets/problems/example.json";
  for (const char* extension : {".ply", ".stl", ".csv"}) {
    auto out = dir / (std::string("start") + extension);
    auto result = runReflector("mesh " + quoted(problemPath) + " --out " + quoted(out));
    INFO(result.output);
    CHECK(result.exitCode == 0);
    CHECK(std::filesystem::exists(out));
  }
  HeightsGrid grid = readHeightsCsv(dir / "start.csv");
  CHECK(grid.nx == 2);
  CHECK(grid.ny == 4);
  CHECK(grid.heights == std::vector<double>(8, 30.0));
  auto info = runReflector("info " + quoted(dir / "start.ply") + " --case-height 60");
  INFO(info.output);
  CHECK(info.exitCode == 0);
  CHECK(info.output.find("vertices:        24 (8 free") != std::string::npos);
  CHECK(info.output.find("1 loop(s), 16 edges, 600 mm") != std::string::npos);
  CHECK(info.output.find("0 above the case height 60 mm") != std::string::npos);
  // The target on the lattice simulate traces it from (max_nx × max_ny), unless --nx/--ny say otherwise.
  auto target = runReflector("mesh " + quoted(problemPath) + " --shape target --out " + quoted(dir / "target.csv"));
  INFO(target.output);
  CHECK(target.exitCode == 0);
  const HeightsGrid targetGrid = readHeightsCsv(dir / "target.csv");
  CHECK(targetGrid.nx == 32);
  CHECK(targetGrid.ny == 64);
  CHECK(runReflector("mesh " + quoted(problemPath) + " --shape target --nx 4 --ny 8 --out " + quoted(dir / "t48.csv")).exitCode == 0);
  CHECK(readHeightsCsv(dir / "t48.csv").nx == 4);
  CHECK(readHeightsCsv(dir / "t48.csv").ny == 8);
  auto json = runReflector("info " + quoted(dir / "start.stl") + " --json");
  CHECK(json.exitCode == 0);
  CHECK(json.output.find("\"faces\": 30") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("bad problems and options exit 2 with a message naming the key") {
  auto dir = freshTempDir("mesh-bad");
  auto write = [&](const std::string& name, const std::string& text) {
    writeFileAtomic(dir / name, text);
    return dir / name;
  };
  const std::string valid =
      R"({"case_height_mm": 60, "border": {"type": "rectangle", "width_mm": 200, "depth_mm": 100}, "lamp": {"position_mm": [0, 0, 10]}, "target": {"file": "t.ies"})";
  struct Case {
    std::string text, expected;
  };
  std::vector<Case> cases = {
      {R"({"case_height_mm": 60, "lamp": {"position_mm": [0, 0, 10]}})", "key 'border'"},
      {R"({"case_height_mm": 60, "border": {"type": "polygon", "points_mm": [[0, 0], [10, 10], [10, 0], [0, 5]]}, "lamp": {"position_mm": [5, 3, 10]}})",
       "key 'border.points_mm': the polygon is self-intersecting"},
      {R"({"case_height_mm": 60, "border": {"type": "circle", "radius_mm": -3}})", "key 'border.radius_mm'"},
      {valid + ", \"unexpected\": 1}", "key 'unexpected': unknown key"},
      {valid + "}", "key 'target.file': no such file"},
      {"{\"case_height_mm\": 60,\n  \"border\": {\"type\": \"rectangle\" \"width_mm\": 1}}", "bad.json:2: invalid JSON"},
  };
  for (std::size_t n = 0; n < cases.size(); ++n) {
    auto path = write(n + 1 == cases.size() ? "bad.json" : "p" + std::to_string(n) + ".json", cases[n].text);
    auto result = runReflector("mesh " + quoted(path) + " --out " + quoted(dir / "r.obj"));
    INFO(cases[n].text);
    INFO(result.output);
    CHECK(result.exitCode == 2);
    CHECK(result.output.find(cases[n].expected) != std::string::npos);
  }
  CHECK_FALSE(std::filesystem::exists(dir / "r.obj"));
  auto problemPath = sourceDir() / "assets/problems/example.json";
  auto badOut = runReflector("mesh " + quoted(problemPath) + " --out " + quoted(dir / "r.off"));
  CHECK(badOut.exitCode == 2);
  CHECK(badOut.output.find("--out") != std::string::npos);
  CHECK(runReflector("mesh " + quoted(problemPath) + " --nx 0 --out " + quoted(dir / "r.obj")).exitCode == 2);
  CHECK(runReflector("mesh " + quoted(problemPath) + " --shape middle --out " + quoted(dir / "r.obj")).exitCode == 2);
  CHECK(runReflector("mesh " + quoted(dir / "missing.json") + " --out " + quoted(dir / "r.obj")).exitCode == 2);
  auto help = runReflector("mesh --help");
  CHECK(help.exitCode == 0);
  CHECK(help.output.find("Example") != std::string::npos);
  // An output that is the problem's own start file is refused and the file kept (it was
  // overwritten by its own mesh, exit 0); another name is written.
  nlohmann::json heightsStart = nlohmann::json::parse(slurp(problemPath));
  heightsStart["start"] = {{"shape", "heights"}, {"file", "h.csv"}};
  writeFileAtomic(dir / "h.json", heightsStart.dump());
  REQUIRE(runReflector("mesh " + quoted(problemPath) + " --out " + quoted(dir / "h.csv")).exitCode == 0);
  const std::string heights = slurp(dir / "h.csv");
  auto overwrite = runReflector("mesh " + quoted(dir / "h.json") + " --nx 4 --ny 8 --out " + quoted(dir / "h.csv"));
  INFO(overwrite.output);
  CHECK(overwrite.exitCode == 2);
  CHECK(overwrite.output.find("key '--out': '" + (dir / "h.csv").string() + "' is the problem's start.file: it would be overwritten") !=
        std::string::npos);
  CHECK(slurp(dir / "h.csv") == heights);
  CHECK(runReflector("mesh " + quoted(dir / "h.json") + " --out " + quoted(dir / "h.obj")).exitCode == 0);
  std::filesystem::remove_all(dir);
}

TEST_CASE("mesh and simulate give the start under max_slope_deg as design does, no face steeper") {
  auto dir = freshTempDir("mesh-slope");
  // The example's plane at 30 mm falls to the border at 0 over one cell: 67° faces.
  nlohmann::json problem = nlohmann::json::parse(slurp(sourceDir() / "assets/problems/example.json"));
  problem["max_slope_deg"] = 20;
  std::ofstream(dir / "p.json") << problem.dump();
  CommandResult meshed = runReflector("mesh " + quoted(dir / "p.json") + " --out " + quoted(dir / "s.obj"));
  INFO(meshed.output);
  REQUIRE(meshed.exitCode == 0);
  CHECK(meshed.output.find("so that no face is steeper than max_slope_deg 20") != std::string::npos);
  const auto summary = nlohmann::json::parse(runReflector("info " + quoted(dir / "s.obj") + " --json").output);
  CHECK(summary["slope_deg"]["max"].get<double>() <= 20.001);
  CHECK(summary["slope_deg"]["max"].get<double>() >= 19.9);
  CommandResult simulated =
      runReflector("simulate " + quoted(dir / "p.json") + " --method fast --out " + quoted(dir / "s.ies"));
  INFO(simulated.output);
  CHECK(simulated.exitCode == 0);
  CHECK(simulated.output.find("no face steeper than max_slope_deg 20") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("mesh and simulate say when the target shape is steeper than max_slope_deg, which binds the designs only") {
  // A paraboloid of f = 20 mm on a 50 mm circle, clamped into a 40 mm case: faces up to 49.7°.
  auto dir = freshTempDir("mesh-target-slope");
  nlohmann::json problem = nlohmann::json::parse(R"({"name": "round", "border": {"type": "circle", "radius_mm": 50, "segments": 64},
    "case_height_mm": 40, "grid": {"nx": 8, "ny": 8}, "symmetry": "rotational", "lamp": {"position_mm": [0, 0, 8]},
    "material": {"type": "mirror", "reflectance": 0.9}, "start": {"shape": "plane", "height_mm": 20},
    "target": {"shape": {"shape": "paraboloid", "focus_mm": [0, 0, 8], "focal_length_mm": 20}}, "simulation": {"method": "fast"}})");
  const std::string said = "the target shape has faces up to 49.7 deg, steeper than max_slope_deg 40";
  for (const int limit : {40, 60}) {
    CAPTURE(limit);
    problem["max_slope_deg"] = limit;
    std::ofstream(dir / "p.json") << problem.dump();
    for (const char* out : {"t.obj", "t.csv"}) {
      CommandResult meshed = runReflector("mesh " + quoted(dir / "p.json") + " --shape target --out " + quoted(dir / out));
      INFO(meshed.output);
      REQUIRE(meshed.exitCode == 0);
      CHECK((meshed.output.find(said) != std::string::npos) == (limit == 40));
    }
    // Built as given: the written target is as steep as the warning says.
    const auto summary = nlohmann::json::parse(runReflector("info " + quoted(dir / "t.obj") + " --json").output);
    CHECK(summary["slope_deg"]["max"].get<double>() == doctest::Approx(49.7).epsilon(0.002));
    // simulate says it once, simulating the target itself or a design against it.
    for (const char* shape : {"target", "start"}) {
      CAPTURE(shape);
      CommandResult simulated =
          runReflector("simulate " + quoted(dir / "p.json") + " --shape " + shape + " --out " + quoted(dir / "t.cgamma"));
      INFO(simulated.output);
      CHECK(simulated.exitCode == 0);
      const std::size_t at = simulated.output.find(said);
      CHECK((at != std::string::npos) == (limit == 40));
      if (at != std::string::npos) CHECK(simulated.output.find(said, at + 1) == std::string::npos);
    }
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("mesh names an --out that is only an extension or ends in a separator for what it is") {
  auto dir = freshTempDir("mesh-out-names");
  const std::string problem = quoted(sourceDir() / "assets" / "problems" / "coarse" / "paper-A.json");
  // ".obj" is a name with its extension ("must end in .obj, got '.obj'" said otherwise).
  CommandResult dotted = runReflector("mesh " + problem + " --out " + quoted(dir / ".obj"));
  INFO(dotted.output);
  CHECK(dotted.exitCode == 0);
  CHECK(std::filesystem::is_regular_file(dir / ".obj"));
  const std::string slashed = (dir / "ro.obj").string() + "/";
  CommandResult separator = runReflector("mesh " + problem + " --out '" + slashed + "'");
  INFO(separator.output);
  CHECK(separator.exitCode == 2);
  CHECK(separator.output.find("key '--out': '") != std::string::npos);  // (a long path shortened)
  CHECK(separator.output.find("' ends in a separator: name a file (.obj, .ply, .stl or .csv)") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "ro.obj"));
  std::filesystem::remove_all(dir);
}
