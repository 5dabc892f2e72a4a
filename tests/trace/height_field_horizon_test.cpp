#include "trace/height_field_horizon.h"

#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "trace/test_meshes.h"

using namespace reflector;

namespace {

// A bumpy reflector over the 200 × 100 mm rectangle, 0 at the border: a dome with ripples that
// dip below a lamp 10 mm up near the border, so the surface shadows part of the opening.
TriangleMeshView bumpyReflector(int n) {
  return test::heightFieldLattice(n, -100.0, 100.0, -50.0, 50.0, [](double x, double y) {
    const double bump = (1.0 - (x / 100.0) * (x / 100.0)) * (1.0 - (y / 50.0) * (y / 50.0));
    return std::max(0.0, 40.0 * bump * (1.0 + 0.6 * std::sin(x / 9.0) * std::cos(y / 7.0)));
  });
}

std::vector<double> evenAzimuths(int count) {
  std::vector<double> azimuths;
  for (int s = 0; s < count; ++s) azimuths.push_back(2.0 * kPi * (s + 0.37) / count);
  return azimuths;
}

}  // namespace

TEST_CASE("HeightFieldHorizon: its thresholds classify lamp rays exactly as Embree's intersections do") {
  const TriangleMeshView mesh = bumpyReflector(23);
  const Vec3 lamp(5.0, -3.0, 10.0);
  std::mt19937_64 random(17);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<double> azimuths;
  for (int s = 0; s < 400; ++s) azimuths.push_back(2.0 * kPi * uniform(random));
  HeightFieldHorizon horizon(mesh, lamp, azimuths);
  REQUIRE(horizon.valid());
  REQUIRE(horizon.update(mesh.positions));
  Scene scene(mesh, SceneOptions{.dynamic = false});
  int leaving = 0, stopped = 0, disagreements = 0, shadowedInside = 0;
  for (std::size_t s = 0; s < azimuths.size(); ++s) {
    const double threshold = horizon.escapeCotangent(s);
    CHECK(threshold > 0.0);
    CHECK(horizon.escapeCosine(s) == doctest::Approx(threshold / std::hypot(1.0, threshold)));
    // The border alone would let through cot γ > z_L / r_B; the ripples shadow more on some azimuths.
    shadowedInside += threshold > 1.001 * lamp.z / horizon.boundaryDistance(s);
    for (int k = 0; k < 20; ++k) {
      // γ from 0 to 90°, denser around the threshold.
      const double gamma = k < 10 ? 0.5 * kPi * uniform(random)
                                  : std::atan(1.0 / threshold) + 0.05 * (uniform(random) - 0.5);
      const double cotangent = 1.0 / std::tan(gamma);
      if (std::abs(cotangent - threshold) < 1e-6 * threshold) continue;  // on the edge itself
      const Vec3 direction(std::sin(gamma) * std::cos(azimuths[s]), std::sin(gamma) * std::sin(azimuths[s]), -std::cos(gamma));
      SurfaceHit hit;
      const bool blocked = scene.intersect(lamp, direction, 0.0, 1e6, hit);
      const bool leaves = cotangent > threshold;
      leaving += leaves;
      stopped += !leaves;
      disagreements += leaves == blocked;
    }
  }
  CHECK(disagreements == 0);
  CHECK(leaving > 1000);
  CHECK(stopped > 1000);
  CHECK(shadowedInside >= 10);
}

