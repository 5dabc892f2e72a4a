#include "geometry/slope_limit.h"

#include <doctest/doctest.h>

#include <cmath>

#include "core/rng.h"
#include "geometry/symmetry_map.h"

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
  // In closed form, on the 10 mm cells: the steepest faces are those with the spike at their
  // right angle, legs a = 10 mm, gradient z√2/a; at 45° z = a/√2 = 5√2 mm. (The repair aims
  // 1e-9 below the limit, hence 1e-8.)
  CHECK(lattice.point(centre + 1).x - lattice.point(centre).x == doctest::Approx(10.0));
  CHECK(limited[centre] == doctest::Approx(5.0 * std::sqrt(2.0)).epsilon(1e-8));
  // And the slope itself, independently of limitSlopes: a 10 mm spike's steepest face rises
  // at atan(10√2/10) = atan(√2) = 54.7356°.
  std::vector<double> ten(lattice.pointCount(), 0.0);
  ten[centre] = 10.0;
  CHECK(steepestFaceDeg(surface, ten) == doctest::Approx(degrees(std::atan(std::sqrt(2.0)))).epsilon(1e-12));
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

TEST_CASE("limitSlopes with equal-height groups keeps a rotational or mirror symmetry the face-by-face repair breaks") {
  // Each cell has one diagonal, so the repair lowers mirror images and points at one radius
  // differently (a 60° rotational design: 3.3 mm apart at one radius, a spinning shop's problem).
  const Lattice lattice(Border::circle(80, 96), 32, 32);
  const ReflectorSurface surface(lattice);
  auto spread = [](const std::vector<double>& heights, const std::vector<std::vector<std::size_t>>& groups) {
    double widest = 0.0;
    for (const auto& group : groups) {
      double low = heights[group.front()], high = low;
      for (std::size_t i : group) {
        low = std::min(low, heights[i]);
        high = std::max(high, heights[i]);
      }
      widest = std::max(widest, high - low);
    }
    return widest;
  };
  // A deep rotational bowl with walls up to ~70°.
  std::vector<double> bowl(lattice.pointCount(), 0.0);
  for (std::size_t i : lattice.freeIndices()) {
    const double r = glm::length(lattice.point(i));
    bowl[i] = std::max(0.0, 60.0 - r * r / 40.0);
  }
  const auto rings = ParameterMap(lattice, SymmetryKind::Rotational).equalHeightGroups();
  REQUIRE(!rings.empty());
  CHECK(spread(bowl, rings) == 0.0);
  CHECK(spread(limitSlopes(surface, bowl, 45.0), rings) > 0.1);  // the plain repair
  const std::vector<double> round = limitSlopes(surface, bowl, 45.0, rings);
  CHECK(spread(round, rings) == 0.0);
  CHECK(steepestFaceDeg(surface, round) <= 45.0 + 1e-9);
  for (std::size_t i = 0; i < bowl.size(); ++i) CHECK(round[i] <= bowl[i]);
  // Random heights made mirror images about y = 0 (bilateral), limited to 60°.
  const ParameterMap bilateral(lattice, SymmetryKind::Bilateral);
  Rng rng(5, 1);
  std::vector<double> rough(lattice.pointCount(), 0.0);
  for (std::size_t i : lattice.freeIndices()) rough[i] = 50.0 * rng.uniform();
  rough = bilateral.symmetrize(rough);
  const auto mirrors = bilateral.equalHeightGroups();
  CHECK(spread(rough, mirrors) < 1e-9);
  CHECK(spread(limitSlopes(surface, rough, 60.0), mirrors) > 0.1);
  const std::vector<double> mirrored = limitSlopes(surface, rough, 60.0, mirrors);
  CHECK(spread(mirrored, mirrors) == 0.0);
  CHECK(steepestFaceDeg(surface, mirrored) <= 60.0 + 1e-9);
}

TEST_CASE("limitSlopes with the rings keeps the turned profile through them within the limit, down to the rim") {
  // The deep bowl on the 32 × 32 circle: the faces alone limited to 45° leave rings close in
  // radius but far apart on the lattice at unrelated heights, which the profile through them
  // (profile.csv, the turned part) joins with steep segments.
  const Lattice lattice(Border::circle(80, 96), 32, 32);
  const ReflectorSurface surface(lattice);
  const ParameterMap map(lattice, SymmetryKind::Rotational);
  std::vector<double> bowl(lattice.pointCount(), 0.0);
  for (std::size_t i : lattice.freeIndices()) {
    const double r = glm::length(lattice.point(i));
    bowl[i] = std::max(0.0, 60.0 - r * r / 40.0);
  }
  const SlopeSymmetry symmetry = slopeSymmetry(map, lattice);
  REQUIRE(symmetry.rings.size() >= symmetry.equalHeightGroups.size());  // (and the rings of one point)
  CHECK(symmetry.rimRadiusMm == doctest::Approx(80.0));
  std::size_t points = 0;
  for (std::size_t k = 0; k < symmetry.rings.size(); ++k) {
    points += symmetry.rings[k].points.size();
    if (k > 0) CHECK(symmetry.rings[k].radiusMm > symmetry.rings[k - 1].radiusMm);
  }
  CHECK(points == lattice.freeCount());
  // The steepest segment of the profile through the rings' heights, the rim row (80, 0) last.
  auto steepestProfile = [&](const std::vector<double>& heights) {
    double steepest = 0.0;
    for (std::size_t k = 0; k < symmetry.rings.size(); ++k) {
      const double z = heights[symmetry.rings[k].points.front()];
      const double nextR = k + 1 < symmetry.rings.size() ? symmetry.rings[k + 1].radiusMm : symmetry.rimRadiusMm;
      const double nextZ = k + 1 < symmetry.rings.size() ? heights[symmetry.rings[k + 1].points.front()] : 0.0;
      steepest = std::max(steepest, std::atan(std::abs(nextZ - z) / (nextR - symmetry.rings[k].radiusMm)) * 180.0 / kPi);
    }
    return steepest;
  };
  const std::vector<double> facesOnly = limitSlopes(surface, bowl, 45.0, symmetry.equalHeightGroups);
  CHECK(steepestFaceDeg(surface, facesOnly) <= 45.0 + 1e-9);
  CHECK(steepestProfile(facesOnly) > 60.0);
  const std::vector<double> turned = limitSlopes(surface, bowl, 45.0, symmetry);
  CHECK(steepestFaceDeg(surface, turned) <= 45.0 + 1e-9);
  CHECK(steepestProfile(turned) <= 45.0 + 1e-6);
  for (const auto& ring : symmetry.rings)
    for (std::size_t i : ring.points) CHECK(turned[i] == turned[ring.points.front()]);
  for (std::size_t i = 0; i < bowl.size(); ++i) CHECK(turned[i] <= bowl[i]);
  // Lowering only, as little as the profile needs: the bowl's centre, already within both, stays.
  // Little more than the faces' own repair takes (the centre 27.10 mm under the faces alone,
  // 26.71 with the rings, from 59.69).
  const std::size_t centre = symmetry.rings.front().points.front();
  CHECK(turned[centre] < facesOnly[centre]);
  CHECK(turned[centre] > facesOnly[centre] - 1.0);
  // Idempotent.
  CHECK(limitSlopes(surface, turned, 45.0, symmetry) == turned);
}
