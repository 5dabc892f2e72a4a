#include "optimize/conic_start.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "geometry/shapes.h"
#include "test_problem.h"

using namespace reflector;

namespace {
constexpr double kCase = 60.0;

// The 200 × 100 mm rectangle of the test problems on a 4 × 8 lattice; lamp axis at the origin.
Lattice rectangleLattice(int nx = 4, int ny = 8) { return test::smallProblem().lattice(nx, ny); }

void checkAgainstShape(const Lattice& lattice, const std::vector<double>& heights, const ShapeSpec& shape) {
  for (std::size_t index : lattice.freeIndices()) {
    CAPTURE(index);
    const double expected = std::clamp(shapeHeight(shape, lattice.point(index)), 0.0, kCase);
    CHECK(heights[index] == doctest::Approx(expected).epsilon(1e-9).scale(1.0));
  }
}

struct Fixture {
  Problem problem;
  Lattice lattice;
  ParameterMap map;
  Evaluator evaluator;
  double startError;
  Fixture(const ShapeSpec& target, const std::string& optimizer = "")
      : problem(test::smallProblem(optimizer, 4, 8)),
        lattice(problem.lattice(4, 8)),
        map(lattice, problem.symmetry),
        evaluator(lampFromProblem(problem), materialFromProblem(problem), test::farFieldOfShape(problem, target, {4, 8}),
                  problem.caseHeightMm, fastOptions()) {
    evaluator.setLattice(lattice);
    startError = evaluator.evaluateHeights(map.symmetrize(std::vector<double>(lattice.pointCount(), 30.0)), 0, 1).rawErrorUsed;
  }
  static EvaluatorOptions fastOptions() {
    EvaluatorOptions options;
    options.method = SimulationMethod::Fast;
    options.threads = 1;
    return options;
  }
  std::unique_ptr<Evaluator> another() const {
    auto copy = std::make_unique<Evaluator>(lampFromProblem(problem), materialFromProblem(problem), evaluator.target(),
                                            problem.caseHeightMm, fastOptions());
    return copy;
  }
};

}  // namespace

TEST_CASE("the biconic holds ellipsoids, paraboloids and troughs exactly") {
  const Lattice lattice = rectangleLattice(16, 32);
  const double w = 100, d = 50;  // the rectangle's half-width and half-depth
  SUBCASE("an ellipsoid with axes a, b, c: c_x = c/a², c_y = c/b², 1 + k = a²/c², b²/c²") {
    const double a = 100, b = 50, c = 58;
    ShapeSpec ellipsoid;
    ellipsoid.kind = ShapeKind::Ellipsoid;
    ellipsoid.semiAxesMm = Vec3(a, b, c);
    Biconic surface{c, c / (a * a) * w * w, c / (b * b) * d * d, a * a / (c * c) - 1, b * b / (c * c) - 1, 0, 0};
    checkAgainstShape(lattice, biconicHeights(lattice, surface, Vec2(0, 0), kCase), ellipsoid);
  }
  SUBCASE("a paraboloid: k = -1, c = 1 / (2 f), its focus f below the vertex") {
    const double f = 48, z0 = 58;
    ShapeSpec paraboloid;
    paraboloid.kind = ShapeKind::Paraboloid;
    paraboloid.focusMm = Vec3(0, 0, z0 - f);
    paraboloid.focalLengthMm = f;
    Biconic surface{z0, w * w / (2 * f), d * d / (2 * f), -1, -1, 0, 0};
    checkAgainstShape(lattice, biconicHeights(lattice, surface, Vec2(0, 0), kCase), paraboloid);
  }
  SUBCASE("a trough: no curvature along its axis, a circle (k = 0) across it") {
    Biconic surface{60, 0, d * d / 100, 0, 0, 0, 0};
    checkAgainstShape(lattice, biconicHeights(lattice, surface, Vec2(0, 0), kCase), test::paperBTrough());
  }
  SUBCASE("the vertex sits above the lamp, shifted by the offsets; heights stay in the case") {
    Biconic surface{70, 40, 10, -1, -1, 0, 0};
    Biconic shifted = surface;
    shifted.vertexXMm = 25;
    const std::vector<double> atLamp = biconicHeights(lattice, surface, Vec2(-25, 0), kCase);
    const std::vector<double> offset = biconicHeights(lattice, shifted, Vec2(-50, 0), kCase);
    for (std::size_t index : lattice.freeIndices()) {
      CHECK(offset[index] == doctest::Approx(atLamp[index]));
      CHECK(atLamp[index] >= 0.0);
      CHECK(atLamp[index] <= kCase);
    }
    CHECK(*std::max_element(atLamp.begin(), atLamp.end()) == kCase);  // the 70 mm vertex is clamped
  }
}

