#include "problem/problem.h"

#include <doctest/doctest.h>

#include <fstream>
#include <sys/stat.h>

#include "core/error.h"
#include "core/file_io.h"
#include "test_support.h"

using namespace reflector;

namespace {

// A minimal valid problem; tests replace or add one piece at a time.
const std::string kBorder = R"("border": {"type": "rectangle", "width_mm": 200, "depth_mm": 100})";
const std::string kLamp = R"("lamp": {"position_mm": [0, 0, 10]})";
const std::string kTarget = R"("target": {"shape": {"shape": "plane", "height_mm": 20}})";

std::string problemText(const std::string& extra, bool border = true, bool lamp = true, bool target = true) {
  std::string text = "{\"case_height_mm\": 60";
  if (border) text += ", " + kBorder;
  if (lamp) text += ", " + kLamp;
  if (target) text += ", " + kTarget;
  if (!extra.empty()) text += ", " + extra;
  return text + "}";
}

Problem parse(const std::string& text, const std::filesystem::path& directory = ".") {
  return parseProblem(text, "p.json", directory);
}

// The InputError message for a bad problem, or "" when it parses.
std::string refusal(const std::string& text, const std::filesystem::path& directory = ".") {
  try {
    parse(text, directory);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("the shipped example problems parse, with their keys") {
  Problem example = loadProblem(test::sourceDir() / "assets/problems/example.json");
  CHECK(example.name == "example");
  CHECK(example.border->area() == doctest::Approx(20000.0));
  CHECK(example.caseHeightMm == 60.0);
  CHECK(example.grid.nx == 2);
  CHECK(example.grid.maxNy == 64);
  CHECK(example.symmetry == SymmetryKind::Bilateral);
  CHECK(example.lamp.positionMm == Vec3(0, 0, 10));
  CHECK(example.lamp.isotropic);
  CHECK(example.material.kind == MaterialKind::Phong);
  CHECK(example.material.exponent == 500.0);
  CHECK(example.start.kind == ShapeKind::Plane);
  CHECK(example.start.heightMm == 30.0);
  CHECK_FALSE(example.target.fromFile);
  CHECK(example.target.shape.kind == ShapeKind::Paraboloid);
  CHECK(example.target.rays == 4000000);
  CHECK(example.target.seed == 7);
  CHECK(example.targetGrid.cCount == 34);
  CHECK(example.simulation.rays == 200000);
  CHECK(example.simulation.batches == 10);
  for (const char* name : {"circle.json", "l-shape.json", "ellipse.json"}) {
    CAPTURE(name);
    CHECK_NOTHROW(loadProblem(test::sourceDir() / "assets/problems" / name));
  }
}

TEST_CASE("defaults") {
  Problem problem = parse(problemText(""));
  CHECK(problem.name == "p");
  CHECK(problem.grid.nx == 2);
  CHECK(problem.grid.ny == 4);
  CHECK(problem.grid.maxNx == 32);
  CHECK(problem.grid.maxNy == 64);
  CHECK(problem.symmetry == SymmetryKind::None);
  CHECK(problem.lamp.fluxLm == 1000.0);
  CHECK(problem.lamp.radiusMm == 0.0);
  CHECK(problem.material.kind == MaterialKind::Mirror);
  CHECK(problem.material.reflectance == 0.95);
  CHECK(problem.start.kind == ShapeKind::Plane);
  CHECK(problem.start.heightMm == 30.0);
  CHECK(problem.target.rays == 1000000);
  CHECK(problem.targetGrid.cCount == 34);
  CHECK(problem.targetGrid.gammaCount == 25);
  CHECK(problem.targetGrid.gammaMaxDeg == 90.0);
  CHECK(problem.simulation.method == SimulationMethod::Trace);
  CHECK(problem.simulation.rays == 200000);
  CHECK(problem.simulation.maxBounces == 50);
  CHECK(problem.simulation.fastBounces == 0);
  CHECK_FALSE(problem.simulation.fastRotationalAverage);
  CHECK_FALSE(problem.simulation.fastPoleDisc);
  CHECK(problem.simulation.seed == 1);
  CHECK(problem.optimizer.is_object());
  CHECK(problem.lattice().freeCount() == 8);
  CHECK(problem.maxSlopeDeg == 0.0);  // no slope limit
  CHECK(parse(problemText("\"max_slope_deg\": 60")).maxSlopeDeg == 60.0);
  // The finest lattice: 16 times the start, fewer doublings where 1024 would be passed; one
  // maximum given sets the other.
  const Problem wide = parse(problemText("\"grid\": {\"nx\": 100, \"ny\": 8}"));
  CHECK(wide.grid.maxNx == 800);
  CHECK(wide.grid.maxNy == 64);
  const Problem oneGiven = parse(problemText("\"grid\": {\"nx\": 2, \"ny\": 4, \"max_nx\": 8}"));
  CHECK(oneGiven.grid.maxNy == 16);
  CHECK(parse(problemText("\"grid\": {\"nx\": 2, \"ny\": 4, \"max_ny\": 4}")).grid.maxNx == 2);
  CHECK(parse(problemText("\"grid\": {\"nx\": 1024, \"ny\": 3}")).grid.maxNy == 3);
  // The cells split along one diagonal unless grid.tessellation mirrors them about the symmetry's axes.
  CHECK_FALSE(problem.grid.mirroredCells);
  CHECK(problem.cellSplit() == CellSplit::Paper);
  CHECK(problem.lattice().cellSplit() == CellSplit::Paper);
  const Problem bilateral = parse(problemText("\"symmetry\": \"bilateral\", \"grid\": {\"tessellation\": \"mirrored\"}"));
  CHECK(bilateral.lattice(8, 16).cellSplit() == CellSplit::MirroredY);
  CHECK(parse(problemText("\"symmetry\": \"biaxial\", \"grid\": {\"tessellation\": \"mirrored\"}")).lattice().cellSplit() ==
        CellSplit::MirroredXY);
  CHECK(parse(problemText("\"symmetry\": \"bilateral\", \"grid\": {\"tessellation\": \"paper\"}")).cellSplit() == CellSplit::Paper);
  CHECK(parse(problemText("\"symmetry\": \"bilateral\"")).cellSplit() == CellSplit::Paper);
  CHECK(parse(problemText("\"symmetry\": \"biaxial\"")).cellSplit() == CellSplit::Paper);
}

TEST_CASE("every bad key is refused with an InputError naming it") {
  struct Case {
    std::string text, key, what;
  };
  std::vector<Case> cases = {
      {"{", "p.json:1", "invalid JSON"},
      {"{\n\"case_height_mm\": 1e999}", "p.json:2", "the number 1e999 is out of range"},
      {"[1, 2]", "p.json", "JSON object"},
      {problemText("", false), "key 'border'", "missing"},
      {problemText("", true, false), "key 'lamp'", "missing"},
      {problemText("", true, true, false), "key 'target'", "missing"},
      {"{" + kBorder + ", " + kLamp + ", " + kTarget + "}", "key 'case_height_mm'", "missing"},
      {problemText("\"colour\": 3"), "key 'colour'", "unknown key"},
      // JSON would keep the last of two equal keys silently.
      {problemText("\"case_height_mm\": 70"), "key 'case_height_mm'", "appears twice in one object"},
      {problemText("\"optimizer\": {\"rays\": {\"start\": 2000, \"start\": 4000}}"), "key 'optimizer.rays.start'", "appears twice"},
      {problemText("\"case_height_mm\": -1").replace(1, 20, "\"name\": \"x\""), "key 'case_height_mm'", "must be in [0.001, 10000] mm, got -1"},
      {problemText("\"name\": 5"), "key 'name'", "must be a string"},
      // Nested 100 000 deep it crashed (the stack, in the digest's walk after the parse).
      {problemText("\"name\": " + std::string(100000, '[') + std::string(100000, ']')), "p.json", "nested deeper than 64 levels"},
      {problemText("\"max_slope_deg\": 90"), "key 'max_slope_deg'", "must be in [1, 89]"},
      {problemText("\"grid\": {\"tessellation\": \"mirrored\"}"), "key 'grid.tessellation'", "needs symmetry \"bilateral\" or \"biaxial\", not \"none\""},
      {problemText("\"symmetry\": \"rotational\", \"grid\": {\"tessellation\": \"mirrored\"}"), "key 'grid.tessellation'", "not \"rotational\""},
      {problemText("\"grid\": {\"tessellation\": \"diamond\"}"), "key 'grid.tessellation'", "paper"},
      {"{" + kBorder + ", " + kLamp + ", " + kTarget + ", \"case_height_mm\": 1e300}", "key 'case_height_mm'",
       "must be in [0.001, 10000] mm, got 1e+300"},
      {"{\"case_height_mm\": 60, \"border\": {\"type\": \"rectangle\", \"width_mm\": 1e-300, \"depth_mm\": 100}, " + kLamp +
           ", " + kTarget + "}",
       "key 'border.width_mm'", "must be in [0.001, 10000] mm"},
      {"{\"case_height_mm\": 60, \"border\": {\"type\": \"polygon\", \"points_mm\": [[0, 0], [1e300, 0], [0, 10]]}, " + kLamp +
           ", " + kTarget + "}",
       "key 'border.points_mm'", "point 1 must lie within 10000 mm"},
      {problemText("\"lamp\": {\"position_mm\": [0, 0, 1e9]}", true, false), "key 'lamp.position_mm'", "within 10000 mm"},
      {problemText("\"max_slope_deg\": \"steep\""), "key 'max_slope_deg'", "must be a number"},
      {problemText("\"symmetry\": \"radial\""), "key 'symmetry'", "one of none, bilateral"},
      {problemText("\"grid\": {\"nx\": 0}"), "key 'grid.nx'", "must be in [1, 1024]"},
      {problemText("\"grid\": {\"nx\": 2.5}"), "key 'grid.nx'", "whole number"},
      {problemText("\"grid\": {\"ny\": 8, \"max_ny\": 4}"), "key 'grid.max_ny'", ">= ny"},
      // The finest lattice must be one the doubling reaches (3 x 7 from 2 x 4 was accepted and never reached).
      {problemText("\"grid\": {\"nx\": 2, \"ny\": 4, \"max_nx\": 3, \"max_ny\": 8}"), "key 'grid.max_nx'",
       "must be nx = 2 doubled a whole number of times"},
      {problemText("\"grid\": {\"nx\": 2, \"ny\": 4, \"max_nx\": 8, \"max_ny\": 64}"), "key 'grid.max_ny'",
       "max_nx / nx = 4 and max_ny / ny = 16 must be equal"},
      {problemText("\"grid\": {\"nx\": 4, \"ny\": 600, \"max_nx\": 8}"), "key 'grid.max_nx'", "takes ny = 600 past 1024"},
      {problemText("\"target_grid\": {\"c_count\": 3600, \"gamma_count\": 1801}"), "key 'target_grid.gamma_count'",
       "at most 65160"},
      {problemText("\"lamp\": {\"position_mm\": [0, 0, 10], \"flux_lm\": 1e300}", true, false), "key 'lamp.flux_lm'", "at most 1e+09 lm"},
      {problemText("\"material\": {\"type\": \"phong\", \"exponent\": 1e19}"), "key 'material.exponent'", "at most 1e+06"},
      {problemText("\"grid\": {\"nz\": 8}"), "key 'grid.nz'", "unknown key"},
      {problemText("\"grid\": 3"), "key 'grid'", "must be an object"},
      {problemText("\"material\": {\"type\": \"glass\"}"), "key 'material.type'", "one of mirror, phong"},
      {problemText("\"material\": {\"type\": \"mirror\", \"reflectance\": 1.5}"), "key 'material.reflectance'", "[0, 1]"},
      {problemText("\"material\": {\"type\": \"mirror\", \"exponent\": 5}"), "key 'material.exponent'", "unknown key"},
      {problemText("\"material\": {\"type\": \"phong\", \"diffuse\": 0.5, \"specular\": 0.6}"), "key 'material.specular'", "diffuse + specular"},
      {problemText("\"material\": {\"type\": \"phong\", \"exponent\": 0}"), "key 'material.exponent'", "> 0"},
      {problemText("\"material\": {\"reflectance\": 0.9}"), "key 'material.type'", "missing"},
      {problemText("\"start\": {\"shape\": \"cone\"}"), "key 'start.shape'", "one of plane"},
      {problemText("\"start\": {\"shape\": \"plane\"}"), "key 'start.height_mm'", "missing"},
      {problemText("\"start\": {\"shape\": \"paraboloid\", \"focus_mm\": [0, 0], \"focal_length_mm\": 10}"), "key 'start.focus_mm'", "3 numbers"},
      {problemText("\"start\": {\"shape\": \"paraboloid\", \"focus_mm\": [0, 0, 1]}"), "key 'start.focal_length_mm'", "missing"},
      {problemText("\"start\": {\"shape\": \"sphere\", \"centre_mm\": [0, 0, 1], \"radius_mm\": -2}"), "key 'start.radius_mm'", "must be in [0.001, 10000] mm, got -2"},
      {problemText("\"start\": {\"shape\": \"ellipsoid\", \"centre_mm\": [0, 0, 1], \"semi_axes_mm\": [1, 0, 1]}"), "key 'start.semi_axes_mm'", "each semi-axis must be in [0.001, 10000] mm, got 0"},
      // (A length, in every length's range: 0.0001 mm was taken.)
      {problemText("\"start\": {\"shape\": \"ellipsoid\", \"centre_mm\": [0, 0, 1], \"semi_axes_mm\": [0.0001, 100, 50]}"), "key 'start.semi_axes_mm'", "must be in [0.001, 10000] mm, got 0.0001"},
      {problemText("\"start\": {\"shape\": \"trough\", \"axis\": \"z\", \"radius_mm\": 5, \"axis_height_mm\": 0}"), "key 'start.axis'", "one of x, y"},
      {problemText("\"start\": {\"shape\": \"heights\", \"file\": \"nope.csv\"}"), "key 'start.file'", "no such file"},
      {problemText("\"start\": {\"shape\": \"mesh\", \"file\": \"r.txt\"}"), "key 'start.file'", ".obj"},
      {problemText("\"start\": {\"shape\": \"plane\", \"height_mm\": 10, \"radius_mm\": 3}"), "key 'start.radius_mm'", "unknown key"},
      {problemText("\"lamp\": {\"position_mm\": [0, 0, 100]}", true, false), "key 'lamp.position_mm'", "inside the case box"},
      {problemText("\"lamp\": {\"position_mm\": [500, 0, 10]}", true, false), "key 'lamp.position_mm'", "inside the case box"},
      // (A centre inside the box: the radius is named; it named the position.)
      {problemText("\"lamp\": {\"position_mm\": [0, 0, 10], \"radius_mm\": 20}", true, false), "key 'lamp.radius_mm'",
       "the lamp (radius 20 mm) must lie inside the case box x -100..100, y -50..50, z 0..60 mm, its sphere included"},
      {problemText("\"lamp\": {\"position_mm\": [0, 0, 70], \"radius_mm\": 5}", true, false), "key 'lamp.position_mm'", "radius 5"},
      {problemText("\"lamp\": {\"position_mm\": [0, 0, 10], \"flux_lm\": 0}", true, false), "key 'lamp.flux_lm'", "> 0"},
      {problemText("\"lamp\": {\"position_mm\": [0, 0, 10], \"radius_mm\": -1}", true, false), "key 'lamp.radius_mm'", ">= 0"},
      {problemText("\"lamp\": {\"position_mm\": [0, 0, 10], \"distribution\": \"lamp.ies\"}", true, false), "key 'lamp.distribution'", "no such file"},
      {problemText("\"lamp\": {\"position_mm\": [0, 0, 10], \"distribution\": \"lamp.txt\"}", true, false), "key 'lamp.distribution'", ".cgamma"},
      {problemText("\"lamp\": {\"position\": [0, 0, 10]}", true, false), "key 'lamp.position_mm'", "missing"},
      {problemText("\"target\": {}", true, true, false), "key 'target'", "needs 'file'"},
      {problemText("\"target\": {\"file\": \"t.ies\", \"shape\": {}}", true, true, false), "key 'target'", "not both"},
      {problemText("\"target\": {\"file\": \"t.ies\"}", true, true, false), "key 'target.file'", "no such file"},
      {problemText("\"target\": {\"shape\": {\"shape\": \"plane\"}}", true, true, false), "key 'target.shape.height_mm'", "missing"},
      {problemText("\"target\": {\"shape\": {\"shape\": \"plane\", \"height_mm\": 3}, \"rays\": 0}", true, true, false), "key 'target.rays'", "[1,"},
      {problemText("\"target\": {\"shape\": {\"shape\": \"plane\", \"height_mm\": 3}, \"seed\": -4}", true, true, false), "key 'target.seed'", "must be in"},
      {problemText("\"target_grid\": {\"c_count\": 0}"), "key 'target_grid.c_count'", "[1, 3600]"},
      {problemText("\"target_grid\": {\"gamma_max_deg\": 200}"), "key 'target_grid.gamma_max_deg'", "(0, 180]"},
      // (1e-6 gave cells of no solid angle: a NaN far field written with exit 0; helper-72.)
      {problemText("\"target_grid\": {\"gamma_max_deg\": 1e-6}"), "key 'target_grid.gamma_max_deg'",
       "must be at least 0.24 with gamma_count 25 (gamma steps of at least 0.01 deg), got 1e-06"},
      // Each batch keeps a far field of its own: 100 000 of them on a 1 degree grid asked for tens
      // of GB and ended in "internal error: std::bad_alloc".
      {problemText("\"target_grid\": {\"c_count\": 360, \"gamma_count\": 181, \"gamma_max_deg\": 180}, "
                   "\"simulation\": {\"rays\": 200000, \"batches\": 100000}"),
       "key 'simulation.batches'", "100000 batches x 65160 target_grid cells: at most 16777216"},
      {problemText("\"simulation\": {\"method\": \"exact\"}"), "key 'simulation.method'", "trace, fast"},
      {problemText("\"simulation\": {\"rays\": 0}"), "key 'simulation.rays'", "[1,"},
      {problemText("\"simulation\": {\"max_bounces\": 0}"), "key 'simulation.max_bounces'", "[1, 10000]"},
      {problemText("\"simulation\": {\"fast_bounces\": -1}"), "key 'simulation.fast_bounces'", "[0, 1000]"},
      {problemText("\"simulation\": {\"rays\": 5, \"batches\": 10}"), "key 'simulation.batches'", "<= rays"},
      {problemText("\"simulation\": {\"fast_rotational_average\": 1}"), "key 'simulation.fast_rotational_average'", "true or false"},
      {problemText("\"simulation\": {\"fast_pole_disc\": \"yes\"}"), "key 'simulation.fast_pole_disc'", "true or false"},
      {problemText("\"simulation\": {\"fast_subtriangle_deg\": 0}"), "key 'simulation.fast_subtriangle_deg'", "must be in [0.1, 90], got 0"},
      {problemText("\"simulation\": {\"fast_subtriangle_deg\": \"1\"}"), "key 'simulation.fast_subtriangle_deg'", "must be a number"},
      {problemText("\"symmetry\": \"rotational\", \"simulation\": {\"fast_rotational_average\": true}"),
       "key 'simulation.fast_rotational_average'", "a circle border"},
      {problemText("\"simulation\": {\"bounces\": 5}"), "key 'simulation.bounces'", "unknown key"},
      {problemText("\"optimizer\": 5"), "key 'optimizer'", "must be an object"},
      {problemText("\"lamp\": {\"position_mm\": [0, 0]}", true, false), "key 'lamp.position_mm'", "3 numbers [x, y, z], got an array of 2"},
      {problemText("\"simulation\": {\"seed\": 1e20}"), "key 'simulation.seed'", "], got 1e+20"},
      {problemText("\"optimizer\": {\"step_mm\": 1e9}"), "key 'optimizer.step_mm'", "at most 10000 mm, got 1e+09"},
      {problemText("\"optimizer\": {\"epsilon_mm\": 0}"), "key 'optimizer.epsilon_mm'", "> 0"},
      // 1 or more ended the run at its start ("tolerance reached" after one evaluation).
      {problemText("\"optimizer\": {\"tolerance_relative\": 1}"), "key 'optimizer.tolerance_relative'", "must be in [0, 1) (the run ends"},
      {problemText("\"optimizer\": {\"tolerance_relative\": 2}"), "key 'optimizer.tolerance_relative'", "must be in [0, 1)"},
      // (A value below 0 was told [0, 1], which 1 is not in.)
      {problemText("\"optimizer\": {\"tolerance_relative\": -0.1}"), "key 'optimizer.tolerance_relative'", "must be in [0, 1) (the run ends when Error_used falls to this share of the initial one: 1 ends it at its start), got -0.1"},
      // Every length within a kilometre (a plane at 1e300 mm was accepted and clamped).
      {problemText("\"start\": {\"shape\": \"plane\", \"height_mm\": 1e300}"), "key 'start.height_mm'",
       "must lie within 10000 mm of 0, got 1e+300"},
      {problemText("\"start\": {\"shape\": \"trough\", \"axis\": \"x\", \"radius_mm\": 5, \"axis_height_mm\": -2e4}"),
       "key 'start.axis_height_mm'", "within 10000 mm"},
      {problemText("\"start\": {\"shape\": \"trough\", \"axis\": \"x\", \"radius_mm\": 5, \"axis_height_mm\": 0, \"offset_mm\": 1e300}"),
       "key 'start.offset_mm'", "within 10000 mm"},
      {problemText("\"lamp\": {\"position_mm\": [0, 0, 10], \"radius_mm\": 2e4}", true, false), "key 'lamp.radius_mm'", "at most 10000 mm"},
  };
  auto withBorder = [](const std::string& border) {
    return "{\"case_height_mm\": 60, \"border\": " + border + ", " + kLamp + ", " + kTarget + "}";
  };
  cases.push_back({withBorder("{\"type\": \"square\"}"), "key 'border.type'", "one of rectangle"});
  cases.push_back({withBorder("{\"type\": \"rectangle\", \"width_mm\": 200}"), "key 'border.depth_mm'", "missing"});
  cases.push_back({withBorder("{\"type\": \"rectangle\", \"width_mm\": 0, \"depth_mm\": 10}"), "key 'border.width_mm'", "must be in [0.001, 10000] mm, got 0"});
  cases.push_back({withBorder("{\"type\": \"rectangle\", \"width_mm\": \"wide\", \"depth_mm\": 10}"), "key 'border.width_mm'", "must be a number"});
  cases.push_back({withBorder("{\"type\": \"rectangle\", \"width_mm\": 200, \"depth_mm\": 100, \"radius_mm\": 4}"), "key 'border.radius_mm'", "unknown key"});
  cases.push_back({withBorder("{\"type\": \"circle\", \"radius_mm\": 100, \"segments\": 2}"), "key 'border.segments'", "[3, 4096]"});
  cases.push_back({withBorder("{\"type\": \"ellipse\", \"rx_mm\": 100}"), "key 'border.ry_mm'", "missing"});
  cases.push_back({withBorder("{\"type\": \"polygon\", \"points_mm\": [[0, 0], [100, 0]]}"), "key 'border.points_mm'", "at least 3 distinct points, got 2"});
  cases.push_back({withBorder("{\"type\": \"polygon\", \"points_mm\": [[0, 0], [100, 0], [200, 0]]}"), "key 'border.points_mm'", "zero area"});
  cases.push_back({withBorder("{\"type\": \"polygon\", \"points_mm\": [[-100, -50], [100, 50], [100, -50], [-100, 20]]}"), "key 'border.points_mm'", "self-intersecting"});
  cases.push_back({withBorder("{\"type\": \"polygon\", \"points_mm\": [[0, 0], [1], [1, 1]]}"), "key 'border.points_mm'", "point 1"});
  cases.push_back({withBorder("{\"type\": \"polygon\", \"points_mm\": 5}"), "key 'border.points_mm'", "array"});
  cases.push_back({withBorder("7"), "key 'border'", "must be an object"});
  for (const auto& c : cases) {
    CAPTURE(c.text);
    std::string message = refusal(c.text);
    CAPTURE(message);
    CHECK(message.rfind("p.json", 0) == 0);
    CHECK(message.find(c.key) != std::string::npos);
    CHECK(message.find(c.what) != std::string::npos);
  }
  // Another of the tool's files where a problem belongs is named as what it is, not as JSON
  // that broke at its first letter.
  try {
    loadProblem(test::sharedData("photometry/ies/photon-v2_1.ies"));
    FAIL("accepted an IES file as a problem");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("photon-v2_1.ies: is a photometric file, not a problem file") != std::string::npos);
  }
  const std::filesystem::path dir = test::freshTempDir("problem-kind");
  std::ofstream(dir / "r.obj") << "# a mesh\nv 0 0 0\n";
  std::ofstream(dir / "h.csv") << "# reflector heights nx=2 ny=2\n";
  std::ofstream(dir / "progress.csv") << "pass,nx,ny\n";
  std::ofstream(dir / "notes.txt") << "# not JSON\n";
  std::ofstream(dir / "checkpoint.json") << R"({"format": "reflector design checkpoint 2", "problem": "p"})";
  std::ofstream(dir / "report.json") << R"({"initial_error": {}, "final_error": {}})";
  for (const auto& [name, message] :
       {std::pair{"r.obj", "r.obj: is a mesh, not a problem file: 'reflector simulate PROBLEM.json --reflector"},
        std::pair{"h.csv", "h.csv: is a heights CSV, not a problem file: 'reflector simulate PROBLEM.json --reflector"},
        std::pair{"progress.csv", "progress.csv: is a CSV file, not a problem file"},
        std::pair{"notes.txt", "notes.txt:1: invalid JSON: syntax error"},
        std::pair{"checkpoint.json", "checkpoint.json: is a design's checkpoint, not a problem file: 'reflector design PROBLEM.json"},
        std::pair{"report.json", "report.json: is a design's report, not a problem file"}}) {
    try {
      loadProblem(dir / name);
      FAIL("accepted " << name);
    } catch (const InputError& e) {
      CHECK(std::string(e.what()).find(message) != std::string::npos);
    }
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("the rotational average is accepted on a round luminaire only") {
  const std::string round = R"({"case_height_mm": 60, "border": {"type": "circle", "radius_mm": 80}, "symmetry": "rotational",
    "target": {"shape": {"shape": "plane", "height_mm": 20}}, "simulation": {"fast_rotational_average": true}, )";
  Problem problem = parse(round + R"("lamp": {"position_mm": [0, 0, 10]}})");
  CHECK(problem.simulation.fastRotationalAverage);
  CHECK(roundAboutLamp(problem));
  const std::string offAxis = refusal(round + R"("lamp": {"position_mm": [3, 0, 10]}})");
  CHECK(offAxis.find("key 'simulation.fast_rotational_average'") != std::string::npos);
  // The message names every border it accepts: an ellipse with equal radii is one.
  CHECK(offAxis.find("a circle border (or an ellipse with equal radii)") != std::string::npos);
  std::string ellipse = round;
  ellipse.replace(ellipse.find(R"({"type": "circle", "radius_mm": 80})"), 35, R"({"type": "ellipse", "rx_mm": 80, "ry_mm": 80})");
  CHECK(parse(ellipse + R"("lamp": {"position_mm": [0, 0, 10]}})").simulation.fastRotationalAverage);
}

TEST_CASE("a problem file in UTF-16 is refused as UTF-16") {
  const std::string text = problemText("");
  std::string utf16 = "\xFF\xFE";
  for (char c : text) utf16 += std::string{c, '\0'};
  CHECK_THROWS_WITH_AS(parse(utf16), "p.json: UTF-16 text is not supported: save it as ASCII/Latin-1/UTF-8", InputError);
  // Binary bytes, or a NUL in the text: said so (it was "invalid JSON: ... unexpected end of input").
  std::string withNul = text;
  withNul[20] = '\0';
  CHECK_THROWS_WITH_AS(parse(withNul), "p.json: binary data, not a JSON problem file", InputError);
  std::string bytes;
  for (int b = 0; b < 256; ++b) bytes += static_cast<char>(b);
  CHECK_THROWS_WITH_AS(parse(bytes), "p.json: binary data, not a JSON problem file", InputError);
  CHECK_NOTHROW(parse(text));
}

TEST_CASE("relative paths start at the problem file's directory; files must exist") {
  auto dir = test::freshTempDir("problem");
  std::filesystem::create_directories(dir / "targets");
  writeFileAtomic(dir / "targets" / "a.cgamma", "dummy");
  writeFileAtomic(dir / "start.csv", "dummy");
  std::string text = problemText("\"start\": {\"shape\": \"heights\", \"file\": \"start.csv\"}", true, true, false);
  text.insert(text.size() - 1, ", \"target\": {\"file\": \"targets/a.cgamma\"}");
  writeFileAtomic(dir / "problem.json", text);
  Problem problem = loadProblem(dir / "problem.json");
  CHECK(problem.target.fromFile);
  CHECK(problem.target.file == dir / "targets" / "a.cgamma");
  CHECK(problem.start.file == dir / "start.csv");
  CHECK(problem.name == "problem");
  // The same text read from elsewhere does not find the files.
  CHECK(refusal(text, dir / "targets").find("no such file") != std::string::npos);
  // A directory where the file should be is named as one.
  std::filesystem::create_directories(dir / "dir.cgamma");
  std::string directoryTarget = problemText("\"target\": {\"file\": \"dir.cgamma\"}", true, true, false);
  const std::string message = refusal(directoryTarget, dir);
  CAPTURE(message);
  CHECK(message.find("key 'target.file': is a directory, not a file: ") != std::string::npos);
  // A named pipe there is named as no regular file (it said "no such file"), and never opened.
  REQUIRE(::mkfifo((dir / "pipe.cgamma").c_str(), 0600) == 0);
  const std::string pipeMessage = refusal(problemText("\"target\": {\"file\": \"pipe.cgamma\"}", true, true, false), dir);
  CAPTURE(pipeMessage);
  CHECK(pipeMessage.find("key 'target.file': is not a regular file (a pipe, a socket or a device): the files a problem names "
                         "are read more than once, name a regular file: ") != std::string::npos);
  // The problem's JSON as read, for the report (it was read again at the end: null from a pipe).
  CHECK(problem.input == nlohmann::json::parse(text));
  std::filesystem::remove_all(dir);
}

TEST_CASE("an optimizer block is parsed with defaults and refused with the key named; a lamp outside the border warns") {
  Problem problem = parse(problemText("\"optimizer\": {\"algorithm\": \"cmaes\", \"epsilon_mm\": 4, \"rays\": {\"start\": 1000}}"));
  CHECK(problem.optimizer.at("epsilon_mm") == 4);
  CHECK(problem.optimizerSpec.algorithm == OptimizerAlgorithm::Cmaes);
  CHECK(problem.optimizerSpec.epsilonMm == 4.0);
  CHECK(problem.optimizerSpec.raysStart == 1000);
  CHECK(problem.optimizerSpec.raysMax == 16000);
  CHECK(problem.optimizerSpec.commonRandomNumbers);
  Problem defaults = parse(problemText("\"name\": \"d\""));
  // Continuation by default (since 2026-12-23), tracing from a fast stage's design.
  CHECK(defaults.optimizerSpec.algorithm == OptimizerAlgorithm::Continuation);
  CHECK(defaults.optimizerSpec.twoStage);
  CHECK_FALSE(parse(problemText("\"optimizer\": {\"algorithm\": \"paper\"}")).optimizerSpec.twoStage);
  CHECK_FALSE(parse(problemText("\"optimizer\": {\"two_stage\": false}")).optimizerSpec.twoStage);
  CHECK(defaults.optimizerSpec.epsilonMm == 5.0);
  CHECK(parse(problemText("\"optimizer\": {\"algorithm\": \"lm\"}")).optimizerSpec.algorithm == OptimizerAlgorithm::Lm);
  for (const char* name : {"paper", "praxis", "sbplx", "bobyqa", "annealing", "cmaes", "lbfgs", "lm", "continuation"}) {
    OptimizerAlgorithm algorithm{};
    REQUIRE(parseOptimizerAlgorithm(name, algorithm));
    CHECK(std::string(optimizerAlgorithmName(algorithm)) == name);
  }
  CHECK(refusal(problemText("\"optimizer\": {\"delta_mm\": 5}")).find("key 'optimizer.delta_mm'") != std::string::npos);
  CHECK(refusal(problemText("\"optimizer\": {\"algorithm\": \"newton\"}")).find("key 'optimizer.algorithm'") != std::string::npos);
  CHECK(refusal(problemText("\"optimizer\": {\"rays\": {\"start\": 100, \"max\": 10}}")).find("key 'optimizer.rays.max'") != std::string::npos);
  CHECK(refusal(problemText("\"optimizer\": {\"common_random_numbers\": 1}")).find("common_random_numbers") != std::string::npos);
  CHECK(refusal(problemText("\"optimizer\": {\"two_stage\": \"yes\"}")).find("key 'optimizer.two_stage'") != std::string::npos);
  CHECK(defaults.optimizerSpec.traceCorrections == 0);
  CHECK(parse(problemText("\"optimizer\": {\"trace_corrections\": 3}")).optimizerSpec.traceCorrections == 3);
  CHECK(parse(problemText("\"optimizer\": {\"trace_corrections\": 3}")).optimizerSpec.twoStage);  // implied
  CHECK(refusal(problemText("\"optimizer\": {\"trace_corrections\": 2, \"two_stage\": false}")).find("key 'optimizer.trace_corrections'") != std::string::npos);
  CHECK(refusal(problemText("\"optimizer\": {\"trace_corrections\": -1}")).find("key 'optimizer.trace_corrections'") != std::string::npos);
  CHECK(refusal(problemText("\"optimizer\": {\"trace_corrections\": 1001}")).find("key 'optimizer.trace_corrections'") != std::string::npos);
  CHECK(refusal(problemText("\"optimizer\": {\"conic_start\": 1}")).find("key 'optimizer.conic_start'") != std::string::npos);
  CHECK_FALSE(defaults.optimizerSpec.conicStart.has_value());
  CHECK_FALSE(defaults.optimizerSpec.mappedStart.has_value());
  CHECK(parse(problemText("\"optimizer\": {\"mapped_start\": false}")).optimizerSpec.mappedStart == false);
  CHECK(refusal(problemText("\"optimizer\": {\"mapped_start\": \"no\"}")).find("key 'optimizer.mapped_start'") != std::string::npos);
  CHECK(defaults.optimizerSpec.hopMm == 6.0);
  CHECK(defaults.optimizerSpec.fastLeastSquares);
  CHECK_FALSE(parse(problemText("\"optimizer\": {\"fast_search\": \"cmaes\"}")).optimizerSpec.fastLeastSquares);
  CHECK(refusal(problemText("\"optimizer\": {\"fast_search\": \"newton\"}")).find("key 'optimizer.fast_search'") != std::string::npos);
  CHECK(refusal(problemText("\"optimizer\": {\"hop_mm\": -1}")).find("key 'optimizer.hop_mm'") != std::string::npos);
  // A σ under 1° is below where the halving schedule ends: refused rather than silently off.
  CHECK(refusal(problemText("\"optimizer\": {\"smoothing_deg\": 0.5}")).find("key 'optimizer.smoothing_deg'") != std::string::npos);
  CHECK(parse(problemText("\"optimizer\": {\"smoothing_deg\": 1}")).optimizerSpec.smoothingDeg == 1.0);
  CHECK(parse(problemText("\"optimizer\": {\"smoothing_deg\": 0}")).optimizerSpec.smoothingDeg == 0.0);
  CHECK(defaults.optimizerSpec.scanMm == 12.0);
  // A time budget without an evaluation budget: the clock ends the run.
  CHECK(defaults.optimizerSpec.maxEvaluations == 100000u);
  CHECK_FALSE(defaults.optimizerSpec.maxEvaluationsGiven);
  CHECK(parse(problemText("\"optimizer\": {\"max_seconds\": 20}")).optimizerSpec.maxEvaluations == kUnlimitedEvaluations);
  const OptimizerSpec both = parse(problemText("\"optimizer\": {\"max_seconds\": 20, \"max_evaluations\": 5000}")).optimizerSpec;
  CHECK(both.maxEvaluations == 5000u);
  CHECK(both.maxEvaluationsGiven);
  CHECK(parse(problemText("\"optimizer\": {\"scan_mm\": 0}")).optimizerSpec.scanMm == 0.0);
  CHECK(defaults.optimizerSpec.restartHops == 5);
  CHECK(parse(problemText("\"optimizer\": {\"restart_hops\": 0}")).optimizerSpec.restartHops == 0);
  CHECK(refusal(problemText("\"optimizer\": {\"restart_hops\": -1}")).find("key 'optimizer.restart_hops'") != std::string::npos);
  CHECK(refusal(problemText("\"optimizer\": {\"restart_hops\": 2.5}")).find("key 'optimizer.restart_hops'") != std::string::npos);
  CHECK(refusal(problemText("\"optimizer\": {\"scan_mm\": -1}")).find("key 'optimizer.scan_mm'") != std::string::npos);
  CHECK(refusal(problemText("\"optimizer\": {\"scan_mm\": \"wide\"}")).find("key 'optimizer.scan_mm'") != std::string::npos);
  CHECK(parse(problemText("\"optimizer\": {\"conic_start\": false}")).optimizerSpec.conicStart == false);
  CHECK(parse(problemText("\"optimizer\": {\"two_stage\": true, \"algorithm\": \"continuation\"}")).optimizerSpec.twoStage);
  std::string l = R"({"case_height_mm": 60, "border": {"type": "polygon", "points_mm": [[-100, -50], [100, -50], [100, 0], [0, 0], [0, 50], [-100, 50]]},
    "lamp": {"position_mm": [50, 25, 10]}, "target": {"file": "x.ldt"}})";
  CHECK(refusal(l).find("key 'target.file'") != std::string::npos);
  std::string lOk = l.substr(0, l.find("\"target\"")) + kTarget + "}";
  Problem warned = parse(lOk);
  REQUIRE(warned.warnings.size() == 1);
  CHECK(warned.warnings[0].find("lamp.position_mm") != std::string::npos);
}

TEST_CASE("a lamp or target file's reader warnings become the problem's warnings") {
  // (`info` and `convert` printed them; `simulate`, `mesh` and `design` did not.)
  const std::string tilt = test::sharedData("photometry/ies/photompy_tilt_include_v19.ies").string();
  const std::string ldt = test::sharedData("photometry/ldt/photometric-viewer_no_symmetry.ldt").string();
  Problem problem = parse(problemText("\"lamp\": {\"position_mm\": [0, 0, 10], \"distribution\": \"" + tilt +
                                          "\"}, \"target\": {\"file\": \"" + ldt + "\"}",
                                      true, false, false));
  auto has = [&](const std::string& start, const std::string& part) {
    return std::any_of(problem.warnings.begin(), problem.warnings.end(), [&](const std::string& warning) {
      return warning.rfind(start, 0) == 0 && warning.find(part) != std::string::npos;
    });
  };
  CHECK(has(tilt + ": ", "TILT=INCLUDE"));
  CHECK(has(ldt + ":5: ", "Dc = 90 in the header disagrees"));
  // An isotropic lamp and a target shape add none.
  CHECK(parse(problemText("")).warnings.empty());
}

TEST_CASE("a refused value is shown with the digits that tell it from the limit") {
  // ("must be in [1, 89], got 89" for 89.0000001: the value rounded to 6 digits.)
  CHECK(refusal(problemText("\"max_slope_deg\": 89.0000001")).find("must be in [1, 89], got 89.0000001") != std::string::npos);
  CHECK(refusal(problemText("\"max_slope_deg\": 0.5")).find("got 0.5") != std::string::npos);
  CHECK(refusal(problemText("\"max_slope_deg\": 1e300")).find("got 1e+300") != std::string::npos);
}

TEST_CASE("two_stage follows the algorithm a run uses, unless the problem gives it") {
  // (--optimizer changed the algorithm only: a problem naming none ran a fast stage under
  // --optimizer paper, one naming paper ran continuation single-stage.)
  OptimizerSpec paper = parse(problemText("\"optimizer\": {\"algorithm\": \"paper\"}")).optimizerSpec;
  CHECK_FALSE(paper.twoStage);
  chooseAlgorithm(paper, OptimizerAlgorithm::Continuation);
  CHECK(paper.twoStage);
  OptimizerSpec plain = parse(problemText("")).optimizerSpec;
  chooseAlgorithm(plain, OptimizerAlgorithm::Paper);
  CHECK_FALSE(plain.twoStage);
  OptimizerSpec given = parse(problemText("\"optimizer\": {\"two_stage\": false}")).optimizerSpec;
  chooseAlgorithm(given, OptimizerAlgorithm::Continuation);
  CHECK_FALSE(given.twoStage);
  OptimizerSpec corrected = parse(problemText("\"optimizer\": {\"algorithm\": \"paper\", \"trace_corrections\": 2}")).optimizerSpec;
  chooseAlgorithm(corrected, OptimizerAlgorithm::Lm);
  CHECK(corrected.twoStage);  // implied by the rounds
}

TEST_CASE("the digest is FNV-1a 64 of the sorted compact JSON, the budgets left out") {
  // Expected ae31de5891b0a93f: FNV-1a 64 (checked on "a" -> af63dc4c8601ec8c) of the minimal problem's
  // key-sorted compact JSON, computed in Python; reordering, white space and the budgets do not count.
  auto digest = [](const std::string& text) { return parse(text).digest; };
  CHECK(digest(problemText("")) == "ae31de5891b0a93f");
  CHECK(digest(R"({"target": {"shape": {"height_mm": 20, "shape": "plane"}}, "lamp": {"position_mm": [0,0,10]},
                   "border": {"depth_mm": 100, "width_mm": 200, "type": "rectangle"}, "case_height_mm": 60})") ==
        "ae31de5891b0a93f");
  const std::string base = digest(problemText(R"("optimizer": {"seed": 3})"));
  CHECK(digest(problemText(R"("optimizer": {"seed": 3, "max_seconds": 60})")) == base);
  CHECK(digest(problemText(R"("optimizer": {"seed": 3, "max_evaluations": 500})")) == base);
  CHECK(digest(problemText(R"("optimizer": {"seed": 3, "max_rays": 1000000})")) == base);
  CHECK(digest(problemText(R"("optimizer": {"seed": 4})")) != base);
  CHECK(digest(problemText(R"("max_slope_deg": 60)")) != digest(problemText("")));
  CHECK(digest(problemText(R"("name": "other")")) != digest(problemText("")));
}

