#include "app/unseen_targets.h"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "geometry/resolution.h"
#include "geometry/symmetry_map.h"
#include "optimize/design.h"
#include "optimize/objective.h"
#include "simulation/optical_set.h"
#include "test_support.h"

using namespace reflector;
using namespace reflector::test;

namespace {

Problem parsed(const nlohmann::json& json, const std::filesystem::path& file) {
  return parseProblem(json.dump(), file, file.parent_path());
}

std::filesystem::path coarseA() { return sourceDir() / "assets" / "problems" / "coarse" / "paper-A.json"; }

}  // namespace

TEST_CASE("portableProblemJson makes the problem's file names absolute and can replace its finest lattice") {
  const std::filesystem::path measured = sourceDir() / "assets" / "problems" / "measured-lamp.json";
  const nlohmann::json json = portableProblemJson(measured, LatticeSize{4, 8});
  const std::filesystem::path lamp = json["lamp"]["distribution"].get<std::string>();
  CHECK(lamp.is_absolute());
  CHECK(std::filesystem::is_regular_file(lamp));
  CHECK(json["grid"]["max_nx"] == 4);
  CHECK(json["grid"]["max_ny"] == 8);
  // Parsed from another directory, the lamp is still found.
  auto dir = freshTempDir("unseen");
  const Problem problem = parsed(json, dir / "elsewhere.json");
  CHECK(targetLatticeSize(problem).nx == 4);
  CHECK(targetLatticeSize(problem).ny == 8);
  CHECK(problem.lamp.distributionFile == lamp);
  // Without a lattice the grid is the file's; an isotropic lamp stays isotropic.
  const nlohmann::json a = portableProblemJson(coarseA(), std::nullopt);
  CHECK(a["lamp"]["distribution"] == "isotropic");
  CHECK(a["grid"]["max_nx"] == 4);
  CHECK_THROWS_AS(portableProblemJson(dir / "missing.json", std::nullopt), InputError);
  std::filesystem::remove_all(dir);
}

TEST_CASE("an unseen target is the base reflector lowered and roughened per parameter, seeded, inside the case") {
  const Problem problem = parsed(portableProblemJson(coarseA(), std::nullopt), coarseA());
  std::vector<std::string> warnings;
  const ReflectorSurface base =
      surfaceFromShape(problem, unseenBaseShape(problem), targetLatticeSize(problem), warnings);
  const UnseenTarget one = makeUnseenTarget(problem, 1), again = makeUnseenTarget(problem, 1),
                     two = makeUnseenTarget(problem, 2);
  CHECK(one.heights == again.heights);
  CHECK(one.heights != two.heights);
  CHECK(one.lattice.nx() == 4);
  CHECK(one.lattice.ny() == 8);
  const ParameterMap map(one.lattice, problem.symmetry);
  for (const UnseenTarget* target : {&one, &two}) {
    CAPTURE(target->index);
    CHECK(target->lowerMm >= 4);
    CHECK(target->lowerMm <= 8);
    CHECK(target->bumpMm >= 4);
    CHECK(target->bumpMm <= 6);
    // Symmetric under the problem's symmetry (bilateral), so every height is a parameter's.
    const std::vector<double> symmetric = map.symmetrize(target->heights);
    double moved = 0;
    for (std::size_t i = 0; i < target->heights.size(); ++i) {
      CAPTURE(i);
      CHECK(target->heights[i] == doctest::Approx(symmetric[i]).epsilon(1e-12));
      if (!target->lattice.isFree(i)) continue;
      CHECK(target->heights[i] >= 0);
      CHECK(target->heights[i] <= problem.caseHeightMm);
      // Lowered by lowerMm give or take the bump, unless the clamp moved it.
      const double change = target->heights[i] - base.heights()[i];
      if (target->heights[i] > 0 && target->heights[i] < problem.caseHeightMm) {
        CHECK(std::abs(change + target->lowerMm) <= target->bumpMm + 1e-9);
      }
      moved = std::max(moved, std::abs(change + target->lowerMm));
    }
    CHECK(moved > 1.0);  // the bumps are there
  }
  CHECK_THROWS(makeUnseenTarget(problem, 0));
}