TEST_CASE("a closed biconic meets z = 0 at the border's half-extents; t = 0 is the ellipsoid through it") {
  const Vec2 extents(100, 50);
  ShapeSpec ellipsoid;
  ellipsoid.kind = ShapeKind::Ellipsoid;
  ellipsoid.semiAxesMm = Vec3(100, 50, 58);
  const Lattice lattice = rectangleLattice(16, 32);
  checkAgainstShape(lattice, biconicHeights(lattice, closedBiconic(58, 0, 0, extents), Vec2(0, 0), kCase), ellipsoid);
  // z(x, 0) and z(0, y) of the biconic formula (conic_start.h), unclamped.
  auto heightAlongX = [](const Biconic& s, double x, double w) {
    const double c = s.sagXMm / (w * w);
    return s.vertexHeightMm - c * x * x / (1.0 + std::sqrt(std::max(0.0, 1.0 - (1.0 + s.conicX) * c * c * x * x)));
  };
  auto heightAlongY = [](const Biconic& s, double y, double d) {
    const double c = s.sagYMm / (d * d);
    return s.vertexHeightMm - c * y * y / (1.0 + std::sqrt(std::max(0.0, 1.0 - (1.0 + s.conicY) * c * c * y * y)));
  };
  for (double z0 : {20.0, 45.0}) {
    for (double t : {-1.5, -0.5, 0.0, 0.3, 1.0, 2.0}) {
      CAPTURE(z0);
      CAPTURE(t);
      const Biconic closed = closedBiconic(z0, t, 0.5 * t, extents);
      CHECK(closed.sagXMm == doctest::Approx(z0 * (1 + std::abs(t))));
      // (At t = 0 the wall is vertical there: the root of a rounded 0 costs up to ~1e-6 mm.)
      CHECK(std::abs(heightAlongX(closed, 100.0, 100.0)) < 1e-5);
      CHECK(std::abs(heightAlongY(closed, 50.0, 50.0)) < 1e-5);
      CHECK(heightAlongX(closed, 60.0, 100.0) > 0.0);  // inside, above the border's plane
      CHECK(heightAlongY(closed, 30.0, 50.0) > 0.0);
    }
  }
  CHECK(closedBiconic(45, 1.0, -1.0, extents).conicX == doctest::Approx(-1.0));  // the paraboloid through the border
  CHECK(closedBiconic(45, 1.0, -1.0, extents).conicY == doctest::Approx(-1.0));
}

TEST_CASE("the closed runs find an ellipsoid that closes on the border") {
  ShapeSpec ellipsoid;
  ellipsoid.kind = ShapeKind::Ellipsoid;
  ellipsoid.semiAxesMm = Vec3(100, 50, 58);
  Fixture fixture(ellipsoid);
  ConicStartOptions options;
  options.caseHeightMm = kCase;
  options.starts = 2;
  options.finalists = 1;
  options.evaluationsPerStage = 200;
  options.closedEvaluationsPerStage = 300;
  ConicStartResult result = conicStart(fixture.evaluator, fixture.map, options);
  INFO("relative " << result.evaluation.rawErrorUsed / fixture.startError);
  CHECK(result.closed);
  CHECK(result.evaluation.rawErrorUsed < 1e-3 * fixture.startError);
  CHECK(result.surface.vertexHeightMm == doctest::Approx(58).epsilon(0.01));
  CHECK(fixture.evaluator.evaluateHeights(result.heights, 0, 1).rawErrorUsed == doctest::Approx(result.evaluation.rawErrorUsed));
  // Skipped when the finals are good enough, and off: the search stays among the general biconics.
  Fixture enough(ellipsoid);
  options.goodEnough = 1e30;
  const ConicStartResult skipped = conicStart(enough.evaluator, enough.map, options);
  CHECK_FALSE(skipped.closed);
  CHECK(skipped.evaluations < result.evaluations);
  Fixture without(ellipsoid);
  options.goodEnough = 0.0;
  options.closedRuns = 0;
  const ConicStartResult off = conicStart(without.evaluator, without.map, options);
  CHECK_FALSE(off.closed);
  CHECK(off.evaluations == skipped.evaluations);
}

