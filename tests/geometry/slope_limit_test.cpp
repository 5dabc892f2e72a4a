#include "geometry/slope_limit.h"

#include <doctest/doctest.h>

#include <cmath>

#include "core/rng.h"

using namespace reflector;

TEST_CASE("limitSlopes leaves a surface within the limit alone") {
  const Lattice lattice(Border::circle(80, 96), 16, 16);
  const ReflectorSurface surface(lattice);
  std::vector<double> heights(lattice.pointCount(), 0.0);
  for (std::size_t i : lattice.freeIndices()) {
    const Vec2 p = lattice.point(i);
    heights[i] = 0.5 * (80.0 - glm::length(p));  // a cone of 26.6°, 0 at the rim
  }
  const double steepest = steepestFaceDeg(surface, heights);
  CHECK(steepest > 20.0);
  CHECK(steepest < 45.0);
  CHECK(limitSlopes(surface, heights, 45.0) == heights);
}

TEST_CASE("limitSlopes lowers a spike just to the limit and nothing else") {
  const Lattice lattice(Border::circle(80, 96), 16, 16);
  const ReflectorSurface surface(lattice);
  std::vector<double> heights(lattice.pointCount(), 0.0);
  const std::size_t centre = lattice.nearestIndex(Vec2(0.0, 0.0));
  heights[centre] = 60.0;
  CHECK(steepestFaceDeg(surface, heights) > 80.0);
  const std::vector<double> limited = limitSlopes(surface, heights, 45.0);
  for (std::size_t i = 0; i < heights.size(); ++i) {
    if (i != centre) CHECK(limited[i] == heights[i]);
  }
  // Lowered as far as the limit asks, no further: its steepest face now meets it.
  CHECK(limited[centre] < 60.0);
  CHECK(limited[centre] > 0.0);
  CHECK(steepestFaceDeg(surface, limited) == doctest::Approx(45.0).epsilon(1e-6));
}

TEST_CASE("limitSlopes brings random heights within the limit by lowering only, and is idempotent") {
  const Lattice lattice(Border::circle(80, 96), 32, 32);
  const ReflectorSurface surface(lattice);
  Rng rng(11, 3);
  std::vector<double> heights(lattice.pointCount(), 0.0);
  for (std::size_t i : lattice.freeIndices()) heights[i] = 70.0 * rng.uniform();
  CHECK(steepestFaceDeg(surface, heights) > 85.0);
  for (double limit : {30.0, 60.0, 80.0}) {
    CAPTURE(limit);
    const std::vector<double> limited = limitSlopes(surface, heights, limit);
    CHECK(steepestFaceDeg(surface, limited) <= limit + 1e-9);
    bool lowered = false;
    for (std::size_t i = 0; i < heights.size(); ++i) {
      CHECK(limited[i] >= 0.0);
      CHECK(limited[i] <= heights[i]);
      lowered = lowered || limited[i] < heights[i];
    }
    CHECK(lowered);
    CHECK(limitSlopes(surface, limited, limit) == limited);
  }
  CHECK_THROWS_AS(limitSlopes(surface, heights, 0.0), std::invalid_argument);
  CHECK_THROWS_AS(limitSlopes(surface, heights, 90.0), std::invalid_argument);
  CHECK_THROWS_AS(limitSlopes(surface, heights, std::nan("")), std::invalid_argument);
  CHECK_THROWS_AS(limitSlopes(surface, std::vector<double>(3, 0.0), 45.0), std::invalid_argument);
}
