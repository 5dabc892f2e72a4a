#include "optimize/objective.h"

#include <doctest/doctest.h>

#include <cmath>
#include <functional>

#include "core/error.h"
#include "geometry/slope_limit.h"
#include "photometry/smoothing.h"
#include "test_problem.h"
#include "trace/fast_method.h"

using namespace reflector;

TEST_CASE("Error_used is zero at the target's own parameters and grows with the penalty outside the case") {
  Problem problem = test::smallProblem();
  const std::vector<double> known{36, 28, 33, 25};
  CGammaMatrix target = test::farFieldOfParameters(problem, known);
  Lattice lattice = problem.lattice();
  ParameterMap map(lattice, problem.symmetry);
  Evaluator evaluator(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm);
  evaluator.setLattice(lattice);
  Evaluation exact = evaluator.evaluateHeights(map.heightsFromParameters(known), 0, 1);
  CHECK(exact.errorUsed == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(exact.bar == 0.0);
  Evaluation moved = evaluator.evaluateHeights(map.heightsFromParameters({40, 28, 33, 25}), 0, 1);
  CHECK(moved.penalty == 0.0);
  // Error_2 by hand, √(Σ ω_k (I_k − T_k)²) over the target's cells: the 0 above is the same
  // evaluator's determinism, this is the formula.
  REQUIRE(moved.farField.values.size() == target.values.size());
  const std::vector<double> omega = cellSolidAngles(target);
  double sum = 0.0;
  for (std::size_t k = 0; k < omega.size(); ++k) {
    sum += omega[k] * (moved.farField.values[k] - target.values[k]) * (moved.farField.values[k] - target.values[k]);
  }
  CHECK(sum > 0.0);
  CHECK(moved.error2 == doctest::Approx(std::sqrt(sum)).epsilon(1e-12));
  CHECK(moved.errorUsed == moved.error2);
  // 1 mm above the case on one class of two points: A·2·1² = 2e6 on top of Error_2.
  Evaluation above = evaluator.evaluateHeights(map.heightsFromParameters({61, 28, 33, 25}), 0, 1);
  CHECK(above.penalty == doctest::Approx(2e6));
  CHECK(above.errorUsed == doctest::Approx(above.error2 + 2e6));
  CHECK(evaluator.evaluations() == 3);
}

TEST_CASE("under a slope limit the evaluator simulates the surface limitSlopes makes of the heights") {
  Problem problem = test::smallProblem();
  const CGammaMatrix target = test::farFieldOfParameters(problem, {36, 28, 33, 25});
  const Lattice lattice = problem.lattice();
  ParameterMap map(lattice, problem.symmetry);
  const std::vector<double> heights = map.heightsFromParameters({55, 5, 50, 2});  // walls between the classes
  const ReflectorSurface surface(lattice);
  REQUIRE(steepestFaceDeg(surface, heights) > 40.0);
  const std::vector<double> limited = limitSlopes(surface, heights, 30.0);
  REQUIRE(limited != heights);
  Evaluator free(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm);
  free.setLattice(lattice);
  EvaluatorOptions options;
  options.maxSlopeDeg = 30.0;
  Evaluator bounded(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm, options);
  bounded.setLattice(lattice);
  const Evaluation ofLimited = free.evaluateHeights(limited, 0, 1), underLimit = bounded.evaluateHeights(heights, 0, 1);
  CHECK(underLimit.errorUsed == doctest::Approx(ofLimited.errorUsed).epsilon(1e-12));
  CHECK(underLimit.farField.values == ofLimited.farField.values);
  CHECK(free.evaluateHeights(heights, 0, 1).errorUsed != doctest::Approx(underLimit.errorUsed).epsilon(1e-6));
}

TEST_CASE("the traced objective has a bar from its batches, and a seed repeats exactly (common random numbers)") {
  Problem problem = test::smallProblem();
  CGammaMatrix target = test::farFieldOfParameters(problem, {36, 28, 33, 25});
  Lattice lattice = problem.lattice();
  ParameterMap map(lattice, problem.symmetry);
  EvaluatorOptions options;
  options.method = SimulationMethod::Trace;
  options.batches = 8;
  options.threads = 2;
  Evaluator evaluator(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm, options);
  evaluator.setLattice(lattice);
  std::vector<double> heights = map.heightsFromParameters({30, 30, 30, 30});
  Evaluation a = evaluator.evaluateHeights(heights, 20000, 5);
  Evaluation b = evaluator.evaluateHeights(heights, 20000, 5);
  Evaluation c = evaluator.evaluateHeights(heights, 20000, 6);
  CHECK(a.bar > 0.0);
  CHECK(a.errorUsed == b.errorUsed);
  CHECK(a.errorUsed != c.errorUsed);
  // Two independent estimates agree within their bars (5 standard errors of the difference).
  CHECK(std::abs(a.errorUsed - c.errorUsed) < 5.0 * std::hypot(a.bar, c.bar));
  CHECK(evaluator.raysTraced() == 60000);
}

TEST_CASE("the fast evaluator gives what a fresh simulation of the same surface gives, direct light included") {
  // Regression: the evaluator's simulator was built on the flat z = 0 surface of a fresh
  // lattice, above the lamp, and kept that surface's direct light (none downwards) for every
  // candidate.
  Problem problem = test::smallProblem();
  Lattice lattice = problem.lattice();
  ParameterMap map(lattice, problem.symmetry);
  const CGammaMatrix grid = targetGridFromProblem(problem);
  Evaluator evaluator(lampFromProblem(problem), materialFromProblem(problem), grid, problem.caseHeightMm);
  evaluator.setLattice(lattice);
  for (const std::vector<double>& parameters : {std::vector<double>{36, 28, 33, 25}, std::vector<double>{12, 50, 8, 44}}) {
    const std::vector<double> heights = map.heightsFromParameters(parameters);
    const Evaluation evaluation = evaluator.evaluateHeights(heights, 0, 1);
    ReflectorSurface surface(lattice);
    surface.setHeights(heights);
    const FastResult fresh = fastFarField(meshView(surface.mesh()), lampFromProblem(problem),
                                          fastReflectance(materialFromProblem(problem)), grid);
    CHECK(evaluation.farField.values == fresh.farField.values);
    CHECK(fresh.directFlux > 300.0);  // the opening lets the lower hemisphere's light out
  }
}

namespace {
// A live fast evaluator on the small problem's 4 × 8 lattice, and fresh simulations beside it.
struct LiveEvaluator {
  Problem problem = test::smallProblem("", 4, 8);
  Lattice lattice = problem.lattice(4, 8);
  ParameterMap map{lattice, problem.symmetry};
  CGammaMatrix grid = targetGridFromProblem(problem);
  Evaluator evaluator{lampFromProblem(problem), materialFromProblem(problem), grid, problem.caseHeightMm};
  LiveEvaluator() { evaluator.setLattice(lattice); }
  // Symmetric heights from height(x, y) at the free points.
  std::vector<double> heights(const std::function<double(Vec2)>& height) const {
    std::vector<double> h(lattice.pointCount(), 0.0);
    for (std::size_t index : lattice.freeIndices()) h[index] = height(lattice.point(index));
    return map.symmetrize(h);
  }
  // A fresh fast simulation of those heights with options.
  std::vector<double> fresh(const std::vector<double>& heights, const FastOptions& options) const {
    ReflectorSurface surface(lattice);
    surface.setHeights(heights);
    return fastFarField(meshView(surface.mesh()), lampFromProblem(problem), fastReflectance(materialFromProblem(problem)),
                        grid, options)
        .farField.values;
  }
};
}  // namespace

TEST_CASE("the fast split can be changed on a live evaluator: a fresh simulation with that split, and back exactly") {
  LiveEvaluator live;
  Evaluator& evaluator = live.evaluator;
  const std::vector<double> heights = live.heights([](Vec2 p) { return 50.0 - 0.002 * glm::dot(p, p); });
  const Evaluation before = evaluator.evaluateHeights(heights, 0, 1);
  REQUIRE(evaluator.fastOptions().subdivision == 3);
  evaluator.setFastSplit(3, 2.0);  // adaptive: most triangles unsplit
  const Evaluation adaptive = evaluator.evaluateHeights(heights, 0, 1);
  CHECK(adaptive.farField.values == live.fresh(heights, FastOptions{.footprintCells = 2.0}));
  CHECK(adaptive.farField.values != before.farField.values);
  evaluator.setFastSplit(3, 0.0);
  CHECK(evaluator.evaluateHeights(heights, 0, 1).farField.values == before.farField.values);
  CHECK_THROWS_AS(evaluator.setFastSplit(0, 0.0), std::invalid_argument);
  CHECK_THROWS_AS(evaluator.setFastSplit(3, -1.0), std::invalid_argument);
}

TEST_CASE("the fast bounces can be changed on a live evaluator: a fresh simulation with them, and back exactly") {
  LiveEvaluator live;
  Evaluator& evaluator = live.evaluator;
  // Deep ridges across x: light reflected off one flank meets the next.
  const std::vector<double> heights = live.heights([](Vec2 p) { return 30.0 + 25.0 * std::abs(std::sin(p.x / 15.0)); });
  const Evaluation paper = evaluator.evaluateHeights(heights, 0, 1);
  REQUIRE(evaluator.fastOptions().bounces == 0);
  evaluator.setFastBounces(3);
  CHECK(evaluator.fastOptions().bounces == 3);
  const Evaluation followed = evaluator.evaluateHeights(heights, 0, 1);
  CHECK(followed.farField.values == live.fresh(heights, FastOptions{.bounces = 3}));
  CHECK(followed.farField.values != paper.farField.values);
  evaluator.setFastBounces(0);
  CHECK(evaluator.evaluateHeights(heights, 0, 1).farField.values == paper.farField.values);
  CHECK_THROWS_AS(evaluator.setFastBounces(-1), std::invalid_argument);
}

TEST_CASE("the fast pole disc can be switched on a live evaluator: a fresh simulation with it, and back exactly") {
  LiveEvaluator live;
  Evaluator& evaluator = live.evaluator;
  // A dish that sends much of its light to the nadir, where the pole disc deposits it.
  const std::vector<double> heights = live.heights([](Vec2 p) { return 50.0 - 0.002 * glm::dot(p, p); });
  const Evaluation plain = evaluator.evaluateHeights(heights, 0, 1);
  REQUIRE_FALSE(evaluator.fastOptions().poleDisc);
  evaluator.setFastPoleDisc(true);
  CHECK(evaluator.fastOptions().poleDisc);
  const Evaluation disc = evaluator.evaluateHeights(heights, 0, 1);
  CHECK(disc.farField.values == live.fresh(heights, FastOptions{.poleDisc = true}));
  CHECK(disc.farField.values != plain.farField.values);
  evaluator.setFastPoleDisc(false);
  CHECK(evaluator.evaluateHeights(heights, 0, 1).farField.values == plain.farField.values);
}

TEST_CASE("a smoothing the schedule returns to is the one it had: the kept smoothers give what fresh ones give") {
  Problem problem = test::smallProblem();
  CGammaMatrix target = test::farFieldOfParameters(problem, {36, 28, 33, 25});
  Lattice lattice = problem.lattice();
  ParameterMap map(lattice, problem.symmetry);
  const std::vector<double> moved = map.heightsFromParameters({44, 20, 33, 25});
  // What an evaluator that never smoothed at another σ gives at sigma.
  auto fresh = [&](double sigma) {
    Evaluator evaluator(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm);
    evaluator.setLattice(lattice);
    evaluator.setSmoothing(sigma);
    return evaluator.evaluateHeights(moved, 0, 1);
  };
  Evaluator evaluator(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm);
  evaluator.setLattice(lattice);
  // Two schedules in a row, as two hops run them, and a σ out of order.
  for (double sigma : {20.0, 10.0, 5.0, 0.0, 20.0, 10.0, 5.0, 0.0, 10.0}) {
    CAPTURE(sigma);
    evaluator.setSmoothing(sigma);
    CHECK(evaluator.smoothingDeg() == sigma);
    const Evaluation e = evaluator.evaluateHeights(moved, 0, 1);
    const Evaluation f = fresh(sigma);
    CHECK(e.errorUsed == f.errorUsed);
    CHECK(e.searchFarField.values == f.searchFarField.values);
    const CGammaMatrix expected = AngularSmoother(evaluator.target(), sigma).apply(evaluator.target());
    CHECK(evaluator.searchTarget().values == expected.values);
  }
  // A bad σ is refused, naming the key, and the smoothing stays as it was.
  CHECK_THROWS_AS(evaluator.setSmoothing(-1.0), InputError);
  CHECK(evaluator.smoothingDeg() == 10.0);
  CHECK(evaluator.evaluateHeights(moved, 0, 1).errorUsed == fresh(10.0).errorUsed);
}

TEST_CASE("with smoothing the optimized error is the smoothed one and the raw one is kept beside it") {
  Problem problem = test::smallProblem();
  const std::vector<double> known{36, 28, 33, 25};
  CGammaMatrix target = test::farFieldOfParameters(problem, known);
  Lattice lattice = problem.lattice();
  ParameterMap map(lattice, problem.symmetry);
  Evaluator evaluator(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm);
  evaluator.setLattice(lattice);
  const std::vector<double> moved = map.heightsFromParameters({44, 20, 33, 25});
  const Evaluation plain = evaluator.evaluateHeights(moved, 0, 1);
  CHECK(plain.errorUsed == plain.rawErrorUsed);
  evaluator.setSmoothing(15.0);
  CHECK(evaluator.smoothingDeg() == 15.0);
  const Evaluation smoothed = evaluator.evaluateHeights(moved, 0, 1);
  CHECK(smoothed.rawErrorUsed == plain.rawErrorUsed);
  CHECK(smoothed.farField.values == plain.farField.values);  // the far field handed out is never smoothed
  CHECK(smoothed.errorUsed > 0.0);
  CHECK(smoothed.errorUsed < 0.9 * plain.errorUsed);  // smoothing removes the fine differences
  // Still zero at the target.
  CHECK(evaluator.evaluateHeights(map.heightsFromParameters(known), 0, 1).errorUsed == doctest::Approx(0.0).epsilon(1e-12));
  // Traced: the smoothed error has its own batch-means bar.
  EvaluatorOptions options;
  options.method = SimulationMethod::Trace;
  options.batches = 8;
  options.threads = 1;
  Evaluator traced(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm, options);
  traced.setLattice(lattice);
  traced.setSmoothing(15.0);
  const Evaluation t = traced.evaluateHeights(moved, 40000, 3);
  CHECK(t.bar > 0.0);
  CHECK(t.rawBar > 0.0);
  CHECK(t.bar < t.rawBar);  // averaging over neighbouring cells lowers the noise
  // The far field, raw error and raw bar handed out are the unsmoothed ones: exactly what a
  // traced evaluator without smoothing gives at the same seed and rays (the trace repeats).
  Evaluator tracedPlain(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm, options);
  tracedPlain.setLattice(lattice);
  const Evaluation p = tracedPlain.evaluateHeights(moved, 40000, 3);
  CHECK(p.searchFarField.values.empty());
  CHECK(t.farField.values == p.farField.values);
  CHECK(t.searchFarField.values != p.farField.values);
  CHECK(t.error2 == p.error2);
  CHECK(t.rawErrorUsed == p.errorUsed);
  CHECK(t.rawBar == p.bar);
  CHECK(t.errorUsed != doctest::Approx(p.errorUsed).epsilon(1e-3));  // and the optimized error is the smoothed one
}