TEST_CASE("the conic start finds a trough target from its grid and CMA-ES runs") {
  Fixture fixture(test::paperBTrough());
  ConicStartOptions options;  // the defaults: 6 runs of 5 stages × 2500 evaluations
  options.caseHeightMm = kCase;
  ConicStartResult result = conicStart(fixture.evaluator, fixture.map, options);
  INFO("relative " << result.evaluation.rawErrorUsed / fixture.startError << " after " << result.evaluations);
  CHECK(result.gridSize == 900u);
  CHECK(result.evaluation.rawErrorUsed <= 1e-3 * fixture.startError);
  CHECK(result.startsRun >= 1u);
  CHECK(std::abs(result.surface.sagXMm) < 0.5);  // no curvature along the trough
  CHECK(result.surface.vertexHeightMm == doctest::Approx(60).epsilon(0.01));
  CHECK(fixture.evaluator.smoothingDeg() == 0.0);
  CHECK(fixture.evaluator.evaluations() == result.evaluations + 1);  // + the fixture's start
  // The lattice the search ran on reproduces the result's heights.
  CHECK(fixture.evaluator.evaluateHeights(result.heights, 0, 1).rawErrorUsed ==
        doctest::Approx(result.evaluation.rawErrorUsed));
}

TEST_CASE("conic start runs in parallel give the serial result, within the evaluation budget") {
  const ShapeSpec paraboloid = test::paraboloid48();
  ConicStartOptions options;
  options.caseHeightMm = kCase;
  options.starts = 2;
  options.evaluationsPerStage = 200;
  Fixture serial(paraboloid), parallel(paraboloid);
  std::vector<ConicProgress> reported;
  options.progress = [&](const ConicProgress& progress) { reported.push_back(progress); };
  ConicStartResult a = conicStart(serial.evaluator, serial.map, options);
  options.progress = {};
  // Progress: the grid, each heat (one at a time here), the finals, the closed runs; each
  // phase's best never rises.
  REQUIRE(reported.size() == 1u + 2u + 2u + 2u);
  CHECK(std::string(reported[0].phase) == "grid");
  CHECK(reported[0].done == 900u);
  CHECK(reported[0].smoothingDeg == 20.0);
  CHECK(reported[0].nx == 4);
  CHECK(std::string(reported[2].phase) == "heats");
  CHECK(reported[2].done == 2u);
  CHECK(reported[2].best <= reported[1].best);
  CHECK(std::string(reported[4].phase) == "finals");
  CHECK(reported[4].total == 2u);
  CHECK(reported[4].smoothingDeg == 0.0);
  CHECK(std::string(reported[6].phase) == "closed");
  CHECK(reported[6].total == 2u);
  CHECK(reported[6].best <= reported[5].best);
  CHECK(std::min(reported[4].best, reported[6].best) == doctest::Approx(a.evaluation.errorUsed));
  options.parallel = 2;
  ConicStartResult b = conicStart(parallel.evaluator, parallel.map, options, {}, [&] { return parallel.another(); });
  CHECK(a.evaluations == b.evaluations);
  CHECK(a.evaluation.rawErrorUsed == b.evaluation.rawErrorUsed);
  CHECK(a.heights == b.heights);
  CHECK(parallel.evaluator.evaluations() == serial.evaluator.evaluations());  // the helper's are added
  CHECK(a.startsRun == 2u);

  // A budget: the grid is cut there and no run starts; the plain evaluation of its best fits in
  // the budget too (it came on top: 301 of 300).
  Fixture budgeted(paraboloid);
  options.maxEvaluations = 300;
  const std::uint64_t before = budgeted.evaluator.evaluations();
  ConicStartResult cut = conicStart(budgeted.evaluator, budgeted.map, options, {}, [&] { return budgeted.another(); });
  CHECK(cut.gridSize == 299u);
  CHECK(cut.startsRun == 0u);
  CHECK(cut.evaluations == 300u);
  CHECK(budgeted.evaluator.evaluations() - before == 300u);
  CHECK_FALSE(cut.stopped);
  // A stop request is honoured at once.
  Fixture stopped(paraboloid);
  ConicStartResult none = conicStart(stopped.evaluator, stopped.map, options, [] { return true; });
  CHECK(none.stopped);
  CHECK(none.gridSize == 0u);
}