TEST_CASE("a target as manufactured moves each parameter by sigma times a seeded normal deviate, inside the case") {
  const Problem problem = parsed(portableProblemJson(coarseA(), std::nullopt), coarseA());
  const UnseenTarget target = makeUnseenTarget(problem, 1);
  const ParameterMap map(target.lattice, problem.symmetry);
  const LatticeSize own{4, 8};
  CHECK(manufacturedHeights(problem, target, 0.0, 1, own) == target.heights);
  CHECK(manufacturedHeights(problem, target, 0.5, 7, own) == manufacturedHeights(problem, target, 0.5, 7, own));
  CHECK(manufacturedHeights(problem, target, 0.5, 7, own) != manufacturedHeights(problem, target, 0.5, 8, own));
  // Over 200 draws of the 16 parameters the moves (where the clamp cannot act) have mean 0 and
  // RMS sigma (the standard error of the RMS about 1.5 % of it over the 2 000-odd moves).
  const double sigma = 0.5;
  double sum = 0, squares = 0;
  std::size_t count = 0;
  for (std::uint64_t draw = 1; draw <= 200; ++draw) {
    const std::vector<double> heights = manufacturedHeights(problem, target, sigma, draw, own);
    const std::vector<double> symmetric = map.symmetrize(heights);
    for (std::size_t c = 0; c < map.members().size(); ++c) {
      const std::size_t i = map.members()[c].front();
      for (std::size_t j : map.members()[c]) CHECK(heights[j] == doctest::Approx(symmetric[j]).epsilon(1e-12));
      CHECK(heights[i] >= 0);
      CHECK(heights[i] <= problem.caseHeightMm);
      if (target.heights[i] < 3.0 || target.heights[i] > problem.caseHeightMm - 3.0) continue;
      const double move = heights[i] - target.heights[i];
      sum += move;
      squares += move * move;
      ++count;
    }
  }
  REQUIRE(count >= 1000);
  const double mean = sum / static_cast<double>(count), rms = std::sqrt(squares / static_cast<double>(count));
  CHECK(std::abs(mean) < 4 * sigma / std::sqrt(static_cast<double>(count)));
  CHECK(std::abs(rms - sigma) < 0.05 * sigma);
  // The clamp keeps a large tolerance inside the case.
  for (double h : manufacturedHeights(problem, target, 40.0, 3, own)) {
    CHECK(h >= 0);
    CHECK(h <= problem.caseHeightMm);
  }
  CHECK_THROWS_AS(manufacturedHeights(problem, target, -0.1, 1, own), std::invalid_argument);
  CHECK_THROWS_AS(manufacturedHeights(problem, target, std::nan(""), 1, own), std::invalid_argument);
  CHECK_THROWS_AS(manufacturedHeights(problem, target, 0.5, 1, LatticeSize{8, 8}), std::invalid_argument);
}

TEST_CASE("a form error drawn on a coarser lattice is smooth where one drawn per parameter is a tooth at every point") {
  const Problem problem = parsed(portableProblemJson(coarseA(), LatticeSize{16, 32}), coarseA());
  const UnseenTarget target = makeUnseenTarget(problem, 1);
  REQUIRE(target.lattice.nx() == 16);
  const Lattice& lattice = target.lattice;
  // The mean square of the moves and of their steps between x-neighbours, over 20 draws, where
  // neither the target nor its copy touches the clamp.
  auto roughness = [&](LatticeSize deviations) {
    double squares = 0, steps = 0;
    std::size_t count = 0, stepCount = 0;
    for (std::uint64_t draw = 1; draw <= 20; ++draw) {
      const std::vector<double> heights = manufacturedHeights(problem, target, 0.5, draw, deviations);
      auto inside = [&](std::size_t i) {
        return lattice.isFree(i) && target.heights[i] > 3.0 && target.heights[i] < problem.caseHeightMm - 3.0 &&
               heights[i] > 0.0 && heights[i] < problem.caseHeightMm;
      };
      for (int l = 0; l < lattice.ny(); ++l) {
        for (int k = 0; k < lattice.nx(); ++k) {
          const std::size_t i = lattice.index(k, l);
          if (!inside(i)) continue;
          const double move = heights[i] - target.heights[i];
          squares += move * move;
          ++count;
          if (k + 1 < lattice.nx() && inside(lattice.index(k + 1, l))) {
            const double next = heights[lattice.index(k + 1, l)] - target.heights[lattice.index(k + 1, l)];
            steps += (next - move) * (next - move);
            ++stepCount;
          }
        }
      }
    }
    REQUIRE(count > 1000);
    REQUIRE(stepCount > 1000);
    return std::pair{std::sqrt(squares / static_cast<double>(count)), std::sqrt(steps / static_cast<double>(stepCount))};
  };
  const auto [toothRms, toothStep] = roughness({16, 32});
  const auto [formRms, formStep] = roughness({2, 4});
  CHECK(std::abs(toothRms - 0.5) < 0.05);
  CHECK(toothStep == doctest::Approx(0.5 * std::sqrt(2.0)).epsilon(0.1));  // independent neighbours (bilateral pairs aside)
  CHECK(formRms > 0.2);
  CHECK(formRms < 0.75);
  CHECK(formStep < 0.25 * toothStep);  // the same size of error, smooth
}