TEST_CASE("the files a problem refers to are listed by key; the inputs digest follows their bytes, the problem's digest does not") {
  auto dir = test::freshTempDir("problem-inputs");
  writeFileAtomic(dir / "lamp.ies", "one");
  writeFileAtomic(dir / "start.csv", "two");
  writeFileAtomic(dir / "t.cgamma", "three");
  const std::string text = problemText(R"("lamp": {"position_mm": [0, 0, 10], "distribution": "lamp.ies"},
    "start": {"shape": "heights", "file": "start.csv"}, "target": {"file": "t.cgamma"})", true, false, false);
  const Problem problem = parse(text, dir);
  REQUIRE(problem.inputs.size() == 3);
  CHECK(problem.inputs[0].key == "lamp.distribution");
  CHECK(problem.inputs[1].key == "start.file");
  CHECK(problem.inputs[2].key == "target.file");
  CHECK(problem.inputs[2].written == "t.cgamma");
  CHECK(problem.inputs[2].path == dir / "t.cgamma");
  CHECK(problem.inputsDigest.size() == 16);
  // Each file's digest is FNV-1a 64 of its bytes ("a" -> af63dc4c8601ec8c).
  writeFileAtomic(dir / "t.cgamma", "a");
  const Problem changed = parse(text, dir);
  CHECK(changed.inputs[2].digest == "af63dc4c8601ec8c");
  CHECK(changed.inputs[0].digest == problem.inputs[0].digest);
  CHECK(changed.inputsDigest != problem.inputsDigest);
  CHECK(changed.digest == problem.digest);  // (the problem's own text is the same)
  CHECK(parse(text, dir).inputsDigest == changed.inputsDigest);
  // A target shape's file too; a problem that names none has none.
  writeFileAtomic(dir / "far.csv", "four");
  const Problem shaped = parse(problemText(R"("target": {"shape": {"shape": "heights", "file": "far.csv"}})", true, true, false), dir);
  REQUIRE(shaped.inputs.size() == 1);
  CHECK(shaped.inputs[0].key == "target.shape.file");
  CHECK(parse(problemText("")).inputs.empty());
  CHECK(parse(problemText("")).inputsDigest.size() == 16);
  std::filesystem::remove_all(dir);
}

