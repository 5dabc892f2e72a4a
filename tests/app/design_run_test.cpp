#include "app/design_run.h"

#include <doctest/doctest.h>

#include <algorithm>

#include "simulation/optical_set.h"

using namespace reflector;

namespace {
// The paper's rectangle with a 2 × 4 start doubling to 4 × 8, a mirror, a paraboloid target;
// traced with few rays so a two-stage run takes a few seconds.
Problem smallTracedProblem(const std::string& optimizer) {
  return parseProblem(R"({"name": "small", "border": {"type": "rectangle", "width_mm": 200, "depth_mm": 100},
    "case_height_mm": 60, "grid": {"nx": 2, "ny": 4, "max_nx": 4, "max_ny": 8}, "symmetry": "bilateral",
    "lamp": {"position_mm": [0, 0, 10]}, "material": {"type": "mirror", "reflectance": 0.9},
    "start": {"shape": "plane", "height_mm": 30},
    "target": {"shape": {"shape": "paraboloid", "focus_mm": [0, 0, 10], "focal_length_mm": 48}, "rays": 100000, "seed": 3},
    "target_grid": {"c_count": 16, "gamma_count": 13, "gamma_max_deg": 90},
    "simulation": {"method": "trace", "rays": 2000, "batches": 4},
    "optimizer": )" + optimizer + "}",
                      "small.json", ".");
}
}  // namespace

TEST_CASE("the fast stage runs only for two-stage traced runs") {
  Problem problem = smallTracedProblem(R"({"max_evaluations": 200})");
  DesignSettings settings = designSettingsFromProblem(problem);
  CHECK_FALSE(runFastStage(problem, settings).has_value());  // two_stage off
  settings.optimizer.twoStage = true;
  settings.method = SimulationMethod::Fast;
  CHECK_FALSE(runFastStage(problem, settings).has_value());  // nothing to do before a fast run
  CHECK_FALSE(settings.startLattice.has_value());
  // With a clock the fast stage gets a quarter and the traced stage what is left.
  settings.method = SimulationMethod::Trace;
  settings.optimizer.maxSeconds = 0.4;
  std::optional<FastStage> stage = runFastStage(problem, settings);
  REQUIRE(stage.has_value());
  CHECK(stage->snapshot.seconds <= 0.1 + 0.5);  // the designer's own clock (a pass cut at it is dropped)
  CHECK(settings.optimizer.maxSeconds == doctest::Approx(std::max(0.4 - stage->wallSeconds, 1e-3)));
  CHECK(settings.startLattice.has_value());
}

TEST_CASE("a two-stage run traces from the fast stage's design and is measured against the problem's start") {
  Problem problem = smallTracedProblem(
      R"({"algorithm": "continuation", "two_stage": true, "max_evaluations": 20000, "max_rays": 4000000, "rays": {"start": 2000, "max": 20000}})");
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.threads = 2;
  REQUIRE(settings.optimizer.twoStage);
  DesignSettings traced = settings;
  std::optional<FastStage> stage = runFastStage(problem, traced);
  REQUIRE(stage.has_value());
  INFO(stage->snapshot.finishReason);
  // The traced stage starts on the fast design's lattice and heights, plain (budgets by count here).
  REQUIRE(traced.startLattice.has_value());
  CHECK(traced.startLattice->nx() == 4);
  CHECK(traced.startHeights.size() == traced.startLattice->pointCount());
  CHECK(traced.startPlain);
  CHECK(traced.optimizer.maxSeconds == 0.0);  // unlimited stays unlimited
  CHECK(stage->bestErrorUsed < 0.7 * stage->snapshot.history.front().errorUsed);

  // The whole run: the traced designer's first entry is on the fast lattice with no smoothing,
  // and the initial error is the plane's, so the relative error shows both stages' work.
  DesignRun run = runMeasuredDesign(problem, settings);
  REQUIRE(run.fastStage.has_value());
  REQUIRE_FALSE(run.snapshot.history.empty());
  CHECK(run.snapshot.history.front().nx == 4);
  CHECK(run.snapshot.history.front().smoothingDeg == 0.0);
  const DesignMeasurement& m = run.measurement;
  CAPTURE(m.initial.errorUsed);
  CAPTURE(m.final.errorUsed);
  CHECK(m.final.errorUsed + 3.0 * m.final.bar < 0.5 * (m.initial.errorUsed - 3.0 * m.initial.bar));
}

TEST_CASE("a two-stage run keeps the fast design when it beats the traced stage's at the final accuracy") {
  // The designer's best after a few traced evaluations from the plane, against a start design
  // that is the target shape itself (the better one) or the 10 mm plane (the worse one).
  Problem problem = smallTracedProblem(R"({"max_evaluations": 30, "rays": {"start": 2000, "max": 40000}})");
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.threads = 2;
  CGammaMatrix target = targetDistribution(problem, targetGridFromProblem(problem), 2, SimulationMethod::Trace);
  Designer designer(problem, target, settings);
  designer.run();
  const Lattice lattice = problem.lattice(4, 8);
  std::vector<std::string> warnings;
  ReflectorSurface exact = surfaceFromShape(problem, problem.target.shape, {4, 8}, warnings);

  DesignSettings better = settings;
  better.startLattice = lattice;
  better.startHeights = exact.heights();
  DesignMeasurement kept = measureDesign(problem, target, designer, better);
  CHECK(kept.keptStart);
  CHECK(kept.lattice.nx() == 4);
  CHECK(kept.heights == exact.heights());
  DesignMeasurement plain = measureDesign(problem, target, designer, settings);  // no start design
  CHECK_FALSE(plain.keptStart);
  CHECK(kept.final.errorUsed < plain.final.errorUsed);
  CHECK(kept.initial.errorUsed == doctest::Approx(plain.initial.errorUsed));  // the same start, seed and rays

  DesignSettings worse = settings;
  worse.startLattice = lattice;
  worse.startHeights.assign(lattice.pointCount(), 0.0);
  for (std::size_t index : lattice.freeIndices()) worse.startHeights[index] = 10.0;
  DesignMeasurement notKept = measureDesign(problem, target, designer, worse);
  CHECK_FALSE(notKept.keptStart);
  CHECK(notKept.heights == plain.heights);
  CHECK(notKept.final.errorUsed == plain.final.errorUsed);
}