TEST_CASE("bumps drawn on a coarser lattice give a smooth reachable target where per-parameter bumps give a saw-tooth") {
  // The 64 × 64 circle: 33 profile knots 2.4 mm apart; bumps drawn on 8 × 8 (its 5 knots) and
  // interpolated.
  const std::filesystem::path circle = sourceDir() / "assets" / "problems" / "circle.json";
  const Problem problem = parsed(portableProblemJson(circle, std::nullopt), circle);
  UnseenRecipe smooth;
  smooth.bumpLattice = LatticeSize{8, 8};
  const UnseenTarget rough = makeUnseenTarget(problem, 1), gentle = makeUnseenTarget(problem, 1, smooth),
                     again = makeUnseenTarget(problem, 1, smooth);
  CHECK(gentle.heights == again.heights);
  CHECK(gentle.lowerMm == rough.lowerMm);  // the same draws first
  CHECK(gentle.bumpMm == rough.bumpMm);
  std::vector<std::string> warnings;
  const ReflectorSurface base = surfaceFromShape(problem, unseenBaseShape(problem), targetLatticeSize(problem), warnings);
  const ParameterMap map(rough.lattice, problem.symmetry, Vec2(0, 0));
  const std::vector<double> baseKnots = map.parametersFromHeights(map.symmetrize(base.heights()));
  // Σ |second difference| of the bump over knots the clamp left alone.
  auto roughness = [&](const UnseenTarget& target) {
    const std::vector<double> knots = map.parametersFromHeights(target.heights);
    std::vector<double> bump(knots.size());
    std::vector<bool> free(knots.size());
    for (std::size_t k = 0; k < knots.size(); ++k) {
      bump[k] = knots[k] - baseKnots[k] + target.lowerMm;
      free[k] = knots[k] > 1e-6 && knots[k] < problem.caseHeightMm - 1e-6;
      CHECK(knots[k] >= -1e-6);  // (read back from the heights: to rounding)
      CHECK(knots[k] <= problem.caseHeightMm + 1e-6);
    }
    double sum = 0;
    int counted = 0;
    for (std::size_t k = 1; k + 1 < knots.size(); ++k) {
      if (!free[k - 1] || !free[k] || !free[k + 1]) continue;
      sum += std::abs(bump[k + 1] - 2 * bump[k] + bump[k - 1]);
      ++counted;
    }
    CHECK(counted >= 10);
    return sum / counted;
  };
  const double roughKnots = roughness(rough), gentleKnots = roughness(gentle);
  CAPTURE(roughKnots);
  CAPTURE(gentleKnots);
  CHECK(roughKnots > 3.0);
  CHECK(gentleKnots < 0.2 * roughKnots);
}