TEST_CASE("a conic start resumed from what a cut one did ends as the uninterrupted one: heights, error, evaluations") {
  const ShapeSpec paraboloid = test::paraboloid48();
  ConicStartOptions options;
  options.caseHeightMm = kCase;
  options.starts = 3;
  options.finalists = 2;
  options.evaluationsPerStage = 150;
  options.closedEvaluationsPerStage = 60;
  Fixture whole(paraboloid);
  std::vector<ConicStartState> states;
  options.phaseDone = [&](const ConicStartState& state) { states.push_back(state); };
  const std::uint64_t wholeBefore = whole.evaluator.evaluations();
  const ConicStartResult a = conicStart(whole.evaluator, whole.map, options);
  const std::uint64_t wholeSpent = whole.evaluator.evaluations() - wholeBefore;
  options.phaseDone = {};
  REQUIRE_FALSE(a.stopped);
  // The grid, three heats and two finals one at a time, the closed grid and its two runs.
  REQUIRE(states.size() == 1u + 3u + 2u + 1u + 2u);
  CHECK(states[0].gridDone);
  CHECK(states[0].gridSize == 900u);
  CHECK(states[0].gridBest.size() == 4u);
  CHECK(states[0].heats.empty());
  CHECK(states[3].heats.size() == 3u);
  CHECK(states[5].finals.size() == 2u);
  CHECK(states[6].closedGridDone);
  CHECK(states[6].closedGridBest.size() == 2u);
  CHECK(states[8].closedRuns.size() == 2u);
  for (std::size_t k = 0; k < states.size(); ++k) {
    CAPTURE(k);
    for (int parallel : {1, 2}) {
      CAPTURE(parallel);
      Fixture again(paraboloid);
      ConicStartOptions resumed = options;
      resumed.resume = &states[k];
      resumed.parallel = parallel;
      const std::uint64_t before = again.evaluator.evaluations();
      const ConicStartResult b = conicStart(again.evaluator, again.map, resumed, {}, [&] { return again.another(); });
      CHECK(b.heights == a.heights);
      CHECK(b.evaluation.rawErrorUsed == a.evaluation.rawErrorUsed);
      CHECK(b.evaluation.farField.values == a.evaluation.farField.values);
      CHECK(b.evaluations == a.evaluations);
      CHECK(again.evaluator.evaluations() - before == wholeSpent);
      CHECK(b.closed == a.closed);
      CHECK(b.gridSize == a.gridSize);
    }
  }
  // Stopped inside a heat: what it did whole is its state (the grid and the first heat), and
  // resumed from it the start ends as the uninterrupted one.
  Fixture cutFixture(paraboloid);
  const std::uint64_t stopAt = cutFixture.evaluator.evaluations() + states[1].gridEvaluations + states[1].heats[0].evaluations + 30;
  const ConicStartResult cut = conicStart(cutFixture.evaluator, cutFixture.map, options,
                                          [&] { return cutFixture.evaluator.evaluations() >= stopAt; });
  REQUIRE(cut.stopped);
  CHECK(cut.state.gridDone);
  CHECK(cut.state.heats.size() == 1u);
  Fixture resumedFixture(paraboloid);
  ConicStartOptions fromCut = options;
  fromCut.resume = &cut.state;
  const ConicStartResult c = conicStart(resumedFixture.evaluator, resumedFixture.map, fromCut);
  CHECK(c.heights == a.heights);
  CHECK(c.evaluation.rawErrorUsed == a.evaluation.rawErrorUsed);
  CHECK(c.evaluations == a.evaluations);
  // Stopped in its grid, nothing is done whole.
  Fixture early(paraboloid);
  const std::uint64_t inGrid = early.evaluator.evaluations() + 100;
  const ConicStartResult none = conicStart(early.evaluator, early.map, options, [&] { return early.evaluator.evaluations() >= inGrid; });
  CHECK(none.stopped);
  CHECK(none.state.empty());
  CHECK(biconicParameterCount(SymmetryKind::Bilateral, false) == 6u);
  CHECK(biconicParameterCount(SymmetryKind::Rotational, true) == 2u);
  CHECK(biconicParameterCount(SymmetryKind::None, false) == 7u);
}