TEST_CASE("the lamp must lie inside the case box along y too; range ends are inclusive") {
  // The 200 x 100 box spans y in [-50, 50]: y = ±60, or y = 45 with radius 6, is outside; radius 4
  // fits. max_slope_deg is documented as [1, 89], both ends allowed.
  const auto lamp = [](const std::string& position) { return problemText(R"("lamp": )" + position, true, false); };
  CHECK(refusal(lamp(R"({"position_mm": [0, 60, 10]})")).find("inside the case box") != std::string::npos);
  CHECK(refusal(lamp(R"({"position_mm": [0, -60, 10]})")).find("inside the case box") != std::string::npos);
  CHECK(refusal(lamp(R"({"position_mm": [0, 45, 10], "radius_mm": 6})")).find("inside the case box") != std::string::npos);
  CHECK(refusal(lamp(R"({"position_mm": [0, 45, 10], "radius_mm": 4})")).empty());
  CHECK(parse(problemText(R"("max_slope_deg": 89)")).maxSlopeDeg == 89.0);
  CHECK(parse(problemText(R"("max_slope_deg": 1)")).maxSlopeDeg == 1.0);
}

TEST_CASE("shape parameters land in their fields in [x, y, z] order; every semi-axis is checked") {
  // Each shape with distinct component values: the expected values are the file's own numbers.
  auto start = [](const std::string& shape) { return parse(problemText("\"start\": " + shape)).start; };
  const ShapeSpec paraboloid = start(R"({"shape": "paraboloid", "focus_mm": [1, 2, 3], "focal_length_mm": 40})");
  CHECK(paraboloid.focusMm == Vec3(1, 2, 3));
  CHECK(paraboloid.focalLengthMm == 40.0);
  const ShapeSpec trough = start(R"({"shape": "trough", "axis": "y", "radius_mm": 50, "axis_height_mm": 7, "offset_mm": 5})");
  CHECK(trough.axis == 'y');
  CHECK(trough.radiusMm == 50.0);
  CHECK(trough.axisHeightMm == 7.0);
  CHECK(trough.offsetMm == 5.0);
  const ShapeSpec troughDefault = start(R"({"shape": "trough", "axis": "x", "radius_mm": 50, "axis_height_mm": -3})");
  CHECK(troughDefault.axisHeightMm == -3.0);
  CHECK(troughDefault.offsetMm == 0.0);
  const ShapeSpec ellipsoid = start(R"({"shape": "ellipsoid", "centre_mm": [4, 5, 6], "semi_axes_mm": [10, 20, 30]})");
  CHECK(ellipsoid.centreMm == Vec3(4, 5, 6));
  CHECK(ellipsoid.semiAxesMm == Vec3(10, 20, 30));
  const ShapeSpec sphere = start(R"({"shape": "sphere", "centre_mm": [-1, 0, 2], "radius_mm": 70})");
  CHECK(sphere.centreMm == Vec3(-1, 0, 2));
  CHECK(sphere.radiusMm == 70.0);
  CHECK_THROWS_WITH_AS(start(R"({"shape": "ellipsoid", "centre_mm": [0, 0, 1], "semi_axes_mm": [1, 1, 0]})"),
                       doctest::Contains("semi_axes_mm"), InputError);
  CHECK(parse(problemText("")).lamp.positionMm == Vec3(0, 0, 10));
  CHECK(parse(problemText(R"("lamp": {"position_mm": [30, -20, 10]})", true, false)).lamp.positionMm == Vec3(30, -20, 10));
}

