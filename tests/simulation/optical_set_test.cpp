#include "simulation/optical_set.h"

#include <doctest/doctest.h>

#include <cmath>
#include <fstream>

#include "core/error.h"
#include "core/file_io.h"
#include "photometry/cgamma_format.h"
#include "photometry/eulumdat.h"
#include "photometry/ies.h"
#include "photometry/photometric_io.h"
#include "test_support.h"

using namespace reflector;

namespace {

Problem problemFrom(const std::string& lampAndTarget, const std::filesystem::path& directory,
                    const std::string& simulationKeys = "") {
  std::string text = R"({
    "name": "t",
    "border": {"type": "rectangle", "width_mm": 200, "depth_mm": 100},
    "case_height_mm": 60,
    "grid": {"nx": 4, "ny": 8, "max_nx": 8, "max_ny": 16},
    "material": {"type": "mirror", "reflectance": 0.9},
    "start": {"shape": "paraboloid", "focus_mm": [0, 0, 10], "focal_length_mm": 40},
    "target_grid": {"c_count": 12, "gamma_count": 10, "gamma_max_deg": 90},
    "simulation": {"method": "trace", "rays": 20000, "max_bounces": 20, "seed": 3, "batches": 8)" + simulationKeys + R"(},
    )" + lampAndTarget + "}";
  return parseProblem(text, directory / "t.json", directory);
}

}  // namespace

TEST_CASE("the problem's lamp, material and grid become simulation inputs") {
  auto dir = test::freshTempDir("optical-set");
  std::filesystem::copy_file(test::sourceDir() / "assets/samples/downlight.cgamma", dir / "lamp.cgamma");
  Problem problem = problemFrom(R"("lamp": {"position_mm": [0, 0, 10], "flux_lm": 2500, "distribution": "lamp.cgamma"},
    "target": {"shape": {"shape": "plane", "height_mm": 20}, "rays": 5000, "seed": 2})", dir);
  Lamp lamp = lampFromProblem(problem);
  REQUIRE(lamp.distribution.has_value());
  // The measured distribution is rescaled to flux_lm.
  CHECK(LampSampler(lamp).emittedFlux() == doctest::Approx(2500).epsilon(1e-9));
  Material material = materialFromProblem(problem);
  CHECK(material.model == MaterialModel::Mirror);
  CHECK(material.reflectance == 0.9);
  CHECK(fastReflectance(material) == 0.9);
  CGammaMatrix grid = targetGridFromProblem(problem);
  CHECK(grid.cCount() == 12);
  CHECK(grid.gammaCount() == 10);
  CHECK(grid.gammaAngles.back() == 90);
  TraceOptions options = traceOptionsFromProblem(problem, grid, 2);
  CHECK(options.rays == 20000);
  CHECK(options.maxBounces == 20);
  CHECK(options.batches == 8);
  CHECK(options.threads == 2);
  std::filesystem::remove_all(dir);
}

TEST_CASE("the problem's reflectance, Phong lobe, seed and lamp position and radius reach the simulation") {
  // Values that differ from every default (Material's reflectance 0.9, the problem's 0.95,
  // TraceOptions' seed 1, a point lamp at the origin), so that a field left uncopied shows.
  auto dir = test::freshTempDir("optical-set");
  auto problem = [&](const std::string& material) {
    return parseProblem(R"({"name": "t", "border": {"type": "rectangle", "width_mm": 200, "depth_mm": 100},
      "case_height_mm": 60, "grid": {"nx": 4, "ny": 8}, "material": )" + material + R"(,
      "lamp": {"position_mm": [5, -3, 12], "radius_mm": 3, "flux_lm": 1000},
      "start": {"shape": "plane", "height_mm": 25}, "target": {"shape": {"shape": "plane", "height_mm": 20}},
      "simulation": {"method": "trace", "rays": 20000, "seed": 7, "batches": 8}})",
                        dir / "t.json", dir);
  };
  const Problem mirror = problem(R"({"type": "mirror", "reflectance": 0.73})");
  const Material mirrorMaterial = materialFromProblem(mirror);
  CHECK(mirrorMaterial.model == MaterialModel::Mirror);
  CHECK(mirrorMaterial.reflectance == 0.73);
  CHECK(fastReflectance(mirrorMaterial) == 0.73);
  const Lamp lamp = lampFromProblem(mirror);
  CHECK(lamp.positionMm == Vec3(5, -3, 12));
  CHECK(lamp.radiusMm == 3.0);
  CHECK(lamp.fluxLm == 1000.0);
  const TraceOptions options = traceOptionsFromProblem(mirror, targetGridFromProblem(mirror), 1);
  CHECK(options.seed == 7);
  CHECK(options.rays == 20000);

  const Problem phong = problem(R"({"type": "phong", "diffuse": 0.2, "specular": 0.7, "exponent": 40})");
  const Material phongMaterial = materialFromProblem(phong);
  CHECK(phongMaterial.model == MaterialModel::Phong);
  CHECK(phongMaterial.diffuse == 0.2);
  CHECK(phongMaterial.specular == 0.7);
  CHECK(phongMaterial.exponent == 40.0);
  // The paper's fast method reflects the specular part only.
  CHECK(fastReflectance(phongMaterial) == 0.7);
  std::filesystem::remove_all(dir);
}