TEST_CASE("HeightFieldHorizon: a row of vertices at z = 0 closes the opening beyond it") {
  // 9 × 9 vertices over [−100, 100] × [−50, 50] (x steps of 25 mm): 30 mm everywhere inside
  // but 0 along x = 50; the lamp at (0, 0, 10).
  const TriangleMeshView mesh = test::heightFieldLattice(9, -100.0, 100.0, -50.0, 50.0, [](double x, double y) {
    const bool border = std::abs(x) > 99.9 || std::abs(y) > 49.9;
    return border || std::abs(x - 50.0) < 1.0 ? 0.0 : 30.0;
  });
  HeightFieldHorizon horizon(mesh, Vec3(0, 0, 10), {0.0, kPi, 0.5 * kPi, 0.2});
  REQUIRE(horizon.update(mesh.positions));
  // Towards +x the row at x = 50 stops every ray that has not reached z = 0 by then.
  CHECK(horizon.escapeCotangent(0) == doctest::Approx(10.0 / 50.0).epsilon(1e-12));
  CHECK(horizon.boundaryDistance(0) == doctest::Approx(100.0).epsilon(1e-12));
  // Towards −x and +y only the border does.
  CHECK(horizon.escapeCotangent(1) == doctest::Approx(10.0 / 100.0).epsilon(1e-12));
  CHECK(horizon.escapeCotangent(2) == doctest::Approx(10.0 / 50.0).epsilon(1e-12));
  CHECK(horizon.boundaryDistance(2) == doctest::Approx(50.0).epsilon(1e-12));
  // At 0.2 rad the half-line meets x = 50 at r = 50 / cos 0.2.
  CHECK(horizon.escapeCotangent(3) == doctest::Approx(10.0 * std::cos(0.2) / 50.0).epsilon(1e-12));
  CHECK(horizon.escapeCosine(0) == doctest::Approx(0.2 / std::sqrt(1.04)).epsilon(1e-12));
}

TEST_CASE("HeightFieldHorizon: it declines meshes and heights outside its hypotheses") {
  const Vec3 lamp(0, 0, 10);
  const TriangleMeshView good = bumpyReflector(9);
  HeightFieldHorizon reference(good, lamp, evenAzimuths(64));
  REQUIRE(reference.valid());
  REQUIRE(reference.update(good.positions));
  SUBCASE("the border off z = 0") {
    const TriangleMeshView plane = test::horizontalPlane(100.0, 30.0, 5);
    HeightFieldHorizon horizon(plane, lamp, evenAzimuths(16));
    CHECK(horizon.valid());  // the projection is fine
    CHECK_FALSE(horizon.update(plane.positions));
  }
  SUBCASE("the lamp above the surface, or at or below z = 0") {
    std::vector<float> low = good.positions;
    for (std::size_t v = 0; v < low.size() / 3; ++v) low[3 * v + 2] *= 0.2f;  // 8 mm under the lamp's 10
    HeightFieldHorizon horizon(good, lamp, evenAzimuths(16));
    CHECK_FALSE(horizon.update(low));
    CHECK(horizon.update(good.positions));  // and back
    HeightFieldHorizon belowOpening(good, Vec3(0, 0, 0), evenAzimuths(16));
    CHECK_FALSE(belowOpening.update(good.positions));
  }
  SUBCASE("a negative height") {
    std::vector<float> dipped = good.positions;
    dipped[3 * 40 + 2] = -0.5f;
    HeightFieldHorizon horizon(good, lamp, evenAzimuths(16));
    CHECK_FALSE(horizon.update(dipped));
  }
  SUBCASE("the lamp outside the projection") {
    HeightFieldHorizon horizon(good, Vec3(150, 0, 10), evenAzimuths(16));
    CHECK_FALSE(horizon.valid());
    CHECK_FALSE(horizon.update(good.positions));
  }
  SUBCASE("a folded projection") {
    TriangleMeshView folded = good;
    std::swap(folded.indices[3 * 20 + 1], folded.indices[3 * 20 + 2]);  // one triangle turned over
    CHECK_FALSE(HeightFieldHorizon(folded, lamp, evenAzimuths(16)).valid());
  }
  SUBCASE("a moved projection is followed") {
    std::vector<float> shifted = good.positions;
    for (std::size_t v = 0; v < shifted.size() / 3; ++v) shifted[3 * v] += 7.0f;
    HeightFieldHorizon horizon(good, lamp, evenAzimuths(64));
    REQUIRE(horizon.update(shifted));
    TriangleMeshView moved = good;
    moved.positions = shifted;
    HeightFieldHorizon fresh(moved, lamp, evenAzimuths(64));
    REQUIRE(fresh.update(shifted));
    for (std::size_t s = 0; s < 64; ++s) CHECK(horizon.escapeCotangent(s) == fresh.escapeCotangent(s));
    CHECK(horizon.boundaryDistance(0) != reference.boundaryDistance(0));
  }
  CHECK_THROWS_AS(reference.update(std::vector<float>(6, 0.0f)), std::invalid_argument);
}