TEST_CASE("an unseen target's problem file loads from its own directory and samples to the target's heights") {
  const std::filesystem::path measured = sourceDir() / "assets" / "problems" / "measured-lamp.json";
  const nlohmann::json base = portableProblemJson(measured, LatticeSize{4, 8});
  const Problem baseProblem = parsed(base, measured);
  const UnseenTarget target = makeUnseenTarget(baseProblem, 3);
  auto dir = freshTempDir("unseen");
  const std::filesystem::path path = writeUnseenProblem(base, baseProblem, target, dir, "t3");
  CHECK(path == dir / "t3.json");
  CHECK(std::filesystem::is_regular_file(dir / "t3.csv"));
  const Problem problem = loadProblem(path);
  CHECK(problem.name == "t3");
  CHECK(problem.target.rays == baseProblem.target.rays);
  CHECK(problem.target.seed == baseProblem.target.seed);
  CHECK(problem.lamp.distributionFile == baseProblem.lamp.distributionFile);
  std::vector<std::string> warnings;
  const ReflectorSurface surface =
      surfaceFromShape(problem, problem.target.shape, targetLatticeSize(problem), warnings);
  REQUIRE(surface.heights().size() == target.heights.size());
  for (std::size_t i = 0; i < target.heights.size(); ++i) {
    CAPTURE(i);
    CHECK(surface.heights()[i] == doctest::Approx(target.heights[i]).epsilon(1e-9));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("the fast path from a design to its target reflector ends at 0 and reads the search's own model") {
  const std::filesystem::path circle = sourceDir() / "assets" / "problems" / "circle.json";
  const nlohmann::json json = portableProblemJson(circle, LatticeSize{16, 16});
  const UnseenTarget target = makeUnseenTarget(parsed(json, circle), 1);
  // The target's own problem file, as `experiment unseen` writes it and `reflector design` reads it.
  const std::filesystem::path dir = freshTempDir("basin_path");
  const Problem problem = loadProblem(writeUnseenProblem(json, parsed(json, circle), target, dir, "target-1"));
  // The design: another target on a coarser lattice, resampled onto the target's.
  const Problem coarse = parsed(portableProblemJson(circle, LatticeSize{8, 8}), circle);
  const UnseenTarget start = makeUnseenTarget(coarse, 2);
  const BasinPath path = basinPath(problem, target, start.lattice, start.heights, 4);
  REQUIRE(path.errors.size() == 5);
  // Its start is the design's error as `reflector design --method fast` measures it: the fast
  // evaluator against the fast far field of the target reflector.
  const CGammaMatrix fastTarget = targetDistribution(problem, targetGridFromProblem(problem), 0, SimulationMethod::Fast);
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.method = SimulationMethod::Fast;
  const Lamp lamp = lampFromProblem(problem);
  Evaluator evaluator(lamp, materialFromProblem(problem), fastTarget, problem.caseHeightMm,
                      designEvaluatorOptions(problem, settings, lamp));
  evaluator.setLattice(target.lattice);
  std::vector<double> design = resampleHeights(start.lattice, start.heights, target.lattice);
  for (std::size_t i = 0; i < design.size(); ++i) {
    if (target.lattice.isFree(i)) design[i] = std::clamp(design[i], 0.0, problem.caseHeightMm);
  }
  const Evaluation atDesign = evaluator.evaluateHeights(design, 0, 1);
  CHECK(atDesign.penalty == 0.0);
  CAPTURE(atDesign.error2);
  CHECK(path.errors.front() == doctest::Approx(atDesign.errorUsed).epsilon(1e-9));
  std::vector<double> half(design.size());
  for (std::size_t i = 0; i < half.size(); ++i) half[i] = 0.5 * (design[i] + target.heights[i]);
  CHECK(path.errors[2] == doctest::Approx(evaluator.evaluateHeights(half, 0, 1).errorUsed).epsilon(1e-9));
  CHECK(path.errors.front() > 10.0);
  CHECK(path.errors.back() < 1e-6 * path.errors.front());
  CHECK(path.peak() >= path.errors.front());
  CHECK(path.rise() == doctest::Approx(path.peak() / path.errors.front() - 1.0));
  CHECK_THROWS_AS(basinPath(problem, target, start.lattice, start.heights, 0), std::invalid_argument);
  CHECK_THROWS_AS(basinPath(problem, target, target.lattice, start.heights), std::invalid_argument);
  std::filesystem::remove_all(dir);
}

TEST_CASE("on the fast path a design near its saw-tooth target falls all the way and another saw-tooth lies behind a barrier") {
  // The 64 × 64 circle with bounces: saw-tooth targets (a bump per profile knot, 2.4 mm apart).
  const std::filesystem::path circle = sourceDir() / "assets" / "problems" / "circle.json";
  nlohmann::json json = portableProblemJson(circle, std::nullopt);
  json["simulation"]["fast_bounces"] = 4;
  const Problem problem = parsed(json, circle);
  const UnseenTarget target = makeUnseenTarget(problem, 1), other = makeUnseenTarget(problem, 2);
  std::vector<double> near = target.heights;
  for (std::size_t i = 0; i < near.size(); ++i) {
    if (target.lattice.isFree(i)) near[i] = std::min(near[i] + 0.3, problem.caseHeightMm);
  }
  const BasinPath close = basinPath(problem, target, target.lattice, near);
  const BasinPath far = basinPath(problem, target, other.lattice, other.heights);
  auto text = [](const BasinPath& path) {
    std::string t;
    for (double e : path.errors) t += std::to_string(e) + " ";
    return t;
  };
  MESSAGE("near: ", text(close));
  MESSAGE("other: ", text(far));
  // 0.3 mm above the target: the path never rises above the design's error (it wiggles on the
  // way down: measured 12.1, 10.8, 10.0, 8.6, 8.0, 7.6, 8.0, 7.6, 6.5, 2.4, 0).
  CHECK(close.rise() == 0.0);
  CHECK(close.errors[5] < close.errors.front());
  // Another target's saw-tooth (measured 116.5, rising to 152.2 at t = 0.4).
  CHECK(far.rise() > kBasinBarrierRise);
}