TEST_CASE("shapes are sampled at the lattice points and the target is simulated at the finest lattice") {
  auto dir = test::freshTempDir("optical-set");
  Problem problem = problemFrom(R"("lamp": {"position_mm": [0, 0, 10], "flux_lm": 1000},
    "target": {"shape": {"shape": "plane", "height_mm": 20}, "rays": 40000, "seed": 2})", dir);
  std::vector<std::string> warnings;
  ReflectorSurface start = surfaceFromShape(problem, problem.start, startLatticeSize(problem), warnings);
  CHECK(start.lattice().nx() == 4);
  for (std::size_t index : start.lattice().freeIndices()) {
    Vec2 p = start.lattice().point(index);
    CHECK(start.heights()[index] == doctest::Approx(10 + 40 - glm::dot(p, p) / 160));
  }
  CHECK(targetLatticeSize(problem).nx == 8);
  CHECK(targetLatticeSize(problem).ny == 16);
  // A 20 mm plane mirror over the lamp: the target has no upward light and conserves the
  // reflected flux (reflectance 0.9; light can leave only through the opening).
  CGammaMatrix grid = makeGridMatrix(12, 19, 0, 180);
  CGammaMatrix target = targetDistribution(problem, grid, 1);
  FluxSplit split = fluxSplit(target);
  CHECK(split.upward == doctest::Approx(0.0));
  // The 200 × 100 mm opening 10 mm below the lamp passes the direct flux
  // Φ · 4 asin(ab/√((a²+h²)(b²+h²)))/4π exactly; the rest reaches the reflector.
  const double a = 100.0, b = 50.0, h = 10.0;
  const double direct = 1000.0 * 4.0 * std::asin(a * b / std::sqrt((a * a + h * h) * (b * b + h * h))) / (4.0 * kPi);
  const double rest = 1000.0 - direct, reflectance = 0.9;
  CHECK(direct == doctest::Approx(429.705).epsilon(1e-6));
  // Every reflected path loses at least 1 − R: at most direct + R·rest = 942.97 lm. Paths that
  // also meet a border slope lose 1 − R² (a quarter of them: measured 928.5 lm), and the
  // lower bound direct + R²·rest = 891.64 lm allows for all of them (a third reflection is
  // rare enough not to matter). A 5σ margin on each side, σ ≈ 0.5 Φ/√rays = 2.5 lm at
  // 40 000 rays.
  const double sigma = 0.5 * 1000.0 / std::sqrt(40000.0);
  CHECK(split.downward < direct + reflectance * rest + 5.0 * sigma);
  CHECK(split.downward > direct + reflectance * reflectance * rest - 5.0 * sigma);
  // The fast method's target of the same single-bounce plane mirror holds the same flux: the
  // direct light plus 0.9 of what the plane intercepts (to the tracer's noise and its
  // interreflections off the border slopes).
  CGammaMatrix fastTarget = targetDistribution(problem, grid, 1, SimulationMethod::Fast);
  // (Its footprints reach into the cell that straddles the horizon, half of which counts as up.)
  CHECK(fluxSplit(fastTarget).upward < 0.005 * luminousFlux(fastTarget));
  CHECK(luminousFlux(fastTarget) == doctest::Approx(split.downward).epsilon(0.05));
  // The paper's fast method has no visibility: all the intercepted light is reflected once,
  // direct + R·rest = 942.971 lm (measured 942.974; 1e-4 covers its footprint sampling).
  CHECK(luminousFlux(fastTarget) == doctest::Approx(direct + reflectance * rest).epsilon(1e-4));
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulation.fast_bounces reaches the fast method: the plane's border slopes stop its light as traced") {
  auto dir = test::freshTempDir("optical-set");
  const std::string lampAndTarget = R"("lamp": {"position_mm": [0, 0, 10], "flux_lm": 1000},
    "target": {"shape": {"shape": "plane", "height_mm": 20}, "rays": 200000, "seed": 2})";
  Problem paper = problemFrom(lampAndTarget, dir);
  CHECK(fastOptionsFromProblem(paper).bounces == 0);
  Problem followed = problemFrom(lampAndTarget, dir, R"(, "fast_bounces": 20)");
  CHECK(fastOptionsFromProblem(followed).bounces == 20);
  CGammaMatrix grid = makeGridMatrix(12, 19, 0, 180);
  const double traced = luminousFlux(targetDistribution(paper, grid, 1));
  const double fastPaper = luminousFlux(targetDistribution(paper, grid, 1, SimulationMethod::Fast));
  const double fastFollowed = luminousFlux(targetDistribution(followed, grid, 1, SimulationMethod::Fast));
  CAPTURE(traced);
  CAPTURE(fastPaper);
  CAPTURE(fastFollowed);
  // Measured: traced 928.72 lm, the paper's fast method 942.97 (light reflected into the
  // slopes leaves through them), followed 928.69.
  CHECK(std::abs(fastFollowed - traced) < 0.002 * traced);
  CHECK(fastPaper - traced > 5.0 * std::abs(fastFollowed - traced));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a luminaire is rotationally symmetric when its symmetry, its border about the lamp and its lamp all are") {
  auto dir = test::freshTempDir("optical-set");
  auto problem = [&](const std::string& border, const std::string& symmetry, const std::string& lampXy) {
    return parseProblem(R"({"name": "round", "border": )" + border + R"(, "case_height_mm": 50,
      "grid": {"nx": 4, "ny": 4}, "symmetry": ")" + symmetry + R"(", "lamp": {"position_mm": [)" + lampXy + R"(, 10]},
      "start": {"shape": "plane", "height_mm": 25}, "target": {"shape": {"shape": "plane", "height_mm": 20}}})",
                        dir / "round.json", dir);
  };
  const std::string circle = R"({"type": "circle", "radius_mm": 80, "segments": 48})";
  const Problem round = problem(circle, "rotational", "0, 0");
  const Lamp isotropic = lampFromProblem(round);
  CHECK(rotationallySymmetric(round, isotropic));
  CHECK_FALSE(rotationallySymmetric(problem(circle, "biaxial", "0, 0"), isotropic));
  CHECK_FALSE(rotationallySymmetric(problem(R"({"type": "rectangle", "width_mm": 160, "depth_mm": 160})", "rotational", "0, 0"), isotropic));
  // The lamp off the border's centre: the border is no circle about the lamp's vertical.
  const Problem offCentre = problem(circle, "rotational", "5, 0");
  CHECK_FALSE(rotationallySymmetric(offCentre, lampFromProblem(offCentre)));
  // A measured lamp: the same in every C plane, or not.
  Lamp measured = isotropic;
  measured.distribution = makeGridMatrix(8, 19, 0, 180);
  for (std::size_t i = 0; i < 8; ++i) {
    for (std::size_t j = 0; j < 19; ++j) measured.distribution->at(i, j) = 100.0 + 10.0 * static_cast<double>(j);
  }
  CHECK(rotationallySymmetric(round, measured));
  measured.distribution->at(3, 7) *= 1.01;
  CHECK_FALSE(rotationallySymmetric(round, measured));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a target file is resampled onto the target grid") {
  auto dir = test::freshTempDir("optical-set");
  std::filesystem::copy_file(test::sourceDir() / "assets/samples/downlight.cgamma", dir / "target.cgamma");
  Problem problem = problemFrom(R"("lamp": {"position_mm": [0, 0, 10], "flux_lm": 1000},
    "target": {"file": "target.cgamma"})", dir);
  PhotometricFile file = readPhotometricFile(dir / "target.cgamma");
  // On the file's own grid the target is the file (its poles already agree).
  CGammaMatrix same = targetDistribution(problem, file.matrix);
  CHECK(error2(same, file.matrix) == doctest::Approx(0.0).epsilon(1e-9));
  CGammaMatrix grid = targetGridFromProblem(problem);
  CGammaMatrix target = targetDistribution(problem, grid);
  CHECK(target.sameGrid(grid));
  for (std::size_t i = 0; i < grid.cCount(); ++i)
    for (std::size_t j = 0; j < grid.gammaCount(); ++j)
      CHECK(target.at(i, j) == doctest::Approx(interpolate(file.matrix, grid.cAngles[i], grid.gammaAngles[j])));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a lamp distribution in cd/klm or unreadable is refused with the file named") {
  auto dir = test::freshTempDir("optical-set");
  std::ofstream(dir / "bad.cgamma") << "1 2\n0\n0 90\n1 nan\n";
  Problem problem = problemFrom(R"("lamp": {"position_mm": [0, 0, 10], "flux_lm": 1000, "distribution": "bad.cgamma"},
    "target": {"shape": {"shape": "plane", "height_mm": 20}})", dir);
  CHECK_THROWS_WITH_AS(lampFromProblem(problem), doctest::Contains("bad.cgamma:4"), InputError);
  // A distribution of zeros: the key and the file named (it said "p.json: lamp: the lamp
  // distribution emits no flux"; helper-72).
  std::ofstream(dir / "dark.cgamma") << "1 2\n0\n0 90\n0 0\n";
  Problem dark = problemFrom(R"("lamp": {"position_mm": [0, 0, 10], "flux_lm": 1000, "distribution": "dark.cgamma"},
    "target": {"shape": {"shape": "plane", "height_mm": 20}})", dir);
  const std::string darkMessage = "key 'lamp.distribution': '" + (dir / "dark.cgamma").string() + "' emits no flux";
  CHECK_THROWS_WITH_AS(lampFromProblem(dark), doctest::Contains(darkMessage.c_str()), InputError);
  std::filesystem::remove_all(dir);
}

