#include "app/form_error.h"

#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>

#include "geometry/symmetry_map.h"
#include "test_support.h"

using namespace reflector;
using namespace reflector::test;

namespace {

// coarse paper-A (bilateral, 2 x 4 start, 4 x 8 finest) with its finest lattice at 16 x 32.
Problem fineCoarseA() {
  Problem problem = loadProblem(sourceDir() / "assets" / "problems" / "coarse" / "paper-A.json");
  problem.grid.maxNx = 16;
  problem.grid.maxNy = 32;
  return problem;
}

double rmsMove(const Lattice& lattice, const std::vector<double>& a, const std::vector<double>& b) {
  double squares = 0;
  std::size_t count = 0;
  for (std::size_t i : lattice.freeIndices()) {
    squares += (a[i] - b[i]) * (a[i] - b[i]);
    ++count;
  }
  return std::sqrt(squares / static_cast<double>(count));
}

// The RMS difference of the moves between neighbouring free points along x: a tooth at every
// point has neighbours independent, a smooth form error neighbours alike.
double rmsNeighbourStep(const Lattice& lattice, const std::vector<double>& moved, const std::vector<double>& base) {
  double squares = 0;
  std::size_t count = 0;
  for (std::size_t i : lattice.freeIndices()) {
    const int k = lattice.column(i), l = lattice.row(i);
    if (k + 1 >= lattice.nx()) continue;
    const std::size_t j = lattice.index(k + 1, l);
    if (!lattice.isFree(j)) continue;
    const double step = (moved[j] - base[j]) - (moved[i] - base[i]);
    squares += step * step;
    ++count;
  }
  return std::sqrt(squares / static_cast<double>(count));
}

}  // namespace

TEST_CASE("a form error moves the free heights by about sigma, seeded, symmetric, and leaves fixed points alone") {
  const Problem problem = fineCoarseA();
  const Lattice lattice = problem.lattice(16, 32);
  const std::vector<double> heights(lattice.pointCount(), 20.0);  // mid-case: the clamp does not act
  const LatticeSize own{16, 32}, coarse{4, 8};
  CHECK(formErrorHeights(problem, lattice, heights, 0.0, 1, coarse) == heights);
  const std::vector<double> a = formErrorHeights(problem, lattice, heights, 0.5, 7, own);
  CHECK(a == formErrorHeights(problem, lattice, heights, 0.5, 7, own));
  CHECK(a != formErrorHeights(problem, lattice, heights, 0.5, 8, own));
  // Under bilateral symmetry the copy is symmetric too (its error is drawn per parameter).
  const ParameterMap map(lattice, problem.symmetry, Vec2(problem.lamp.positionMm.x, problem.lamp.positionMm.y));
  const std::vector<double> symmetric = map.symmetrize(a);
  for (std::size_t i = 0; i < a.size(); ++i) CHECK(a[i] == doctest::Approx(symmetric[i]).epsilon(1e-12));
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!lattice.isFree(i)) CHECK(a[i] == heights[i]);
  }
  // Drawn on the lattice itself, the moves' RMS is sigma (128 parameters: within 20 %); a tooth at
  // every point, neighbours' moves independent (their difference's RMS about sigma * sqrt 2).
  CHECK(rmsMove(lattice, a, heights) == doctest::Approx(0.5).epsilon(0.2));
  CHECK(rmsNeighbourStep(lattice, a, heights) > 1.0 * rmsMove(lattice, a, heights));
  // Drawn on 4 x 8 and interpolated, the error is smooth: neighbours move nearly alike.
  double smoothStep = 0, smoothMove = 0;
  for (std::uint64_t draw = 1; draw <= 20; ++draw) {
    const std::vector<double> b = formErrorHeights(problem, lattice, heights, 0.5, draw, coarse);
    smoothStep += rmsNeighbourStep(lattice, b, heights) / 20;
    smoothMove += rmsMove(lattice, b, heights) / 20;
  }
  MESSAGE("smooth form error, sigma 0.5 mm on 4 x 8: RMS move " << smoothMove << ", RMS neighbour step " << smoothStep);
  CHECK(smoothMove > 0.2);
  CHECK(smoothStep < 0.6 * smoothMove);  // about 0.4 (a coarse cell is four fine ones); a tooth at every point 1.4
}

TEST_CASE("a form error keeps the copy inside the case and refuses what it cannot draw") {
  const Problem problem = fineCoarseA();
  const Lattice lattice = problem.lattice(16, 32);
  const std::vector<double> heights(lattice.pointCount(), 1.0);
  for (double h : formErrorHeights(problem, lattice, heights, 30.0, 3, {4, 8})) {
    CHECK(h >= 0);
    CHECK(h <= problem.caseHeightMm);
  }
  // A height the reflector already has outside the case goes no further out, but stays where it
  // is (clamped into the case, a copy with a form error of a nanometre measured 571.8 against
  // the reflector's 445.8).
  std::vector<double> outside = heights;
  const std::size_t above = lattice.freeIndices().front(), below = lattice.freeIndices().back();
  outside[above] = problem.caseHeightMm + 5.0;
  outside[below] = -3.0;
  const std::vector<double> tiny = formErrorHeights(problem, lattice, outside, 1e-9, 4, {4, 8});
  CHECK(std::abs(tiny[above] - (problem.caseHeightMm + 5.0)) < 1e-6);
  CHECK(std::abs(tiny[below] + 3.0) < 1e-6);
  for (std::uint64_t draw = 1; draw <= 20; ++draw) {
    const std::vector<double> copy = formErrorHeights(problem, lattice, outside, 2.0, draw, {4, 8});
    CHECK(copy[above] <= problem.caseHeightMm + 5.0);
    CHECK(copy[below] >= -3.0);
  }
  CHECK_THROWS_AS(formErrorHeights(problem, lattice, heights, -0.1, 1, {4, 8}), std::invalid_argument);
  CHECK_THROWS_AS(formErrorHeights(problem, lattice, heights, std::nan(""), 1, {4, 8}), std::invalid_argument);
  CHECK_THROWS_AS(formErrorHeights(problem, lattice, heights, 0.5, 1, {32, 32}), std::invalid_argument);  // finer
  CHECK_THROWS_AS(formErrorHeights(problem, lattice, std::vector<double>(3, 1.0), 0.5, 1, {4, 8}), std::invalid_argument);
}

TEST_CASE("the default form lattice is the start lattice doubled, at most the reflector's") {
  const Problem problem = fineCoarseA();  // start 2 x 4
  CHECK(defaultFormLattice(problem, problem.lattice(16, 32)).nx == 4);
  CHECK(defaultFormLattice(problem, problem.lattice(16, 32)).ny == 8);
  CHECK(defaultFormLattice(problem, problem.lattice(2, 4)).nx == 2);
  CHECK(defaultFormLattice(problem, problem.lattice(2, 4)).ny == 4);
}