TEST_CASE("a required key that is absent names a given key that looks like it misspelt") {
  // `width` for `width_mm` was reported as width_mm missing, never naming the key typed.
  auto messageOf = [](const std::string& text) {
    try {
      parseProblem(text, "p.json", ".");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string lampAndTarget = R"("case_height_mm": 60, "lamp": {"position_mm": [0, 0, 10]},
    "target": {"shape": {"shape": "plane", "height_mm": 40}})";
  const std::string width = messageOf(R"({"border": {"type": "rectangle", "width": 200, "depth_mm": 100}, )" + lampAndTarget + "}");
  CHECK(width.find("key 'border.width_mm': missing") != std::string::npos);
  CHECK(width.find("'border.width' is given: did you mean 'width_mm'?") != std::string::npos);
  const std::string focus = messageOf(problemText(R"("start": {"shape": "paraboloid", "foucs_mm": [0, 0, 10], "focal_length_mm": 40})"));
  CHECK(focus.find("'start.foucs_mm' is given: did you mean 'focus_mm'?") != std::string::npos);
  // Nothing alike given: the plain message.
  const std::string plain = messageOf(R"({"border": {"type": "rectangle", "depth_mm": 100}, )" + lampAndTarget + "}");
  CHECK(plain.find("key 'border.width_mm': missing") != std::string::npos);
  CHECK(plain.find("did you mean") == std::string::npos);
  // A key the object takes, read later, is no misspelling of the missing one (an ellipse without
  // rx_mm said "'border.ry_mm' is given: did you mean 'rx_mm'?", a trough without axis named
  // axis_height_mm).
  const std::string ellipse = messageOf(R"({"border": {"type": "ellipse", "ry_mm": 50}, )" + lampAndTarget + "}");
  CHECK(ellipse.find("key 'border.rx_mm': missing") != std::string::npos);
  CHECK(ellipse.find("did you mean") == std::string::npos);
  const std::string trough =
      messageOf(problemText(R"("start": {"shape": "trough", "radius_mm": 100, "axis_height_mm": -40})"));
  CHECK(trough.find("key 'start.axis': missing") != std::string::npos);
  CHECK(trough.find("did you mean") == std::string::npos);
  // A misspelling beside them is still named.
  const std::string typo = messageOf(R"({"border": {"type": "ellipse", "rx_m": 80, "ry_mm": 50}, )" + lampAndTarget + "}");
  CHECK(typo.find("'border.rx_m' is given: did you mean 'rx_mm'?") != std::string::npos);
}

TEST_CASE("a polygon border's points flat to a ten-millionth of its size are dropped, and said") {
  const std::string text = R"({"case_height_mm": 60, "border": {"type": "polygon", "points_mm": [[0, 0], [50, 0], [100, 0],
    [100, 50], [0, 50]]}, "lamp": {"position_mm": [50, 25, 10]}, "target": {"shape": {"shape": "plane", "height_mm": 20}}})";
  Problem problem = parse(text);
  CHECK(problem.border->size() == 4);
  REQUIRE(problem.warnings.size() == 1);
  CHECK(problem.warnings[0] == "p.json: key 'border.points_mm': 1 of its 5 points lies within 1e-05 mm of the line through "
                               "their neighbours: dropped (the border is the same to that)");
  CHECK(problem.border->area() == doctest::Approx(5000.0));
  // Where dropping would make the border touch itself (a slit reaching to within 5e-6 mm of a
  // point that would go), the border stays as given, unsaid (it was refused; helper-73).
  Problem slit = parse(R"({"case_height_mm": 60, "border": {"type": "polygon", "points_mm": [[0, 0], [50, -9e-06], [100, 0],
    [100, 100], [51, 100], [50, -4e-06], [49, 100], [0, 100]]}, "lamp": {"position_mm": [20, 50, 10]},
    "target": {"shape": {"shape": "plane", "height_mm": 20}}})");
  CHECK(slit.border->size() == 8);
  CHECK(slit.warnings.empty());
}