TEST_CASE("the far-field wrap error vanishes for an exact wrap and grows with the height error") {
  auto dir = test::freshTempDir("optical-set");
  Problem problem = problemFrom(R"("lamp": {"position_mm": [0, 0, 10], "flux_lm": 1000},
    "target": {"shape": {"shape": "plane", "height_mm": 20}})", dir);
  std::vector<std::string> warnings;
  ReflectorSurface start = surfaceFromShape(problem, problem.start, {8, 16}, warnings);
  CGammaMatrix grid = targetGridFromProblem(problem);
  std::vector<double> heights = start.heights();
  FarFieldWrapError exact = farFieldWrapError(problem, start.lattice(), heights, heights, grid);
  CHECK(exact.error2 == doctest::Approx(0.0));
  double previous = 0;
  for (double offset : {1.0, 4.0, 12.0}) {
    std::vector<double> moved = heights;
    for (std::size_t index : start.lattice().freeIndices()) moved[index] = std::max(0.0, moved[index] - offset);
    FarFieldWrapError error = farFieldWrapError(problem, start.lattice(), heights, moved, grid);
    CHECK(error.error2 > previous);
    CHECK(error.relative > 0);
    CHECK(error.relative < 2);
    previous = error.error2;
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("simulation.fast_pole_disc and fast_subtriangle_deg reach the fast method: the plane's far field changes, its flux does not") {
  auto dir = test::freshTempDir("optical-set");
  const std::string lampAndTarget = R"("lamp": {"position_mm": [0, 0, 10], "flux_lm": 1000},
    "target": {"shape": {"shape": "plane", "height_mm": 20}, "rays": 200000, "seed": 2})";
  const Problem plain = problemFrom(lampAndTarget, dir);
  CHECK_FALSE(fastOptionsFromProblem(plain).poleDisc);
  CHECK(fastOptionsFromProblem(plain).maxSubtriangleDeg == 0.0);
  const Problem discs = problemFrom(lampAndTarget, dir, R"(, "fast_pole_disc": true)");
  CHECK(fastOptionsFromProblem(discs).poleDisc);
  const Problem finer = problemFrom(lampAndTarget, dir, R"(, "fast_subtriangle_deg": 2)");
  CHECK(fastOptionsFromProblem(finer).maxSubtriangleDeg == 2.0);
  const CGammaMatrix grid = makeGridMatrix(12, 37, 0, 180);
  const CGammaMatrix a = targetDistribution(plain, grid, 1, SimulationMethod::Fast);
  for (const Problem* other : {&discs, &finer}) {
    const CGammaMatrix b = targetDistribution(*other, grid, 1, SimulationMethod::Fast);
    CHECK(luminousFlux(a) == doctest::Approx(luminousFlux(b)).epsilon(1e-9));
    CHECK(a.values != b.values);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("a target file that is zero everywhere on the target grid is refused naming it") {
  // (Its Error_2 relative to the start's came out inf with exit 0.) Light only above γ = 90°,
  // beyond the target grid's 90°, counts as zero there too.
  auto dir = test::freshTempDir("optical-set-zero");
  CGammaMatrix zero = makeGridMatrix(4, 19, 0, 180);
  std::ofstream(dir / "zero.cgamma") << formatCGamma(zero);
  CGammaMatrix up = makeGridMatrix(4, 19, 0, 180);
  for (std::size_t c = 0; c < up.cCount(); ++c) up.at(c, up.gammaCount() - 1) = 100.0;
  std::ofstream(dir / "up.cgamma") << formatCGamma(up);
  for (const char* name : {"zero.cgamma", "up.cgamma"}) {
    CAPTURE(name);
    Problem problem = problemFrom(R"("lamp": {"position_mm": [0, 0, 10]}, "target": {"file": ")" + std::string(name) + "\"}", dir);
    const std::string message = std::string(name) + ": the target distribution is zero everywhere";
    CHECK_THROWS_WITH_AS(targetDistribution(problem, targetGridFromProblem(problem), 1), doctest::Contains(message.c_str()),
                         InputError);
  }
  // Light inside the grid is a target.
  CGammaMatrix down = makeGridMatrix(4, 19, 0, 180);
  down.at(0, 0) = 100.0;
  std::ofstream(dir / "down.cgamma") << formatCGamma(down);
  Problem problem = problemFrom(R"("lamp": {"position_mm": [0, 0, 10]}, "target": {"file": "down.cgamma"})", dir);
  CHECK_NOTHROW(targetDistribution(problem, targetGridFromProblem(problem), 1));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a target shape that sends no light into the target grid is refused as such a file is") {
  // 20 000 traced paths into a cap of 0.015 deg about the nadir (1.7e-8 of the sphere): none lands.
  // (The design ran against the zero target: Error_used 0, then "tolerance reached".)
  auto dir = test::freshTempDir("optical-set-zero-shape");
  Problem problem = problemFrom(R"("lamp": {"position_mm": [0, 0, 10]},
    "target": {"shape": {"shape": "plane", "height_mm": 20}, "rays": 20000, "seed": 5})", dir);
  const std::string message = (dir / "t.json").string() +
                              ": key 'target.shape': its far field is zero everywhere on the target grid (gamma 0..0.015 deg, "
                              "20000 rays): nothing to design towards";
  CHECK_THROWS_WITH_AS(targetDistribution(problem, makeGridMatrix(4, 2, 0, 0.01), 1), message.c_str(), InputError);
  CHECK_NOTHROW(targetDistribution(problem, targetGridFromProblem(problem), 1));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a lamp that is not under the reflector is warned about; one under it is not") {
  const Problem problem = problemFrom(R"("lamp": {"position_mm": [0, 0, 10]},
    "target": {"shape": {"shape": "plane", "height_mm": 30}})", ".");
  std::vector<std::string> warnings;
  const ReflectorSurface plane = surfaceFromShape(problem, problem.target.shape, {4, 8}, warnings);
  const TriangleMeshView mesh = meshView(plane.mesh());
  Lamp lamp = lampFromProblem(problem);
  CHECK_FALSE(lampAboveReflectorWarning(mesh, lamp, "the start shape"));
  // Above the plane at 30 mm (inside the case box, as the problem file allows): its upper
  // light escapes (the fast method let 1 034 lm leave a 1 000 lm lamp there).
  lamp.positionMm = {0, 0, 45};
  const auto above = lampAboveReflectorWarning(mesh, lamp, "the start shape");
  REQUIRE(above);
  CHECK(above->find("the lamp at (0, 0, 45) mm is not under the start shape") == 0);
  // Outside the border's plan: nothing above it either.
  lamp.positionMm = {150, 0, 10};
  CHECK(lampAboveReflectorWarning(mesh, lamp, "the reflector"));
  // A sphere that reaches through the plane (10 mm around 25 mm: up to 35), though its centre
  // is under it: a quarter of the traced light left above a closed reflector, unwarned.
  lamp.positionMm = {0, 0, 25};
  lamp.radiusMm = 10;
  const auto through = lampAboveReflectorWarning(mesh, lamp, "the start shape");
  REQUIRE(through);
  CHECK(through->find("the lamp at (0, 0, 25) mm reaches through the start shape: its sphere of radius 10 mm") == 0);
  lamp.radiusMm = 4.5;  // 0.5 mm to spare
  CHECK_FALSE(lampAboveReflectorWarning(mesh, lamp, "the start shape"));
}

TEST_CASE("a lamp straight under a lattice vertex, where the vertical ray meets only edges, is under the reflector") {
  // A paraboloid about the lamp on an even lattice of a circle: its apex, a vertex shared by
  // the cells' diagonals, straight above the lamp; the vertical ray slipped between them and
  // the lamp was said not to be under the reflector (helper-79).
  const Problem problem = parseProblem(R"({"name": "t", "border": {"type": "circle", "radius_mm": 48.98979486, "segments": 256},
    "case_height_mm": 60, "grid": {"nx": 4, "ny": 4, "max_nx": 32, "max_ny": 32},
    "material": {"type": "mirror", "reflectance": 0.9}, "lamp": {"position_mm": [0, 0, 10]},
    "start": {"shape": "paraboloid", "focus_mm": [0, 0, 10], "focal_length_mm": 20},
    "target": {"shape": {"shape": "paraboloid", "focus_mm": [0, 0, 10], "focal_length_mm": 20}},
    "target_grid": {"c_count": 12, "gamma_count": 10, "gamma_max_deg": 90}})",
                                       "t.json", ".");
  for (int n : {4, 8, 16, 32}) {
    std::vector<std::string> warnings;
    const ReflectorSurface dish = surfaceFromShape(problem, problem.target.shape, {n, n}, warnings);
    const TriangleMeshView mesh = meshView(dish.mesh());
    Lamp lamp = lampFromProblem(problem);
    const auto warned = lampAboveReflectorWarning(mesh, lamp, "the reflector");
    INFO("lattice ", n, " x ", n);
    CHECK_FALSE(warned);
    lamp.positionMm = {0, 0, 40};  // above the apex (30 mm): warned still
    CHECK(lampAboveReflectorWarning(mesh, lamp, "the reflector"));
  }
}