TEST_CASE("a conic start stopped during its heats hands out its lowest heat, not the grid's best point") {
  // The trough target, one heat of 5 stages × 2500 evaluations; the stop arrives after the grid
  // (900) and 1 500 evaluations of the heat's first stage (σ 20°).
  Fixture whole(test::paperBTrough()), stoppedEarly(test::paperBTrough());
  ConicStartOptions options;
  options.caseHeightMm = kCase;
  options.starts = 1;
  options.finalists = 1;
  options.closedRuns = 0;
  const ConicStartResult gridOnly = [&] {
    ConicStartOptions none = options;
    none.schedule.clear();  // the grid alone: its best point is the result
    Fixture fixture(test::paperBTrough());
    return conicStart(fixture.evaluator, fixture.map, none);
  }();
  Evaluator& evaluator = stoppedEarly.evaluator;
  const std::uint64_t stopAt = evaluator.evaluations() + 900 + 1500;
  ConicStartResult cut = conicStart(stoppedEarly.evaluator, stoppedEarly.map, options,
                                    [&] { return evaluator.evaluations() >= stopAt; });
  REQUIRE(cut.stopped);
  CHECK(cut.startsRun == 1u);
  INFO("grid's best " << gridOnly.evaluation.rawErrorUsed << ", cut " << cut.evaluation.rawErrorUsed);
  // Plain, the heat's best so far beats the grid's best point (which a cut run used to get).
  CHECK(cut.evaluation.rawErrorUsed < 0.9 * gridOnly.evaluation.rawErrorUsed);
  CHECK(stoppedEarly.evaluator.evaluateHeights(cut.heights, 0, 1).rawErrorUsed ==
        doctest::Approx(cut.evaluation.rawErrorUsed));
  // Uncut it goes on from there.
  const ConicStartResult done = conicStart(whole.evaluator, whole.map, options);
  CHECK_FALSE(done.stopped);
  CHECK(done.evaluation.rawErrorUsed <= cut.evaluation.rawErrorUsed);
}

TEST_CASE("a multiresolution conic start: heats on a coarse lattice, the later stages and the result on a finer one") {
  // A paraboloid sampled on 8 × 16; the grid and the heats on 4 × 8, the plain stage on 8 × 16.
  ShapeSpec paraboloid;
  paraboloid.kind = ShapeKind::Paraboloid;
  paraboloid.focusMm = Vec3(0, 0, 10);
  paraboloid.focalLengthMm = 48;
  Problem problem = test::smallProblem("", 8, 16);
  const Lattice coarse = problem.lattice(4, 8), fine = problem.lattice(8, 16);
  EvaluatorOptions fast;
  fast.method = SimulationMethod::Fast;
  fast.threads = 1;
  Evaluator evaluator(lampFromProblem(problem), materialFromProblem(problem), test::farFieldOfShape(problem, paraboloid, {8, 16}),
                      problem.caseHeightMm, fast);
  evaluator.setLattice(fine);
  const ParameterMap fineMap(fine, problem.symmetry);
  const double startError = evaluator.evaluateHeights(fineMap.symmetrize(std::vector<double>(fine.pointCount(), 30.0)), 0, 1).rawErrorUsed;
  evaluator.setLattice(coarse);
  ConicStartOptions options;
  options.caseHeightMm = kCase;
  options.starts = 2;
  options.schedule = {20.0, 5.0, 0.0};
  options.stageLattices = {coarse, fine, fine};
  options.stageEvaluations = {800, 800, 600};
  options.stageSigma0 = {10.0, 10.0, 2.0};
  ConicStartResult result = conicStart(evaluator, ParameterMap(coarse, problem.symmetry), options);
  INFO("relative " << result.evaluation.rawErrorUsed / startError);
  CHECK(result.heights.size() == fine.pointCount());
  CHECK(evaluator.lattice().nx() == 8);  // left on the last stage's lattice
  CHECK(evaluator.smoothingDeg() == 0.0);
  CHECK(evaluator.fastOptions().footprintCells == 0.0);  // the plain split is back
  CHECK(evaluator.fastOptions().subdivision == fast.fast.subdivision);
  CHECK(result.evaluation.rawErrorUsed < 0.05 * startError);
  CHECK(evaluator.evaluateHeights(result.heights, 0, 1).rawErrorUsed == doctest::Approx(result.evaluation.rawErrorUsed));
  CHECK(result.surface.conicX == doctest::Approx(-1.0).epsilon(0.2));  // a paraboloid: k = -1

  // One lattice, budget or σ0 per stage, or none.
  ConicStartOptions bad = options;
  bad.stageLattices = {coarse, fine};
  CHECK_THROWS_AS(conicStart(evaluator, ParameterMap(fine, problem.symmetry), bad), std::invalid_argument);
  bad = options;
  bad.stageEvaluations = {100};
  CHECK_THROWS_AS(conicStart(evaluator, ParameterMap(fine, problem.symmetry), bad), std::invalid_argument);
  bad = options;
  bad.stageSigma0 = {1.0, 2.0, 3.0, 4.0};
  CHECK_THROWS_AS(conicStart(evaluator, ParameterMap(fine, problem.symmetry), bad), std::invalid_argument);
}