TEST_CASE("the border remembers its key, for the tessellation's messages that come later") {
  CHECK(parse(R"({"case_height_mm": 60, "border": {"type": "polygon", "points_mm": [[0, 0], [100, 0], [100, 50], [0, 50]]},
    "lamp": {"position_mm": [50, 25, 10]}, "target": {"shape": {"shape": "plane", "height_mm": 20}}})")
            .border->origin() == "p.json: key 'border.points_mm'");
  CHECK(parse(R"({"case_height_mm": 60, "border": {"type": "circle", "radius_mm": 50, "segments": 32},
    "lamp": {"position_mm": [0, 0, 10]}, "target": {"shape": {"shape": "plane", "height_mm": 20}}})")
            .border->origin() == "p.json: key 'border.type'");
  CHECK(Border::rectangle(10, 10).origin().empty());
}

TEST_CASE("strictJsonCallback names a key given twice by its path, inside arrays too, and refuses deep nesting") {
  auto refusal = [](const std::string& text) {
    try {
      (void)nlohmann::json::parse(text, strictJsonCallback("f.json", 4, "not this file"));
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string();
  };
  CHECK(refusal(R"({"a": 1, "b": {"c": [1, 2], "d": {"e": 1}}, "f": [{"g": 1}, {"g": 2}]})").empty());
  CHECK(refusal(R"({"a": 1, "a": 2})") == "f.json: key 'a': appears twice in one object (JSON would keep the last silently)");
  CHECK(refusal(R"({"b": {"d": {"e": 1, "e": 1}}})") ==
        "f.json: key 'b.d.e': appears twice in one object (JSON would keep the last silently)");
  CHECK(refusal(R"({"f": [{"g": 1, "g": 2}]})") ==
        "f.json: key 'f.g': appears twice in one object (JSON would keep the last silently)");
  CHECK(refusal(R"({"f": [{"g": 1}, {"g": 1}], "h": [{"x": {"i": 1, "i": 2}}]})") ==
        "f.json: key 'h.x.i': appears twice in one object (JSON would keep the last silently)");
  CHECK(refusal(R"({"a": [[[[[1]]]]]})") == "f.json: is nested deeper than 4 levels of objects and arrays: not this file");
  // Each parse starts afresh: a callback's keys are its own parse's.
  const auto callback = strictJsonCallback("f.json", 4, "x");
  CHECK_NOTHROW((void)nlohmann::json::parse(R"({"a": 1})", callback));
  CHECK_NOTHROW((void)nlohmann::json::parse(R"({"a": 1})", callback));
}

TEST_CASE("a luminaire far from the origin for its size is warned of: float coordinates do not resolve its cells") {
  // A 0.001 mm square at (1000, 1000): its finest cells (32 x 64 by default) of 1.6e-5 mm against a
  // float step of 1.2e-4 mm there (on 4 x 8 half the lamp's light went through its reflector, unsaid).
  const std::string far = R"({"case_height_mm": 60, "border": {"type": "polygon", "points_mm": [[1000, 1000],
    [1000.001, 1000], [1000.001, 1000.001], [1000, 1000.001]]}, "lamp": {"position_mm": [1000.0005, 1000.0005, 10]},
    "target": {"shape": {"shape": "plane", "height_mm": 20}}})";
  const Problem problem = parse(far);
  REQUIRE(problem.warnings.size() == 1);
  CHECK(problem.warnings[0] ==
        "p.json: key 'border': the luminaire lies 1000 mm from the origin, where the tracer's float coordinates step by "
        "0.000119 mm: 7.63 of the 32 x 64 lattice's 1.56e-05 mm cells; results lose accuracy (centre it nearer the origin)");
  // The paper's 200 x 100 mm at 10 m from the origin (0.04 % of its flux moves): not said.
  const Problem ten = parse(R"({"case_height_mm": 60, "border": {"type": "polygon", "points_mm": [[9800, 0], [10000, 0],
    [10000, 100], [9800, 100]]}, "lamp": {"position_mm": [9900, 50, 10]}, "target": {"shape": {"shape": "plane", "height_mm": 20}}})");
  CHECK(ten.warnings.empty());
}