TEST_CASE("the files design and simulate write describe the luminaire: its opening, its case height") {
  // (All zeros before: a point-size luminaire to DIALux or Relux.)
  auto dir = test::freshTempDir("optical-set");
  const Problem box = problemFrom(R"("lamp": {"position_mm": [0, 0, 10]}, "target": {"shape": {"shape": "plane", "height_mm": 40}})", dir);
  const Problem round = parseProblem(R"({"name": "round", "border": {"type": "circle", "radius_mm": 80, "segments": 48},
      "case_height_mm": 50, "grid": {"nx": 4, "ny": 4}, "lamp": {"position_mm": [0, 0, 10]},
      "start": {"shape": "plane", "height_mm": 25}, "target": {"shape": {"shape": "plane", "height_mm": 20}}})",
                                     dir / "round.json", dir);
  for (const bool circle : {false, true}) {
    CAPTURE(circle);
    PhotometricFile file;
    file.matrix = makeGridMatrix(8, 7);
    for (double& value : file.matrix.values) value = 100.0;
    file.lampLumens = 1000;
    file.metadata = luminaireMetadata(circle ? round : box);
    writePhotometricFile(dir / "l.ies", file);
    writePhotometricFile(dir / "l.ldt", file);
    const IesFile ies = parseIes(readFile(dir / "l.ies"), "l.ies", dir);
    const EulumdatFile ldt = parseEulumdat(readFile(dir / "l.ldt"), "l.ldt");
    CHECK(ies.unitsType == 2);
    CHECK(ies.length == doctest::Approx(circle ? -0.16 : 0.2));  // along C0 = +x
    CHECK(ies.width == doctest::Approx(circle ? -0.16 : 0.1));   // along C90 = +y
    CHECK(ies.height == 0.0);
    CHECK(ldt.luminaireLength == doctest::Approx(circle ? 160.0 : 200.0));
    CHECK(ldt.luminaireWidth == doctest::Approx(circle ? 0.0 : 100.0));
    CHECK(ldt.luminaireHeight == doctest::Approx(circle ? 50.0 : 60.0));
    CHECK(ldt.luminousLength == doctest::Approx(circle ? 160.0 : 200.0));
    CHECK(ldt.luminousWidth == doctest::Approx(circle ? 0.0 : 100.0));
    CHECK(ldt.luminousHeightC90 == 0.0);
    CHECK(ldt.dateUser.size() == 10);  // YYYY-MM-DD
    CHECK(ies.keyword("ISSUEDATE") == ldt.dateUser);
    CHECK(ldt.measurementReport.find("not measured") != std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("the files design and simulate write name a measured lamp: its type, colour and wattage") {
  // (They said "unknown" and 0 W whatever the lamp: a planning tool's energy figures read 0.)
  auto dir = test::freshTempDir("optical-set");
  auto written = [&](const std::filesystem::path& lampFile) {
    const Problem problem = problemFrom(R"("lamp": {"position_mm": [0, 0, 10], "distribution": ")" + lampFile.string() +
                                            R"("}, "target": {"shape": {"shape": "plane", "height_mm": 40}})",
                                        dir);
    PhotometricFile file;
    file.matrix = makeGridMatrix(8, 7);
    for (double& value : file.matrix.values) value = 100.0;
    file.lampLumens = 1000;
    file.metadata = luminaireMetadata(problem);
    writePhotometricFile(dir / "l.ies", file);
    writePhotometricFile(dir / "l.ldt", file);
    return std::make_pair(parseIes(readFile(dir / "l.ies"), "l.ies", dir), parseEulumdat(readFile(dir / "l.ldt"), "l.ldt"));
  };
  // An LDT lamp: LED Module, 3000 K, Ra 90, 15 W.
  const auto [iesOfLdt, ldtOfLdt] = written(test::sharedData("photometry/ldt/photometric-viewer_symmetry_about_vertical_axis.ldt"));
  REQUIRE(ldtOfLdt.lampSets.size() == 1);
  CHECK(ldtOfLdt.lampSets[0].lampType == "LED Module");
  CHECK(ldtOfLdt.lampSets[0].colourTemperature == "3000");
  CHECK(ldtOfLdt.lampSets[0].colourRendering == "90");
  CHECK(ldtOfLdt.lampSets[0].wattage == doctest::Approx(15.0));
  CHECK(iesOfLdt.keyword("LAMP").value_or("") == "LED Module");
  CHECK(iesOfLdt.inputWatts == doctest::Approx(15.0));
  // The project's IES lamp: its [LAMP] and 12 input watts.
  const auto [iesOfIes, ldtOfIes] = written(test::sourceDir() / "assets" / "lamps" / "project-downlight.ies");
  CHECK(ldtOfIes.lampSets[0].lampType == "frosted 1000 lm lamp, 60 mm bulb");
  CHECK(ldtOfIes.lampSets[0].wattage == doctest::Approx(12.0));
  CHECK(ldtOfIes.lampSets[0].colourTemperature.empty());
  CHECK(iesOfIes.keyword("LAMP").value_or("") == "frosted 1000 lm lamp, 60 mm bulb");
  CHECK(iesOfIes.inputWatts == doctest::Approx(12.0));
  // Converted back and forth, the colour fields stay (the IES says it has one lamp set).
  {
    static_cast<void>(written(test::sharedData("photometry/ldt/photometric-viewer_symmetry_about_vertical_axis.ldt")));
    writePhotometricFile(dir / "back.ldt", readPhotometricFile(dir / "l.ies"));
    const EulumdatFile back = parseEulumdat(readFile(dir / "back.ldt"), "back.ldt");
    CHECK(back.lampSets[0].colourTemperature == "3000");
    CHECK(back.lampSets[0].colourRendering == "90");
    CHECK(back.lampSets[0].wattage == doctest::Approx(15.0));
  }
  // A lamp scaled to flux_lm draws its wattage scaled alike: the LDT lamp (15 W; its candela
  // integrate to 904.5 lm, though its header says 1 000) asked for 2 000 lm draws 15 × 2 000 / 904.5 W.
  {
    const std::filesystem::path ldtLamp = test::sharedData("photometry/ldt/photometric-viewer_symmetry_about_vertical_axis.ldt");
    const Problem scaled = problemFrom(R"("lamp": {"position_mm": [0, 0, 10], "flux_lm": 2000, "distribution": ")" +
                                           ldtLamp.string() + R"("}, "target": {"shape": {"shape": "plane", "height_mm": 40}})",
                                       dir);
    Lamp own = lampFromProblem(scaled);
    own.fluxLm = 0.0;
    const double ownFlux = LampSampler(own).emittedFlux();
    PhotometricFile file;
    file.matrix = makeGridMatrix(8, 7);
    file.lampLumens = 2000;
    file.metadata = luminaireMetadata(scaled);
    writePhotometricFile(dir / "s.ldt", file);
    CHECK(parseEulumdat(readFile(dir / "s.ldt"), "s.ldt").lampSets[0].wattage == doctest::Approx(15.0 * 2000.0 / ownFlux).epsilon(1e-3));
  }
  // An isotropic lamp states none (the fields' defaults).
  PhotometricFile plain;
  plain.matrix = makeGridMatrix(8, 7);
  plain.lampLumens = 1000;
  plain.metadata = luminaireMetadata(problemFrom(R"("lamp": {"position_mm": [0, 0, 10]}, "target": {"shape": {"shape": "plane", "height_mm": 40}})", dir));
  writePhotometricFile(dir / "p.ldt", plain);
  CHECK(parseEulumdat(readFile(dir / "p.ldt"), "p.ldt").lampSets[0].wattage == 0.0);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a measured lamp without flux_lm emits its own flux, its candela as measured; with flux_lm it is scaled") {
  // (It was scaled to 1000 lm whatever the file: a 5 169 lm LED luminaire became a 1 000 lm one.)
  auto dir = test::freshTempDir("optical-set");
  const std::string file = test::sharedData("photometry/ies/eulumdat-rs_ABSOLUTE_LED.ies").string();
  const Problem own = problemFrom(R"("lamp": {"position_mm": [0, 0, 10], "distribution": ")" + file + R"("},
    "target": {"shape": {"shape": "plane", "height_mm": 40}})", dir);
  CHECK(own.lamp.fluxLm == 0.0);
  const Lamp lamp = lampFromProblem(own);
  const PhotometricFile measured = readPhotometricFile(file);
  CHECK(lamp.fluxLm == doctest::Approx(luminousFlux(measured.matrix)).epsilon(0.005));
  LampSampler sampler(lamp);
  CHECK(sampler.emittedFlux() == doctest::Approx(lamp.fluxLm).epsilon(1e-12));
  CHECK(sampler.intensity(Vec3(0, 0, -1)) == doctest::Approx(measured.matrix.at(0, 0)).epsilon(1e-9));  // 3500 cd at nadir, unscaled
  const Problem scaled = problemFrom(R"("lamp": {"position_mm": [0, 0, 10], "flux_lm": 1000, "distribution": ")" + file + R"("},
    "target": {"shape": {"shape": "plane", "height_mm": 40}})", dir);
  CHECK(LampSampler(lampFromProblem(scaled)).emittedFlux() == doctest::Approx(1000.0));
  // An isotropic lamp without flux_lm: 1000 lm.
  CHECK(lampFromProblem(problemFrom(R"("lamp": {"position_mm": [0, 0, 10]}, "target": {"shape": {"shape": "plane", "height_mm": 40}})", dir)).fluxLm == 1000.0);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a target file with light outside target_grid, or more light than the lamp's, is warned about by name") {
  // photon-v2_7.ies, an ERCO uplight: 3 190 of its 3 196 lm above the horizon, which the
  // problem's 0–90° grid cut away unseen (a design then reported relative 0.008 lying flat
  // under the lamp).
  auto dir = test::freshTempDir("optical-set");
  const std::string uplight = test::sharedData("photometry/ies/photon-v2_7.ies").string();
  auto warningsOn = [&](double lampLm, const std::string& file, const CGammaMatrix& grid) {
    const Problem problem = problemFrom(R"("lamp": {"position_mm": [0, 0, 10], "flux_lm": )" + std::to_string(lampLm) +
                                            R"(}, "target": {"file": ")" + file + R"("})",
                                        dir);
    std::vector<std::string> warnings;
    targetDistribution(problem, grid, 0, SimulationMethod::Fast, &warnings);
    return warnings;
  };
  const CGammaMatrix lower = makeGridMatrix(12, 10, 0.0, 90.0), sphere = makeGridMatrix(12, 19);
  std::vector<std::string> cut = warningsOn(5000, uplight, lower);
  REQUIRE(cut.size() == 1);
  CHECK(cut[0].find(uplight) == 0);
  CHECK(cut[0].find("of the target's flux") != std::string::npos);
  CHECK(cut[0].find("outside target_grid") != std::string::npos);
  CHECK(cut[0].find("gamma_max_deg") != std::string::npos);
  CHECK(warningsOn(5000, uplight, sphere).empty());  // all of it on the grid, under the lamp's 5 000 lm
  // The same target from a 1 000 lm lamp: no reflector sends 3 196 lm.
  std::vector<std::string> dim = warningsOn(1000, uplight, sphere);
  REQUIRE(dim.size() == 1);
  CHECK(dim[0].find("more than the lamp's 1000 lm") != std::string::npos);
  // A downlight's target (photon-v2_1.ies, 1 099 lm, all below the horizon) on the 0–90° grid: nothing to say.
  CHECK(warningsOn(2000, test::sharedData("photometry/ies/photon-v2_1.ies").string(), lower).empty());
  std::filesystem::remove_all(dir);
}

