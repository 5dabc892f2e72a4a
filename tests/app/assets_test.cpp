// The bundled problem files and lamps (assets/problems, assets/lamps): each problem loads, the
// paper's three targets differ, the start is far from each, the street light throws to the
// street side and the project lamp's IES and EULUMDAT files agree.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "photometry/cgamma_matrix.h"
#include "photometry/photometric_io.h"
#include "test_support.h"

using namespace reflector;
using namespace reflector::test;

namespace {

std::filesystem::path problemFile(const std::string& name) { return sourceDir() / "assets/problems" / (name + ".json"); }

// The problem's start or target shape simulated with the fast method on a 36 × 37 grid.
CGammaMatrix fastFarField(const std::string& problem, const std::string& shape, const std::filesystem::path& dir) {
  auto out = dir / (problem + "-" + shape + ".cgamma");
  CommandResult result = runReflector("simulate " + quoted(problemFile(problem)) + " --shape " + shape +
                                      " --method fast --rays 20000 --grid 36x37 --out " + quoted(out));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  return readPhotometricFile(out).matrix;
}

// Flux (lm) through the cells whose C angle lies in [cLo, cHi] degrees.
double fluxInCRange(const CGammaMatrix& matrix, double cLo, double cHi) {
  std::vector<double> omega = cellSolidAngles(matrix);
  double flux = 0.0;
  for (std::size_t i = 0; i < matrix.cCount(); ++i) {
    if (matrix.cAngles[i] < cLo || matrix.cAngles[i] > cHi) continue;
    for (std::size_t j = 0; j < matrix.gammaCount(); ++j) flux += matrix.at(i, j) * omega[i * matrix.gammaCount() + j];
  }
  return flux;
}

}  // namespace

TEST_CASE("every bundled problem file loads and meshes its start and target") {
  auto dir = freshTempDir("assets");
  int count = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(sourceDir() / "assets/problems")) {
    if (entry.path().extension() != ".json") continue;
    ++count;
    for (const std::string shape : {"start", "target"}) {
      CommandResult result = runReflector("mesh " + quoted(entry.path()) + " --shape " + shape + " --out " +
                                          quoted(dir / "tmp.obj"));
      INFO(entry.path().string());
      INFO(result.output);
      CHECK(result.exitCode == 0);
    }
  }
  CHECK(count >= 12);  // example, circle, ellipse, l-shape, paper-A/B/C, measured-lamp, street-light, coarse/paper-A/B/C
  std::filesystem::remove_all(dir);
}

TEST_CASE("the coarse paper problems are A, B and C with the finest lattice at 4 x 8") {
  // coarse/paper-X.json: the same setup and target shape, sampled on the 4 × 8 lattice the
  // paper's runs converged at; 10 000 rays per traced evaluation; the continuation optimizer,
  // two-stage when traced; the final measurement at 2.56 M rays (at 160 000 the target shape
  // itself measures 0.07 of B's start: the noise floor).
  for (const std::string letter : {"A", "B", "C"}) {
    INFO(letter);
    nlohmann::json fine = nlohmann::json::parse(slurp(problemFile("paper-" + letter)));
    nlohmann::json coarse = nlohmann::json::parse(slurp(problemFile("coarse/paper-" + letter)));
    CHECK(coarse["name"] == "paper-" + letter + "-coarse");
    CHECK(coarse["grid"]["max_nx"] == 4);
    CHECK(coarse["grid"]["max_ny"] == 8);
    CHECK(coarse["simulation"]["rays"] == 10000);
    CHECK(coarse["optimizer"]["algorithm"] == "continuation");
    CHECK(coarse["optimizer"]["two_stage"] == true);
    CHECK(coarse["optimizer"]["rays"]["max"] == 2560000);
    for (nlohmann::json* problem : {&fine, &coarse}) {
      problem->erase("name");
      problem->erase("optimizer");
      (*problem)["grid"].erase("max_nx");
      (*problem)["grid"].erase("max_ny");
      (*problem)["simulation"].erase("rays");
    }
    CHECK(coarse == fine);
  }
}

TEST_CASE("the paper's targets A, B and C differ, and the start is far from each") {
  auto dir = freshTempDir("assets");
  std::map<std::string, CGammaMatrix> targets;
  for (const std::string name : {"paper-A", "paper-B", "paper-C"}) targets[name] = fastFarField(name, "target", dir);
  // All three share the start, so one start far field serves.
  CGammaMatrix start = fastFarField("paper-A", "start", dir);

  for (const auto& a : targets) {
    INFO(a.first);
    CHECK(relativeError2(start, a.second) > 0.3);
    for (const auto& b : targets) {
      if (a.first >= b.first) continue;
      INFO(b.first);
      CHECK(relativeError2(a.second, b.second) > 0.3);
      CHECK(relativeError2(b.second, a.second) > 0.3);
    }
  }
  // Their character: A a spot at nadir, B a fan along the trough (C 0 / 180), C a wide batwing
  // across it (C 90 / 270).
  PeakIntensity peakA = peakIntensity(targets["paper-A"]);
  PeakIntensity peakB = peakIntensity(targets["paper-B"]);
  PeakIntensity peakC = peakIntensity(targets["paper-C"]);
  CHECK(peakA.gammaDeg <= 5.0);
  CHECK(peakA.value > 5.0 * peakB.value);
  CHECK(fluxInCRange(targets["paper-B"], 0.0, 30.0) > 1.5 * fluxInCRange(targets["paper-B"], 75.0, 105.0));
  CHECK(peakC.gammaDeg >= 45.0);
  CHECK(fluxInCRange(targets["paper-C"], 75.0, 105.0) > 1.5 * fluxInCRange(targets["paper-C"], 0.0, 30.0));
  std::filesystem::remove_all(dir);
}

TEST_CASE("the street light's target throws more light to the street side (C 90) than the house side") {
  auto dir = freshTempDir("assets");
  CGammaMatrix target = fastFarField("street-light", "target", dir);
  double street = fluxInCRange(target, 45.0, 135.0);
  double house = fluxInCRange(target, 225.0, 315.0);
  CAPTURE(street);
  CAPTURE(house);
  CHECK(street > 1.3 * house);
  CHECK(relativeError2(fastFarField("street-light", "start", dir), target) > 0.3);
  std::filesystem::remove_all(dir);
}

TEST_CASE("the project lamp's IES and EULUMDAT files agree") {
  auto lamps = sourceDir() / "assets/lamps";
  auto ies = nlohmann::json::parse(runReflector("info --json " + quoted(lamps / "project-downlight.ies")).output);
  auto ldt = nlohmann::json::parse(runReflector("info --json " + quoted(lamps / "project-downlight.ldt")).output);
  double iesFlux = ies["flux_lm"]["total"].get<double>();
  double ldtFlux = ldt["flux_lm"]["total"].get<double>();
  CAPTURE(iesFlux);
  CAPTURE(ldtFlux);
  CHECK(std::abs(iesFlux - ldtFlux) <= 0.005 * iesFlux);
  CHECK(std::abs(iesFlux - 1000.0) <= 5.0);
  // Most of the cap-down lamp's light goes up into the reflector.
  CHECK(ies["flux_lm"]["upward"].get<double>() > 0.5 * iesFlux);
}