namespace {

// The RMS of I(C, γ) − I(−C, γ) over a matrix whose C angles are symmetric, over its peak.
double mirrorAsymmetry(const CGammaMatrix& m) {
  double peak = 0.0, sum = 0.0;
  for (double v : m.values) peak = std::max(peak, v);
  for (std::size_t i = 0; i < m.cCount(); ++i) {
    const std::size_t mirror = (m.cCount() - i) % m.cCount();
    REQUIRE(m.cAngles[mirror] == doctest::Approx(std::fmod(360.0 - m.cAngles[i], 360.0)));
    for (std::size_t j = 0; j < m.gammaCount(); ++j) sum += std::pow(m.at(i, j) - m.at(mirror, j), 2);
  }
  return std::sqrt(sum / static_cast<double>(m.values.size())) / peak;
}

}  // namespace

TEST_CASE("grid.tessellation mirrored: a bilateral reflector's far field is mirror-symmetric, as the paper's diagonal's is not") {
  auto dir = test::freshTempDir("optical-set-mirrored");
  // Paper-C's ellipsoid batwing on 8 x 16: each cell's one diagonal tilts its facets one way.
  auto problemWith = [&](const std::string& tessellation) {
    return parseProblem(R"({"name": "t", "border": {"type": "rectangle", "width_mm": 200, "depth_mm": 100},
      "case_height_mm": 60, "symmetry": "bilateral",
      "grid": {"nx": 2, "ny": 4, "max_nx": 8, "max_ny": 16, "tessellation": ")" + tessellation + R"("},
      "lamp": {"position_mm": [0, 0, 10], "flux_lm": 1000},
      "material": {"type": "mirror", "reflectance": 0.95},
      "target": {"shape": {"shape": "ellipsoid", "centre_mm": [0, 0, 0], "semi_axes_mm": [100, 50, 58]}, "rays": 400000, "seed": 7}})",
                        dir / "t.json", dir);
  };
  const CGammaMatrix grid = makeGridMatrix(72, 37, 0, 180);
  const double paperFast = mirrorAsymmetry(targetDistribution(problemWith("paper"), grid, 1, SimulationMethod::Fast));
  const double mirroredFast = mirrorAsymmetry(targetDistribution(problemWith("mirrored"), grid, 1, SimulationMethod::Fast));
  MESSAGE("fast: paper " << paperFast << ", mirrored " << mirroredFast);
  // (Measured: 0.074 and 0.0097; what is left is the fast method's sampling of the middle row's
  // planar cells, whose diagonal is not mirrored, near the nadir.)
  CHECK(paperFast > 0.05);
  CHECK(mirroredFast < 0.015);
  // Traced (400 000 rays): the paper's split is asymmetric far beyond the noise (0.069 against
  // 0.019; 0.012 at a million rays, the paper's 0.071).
  const double paperTraced = mirrorAsymmetry(targetDistribution(problemWith("paper"), grid, 1));
  const double mirroredTraced = mirrorAsymmetry(targetDistribution(problemWith("mirrored"), grid, 1));
  MESSAGE("traced: paper " << paperTraced << ", mirrored " << mirroredTraced);
  CHECK(paperTraced > 3 * mirroredTraced);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a mirrored cell split the border does not allow is warned about, naming the lattices") {
  auto dir = test::freshTempDir("optical-set-split");
  auto problemWith = [&](const std::string& border, const std::string& tessellation) {
    return parseProblem(R"({"name": "t", "border": )" + border + R"(, "case_height_mm": 60, "symmetry": "bilateral",
      "grid": {"nx": 2, "ny": 4, "max_nx": 8, "max_ny": 16)" + tessellation + R"(},
      "lamp": {"position_mm": [-40, -20, 10]}, "target": {"shape": {"shape": "plane", "height_mm": 20}}})",
                        dir / "t.json", dir);
  };
  const std::string rectangle = R"({"type": "rectangle", "width_mm": 200, "depth_mm": 100})";
  const std::string lShape = R"({"type": "polygon", "points_mm": [[-100, -50], [100, -50], [100, 0], [0, 0], [0, 50], [-100, 50]]})";
  const std::string mirrored = R"(, "tessellation": "mirrored")";
  CHECK_FALSE(cellSplitWarning(problemWith(rectangle, mirrored), {2, 4}));
  CHECK_FALSE(cellSplitWarning(problemWith(lShape, ""), {2, 4}));  // the paper's split asked for
  const auto warning = cellSplitWarning(problemWith(lShape, mirrored), {2, 4});
  REQUIRE(warning);
  CHECK(warning->find("not symmetric about the symmetry's axes on the 2 x 4, 4 x 8, 8 x 16 lattice(s)") != std::string::npos);
  std::filesystem::remove_all(dir);
}
