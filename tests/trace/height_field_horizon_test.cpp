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

TEST_CASE("HeightFieldHorizon: the share of a chord-cut disc") {
  CHECK(HeightFieldHorizon::discShareBelow(0.0) == doctest::Approx(0.5).epsilon(1e-7));
  CHECK(HeightFieldHorizon::discShareBelow(1.0) == 1.0);  // (acos by a polynomial: within 1e-8)
  CHECK(HeightFieldHorizon::discShareBelow(3.0) == 1.0);
  CHECK(HeightFieldHorizon::discShareBelow(-1.0) == 0.0);
  CHECK(HeightFieldHorizon::discShareBelow(-2.0) == 0.0);
  // 1 − (acos ½ − ½ √¾) / π: the segment beyond a chord at half the radius is 19.55 % of the disc.
  CHECK(HeightFieldHorizon::discShareBelow(0.5) == doctest::Approx(1.0 - (kPi / 3.0 - 0.25 * std::sqrt(3.0)) / kPi).epsilon(1e-7));
  for (double t = -0.95; t < 1.0; t += 0.1) {
    CAPTURE(t);
    CHECK(HeightFieldHorizon::discShareBelow(t) + HeightFieldHorizon::discShareBelow(-t) == doctest::Approx(1.0).epsilon(1e-14));
    CHECK(HeightFieldHorizon::discShareBelow(t + 0.01) > HeightFieldHorizon::discShareBelow(t));
  }
}

TEST_CASE("HeightFieldHorizon: a spherical lamp's leaving share is the share of its rays Embree lets out") {
  // The tracer's emission model (trace/lamp.h): along a direction d, a point uniform on the
  // disc across d, lifted onto the sphere's hemisphere facing d. Its rays counted against the
  // horizon's share, inside the penumbra and on both sides of it.
  const TriangleMeshView mesh = bumpyReflector(23);
  const Vec3 lamp(5.0, -3.0, 10.0);
  const double radius = 3.0;
  const std::vector<double> azimuths = evenAzimuths(48);
  HeightFieldHorizon horizon(mesh, lamp, azimuths, radius);
  REQUIRE(horizon.update(mesh.positions));
  CHECK(horizon.lampRadius() == radius);
  Scene scene(mesh, SceneOptions{.dynamic = false});
  std::mt19937_64 random(5);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  constexpr int kRays = 2000;
  double sumDifference = 0.0, worst = 0.0;
  int samples = 0, beforeMissed = 0, afterLeft = 0;
  for (std::size_t s = 0; s < azimuths.size(); ++s) {
    const double start = horizon.penumbraStartCosine(s), end = horizon.penumbraEndCosine(s);
    CHECK(start > horizon.escapeCosine(s));
    CHECK(end < horizon.escapeCosine(s));
    CHECK(end >= 0.0);
    const double gammaStart = std::acos(start), gammaEnd = std::acos(end);
    for (int k = -1; k <= 8; ++k) {
      // One direction 0.02 rad before the penumbra, one after, eight inside.
      const double gamma = k < 0 ? gammaStart - 0.02 : k == 8 ? std::min(gammaEnd + 0.02, 0.5 * kPi)
                                                              : gammaStart + (gammaEnd - gammaStart) * (k + 0.5) / 8.0;
      const Vec3 d(std::sin(gamma) * std::cos(azimuths[s]), std::sin(gamma) * std::sin(azimuths[s]), -std::cos(gamma));
      Vec3 e1, e2;
      orthonormalBasis(d, e1, e2);
      int left = 0;
      for (int r = 0; r < kRays; ++r) {
        const double rho = std::sqrt(uniform(random)), phi = 2.0 * kPi * uniform(random);
        const double a = rho * std::cos(phi), b = rho * std::sin(phi);
        const Vec3 origin = lamp + radius * (a * e1 + b * e2 + std::sqrt(std::max(0.0, 1.0 - a * a - b * b)) * d);
        SurfaceHit hit;
        left += !scene.intersect(origin, d, 0.0, 1e6, hit);
      }
      const double measured = static_cast<double>(left) / kRays;
      const double share = horizon.leavingShare(s, std::cos(gamma));
      if (k < 0) {
        CHECK(share == 1.0);
        beforeMissed += left < kRays;
      } else if (k == 8) {
        CHECK(share == 0.0);
        afterLeft += left > 0;
      } else {
        sumDifference += std::abs(measured - share);
        worst = std::max(worst, std::abs(measured - share));
        ++samples;
      }
    }
  }
  // Measured: mean |difference| 0.0072 over 384 directions, about the binomial noise of 2 000
  // rays alone (≤ 0.011 × √(2/π)); worst 0.038; none missed before the penumbra or left after
  // it. A sharp edge (the point lamp's threshold) would be off by 0.25 on average.
  CAPTURE(worst);
  CHECK(sumDifference / samples < 0.012);
  CHECK(worst < 0.06);
  CHECK(beforeMissed == 0);
  CHECK(afterLeft == 0);
  // A vanishing radius closes the penumbra onto the point lamp's threshold.
  HeightFieldHorizon tiny(mesh, lamp, azimuths, 1e-7);
  REQUIRE(tiny.update(mesh.positions));
  for (std::size_t s = 0; s < azimuths.size(); ++s) {
    CHECK(tiny.penumbraStartCosine(s) == doctest::Approx(horizon.escapeCosine(s)).epsilon(1e-6));
    CHECK(tiny.penumbraEndCosine(s) == doctest::Approx(horizon.escapeCosine(s)).epsilon(1e-6));
  }
  CHECK_THROWS_AS(HeightFieldHorizon(mesh, lamp, azimuths, -1.0), std::invalid_argument);
}

TEST_CASE("HeightFieldHorizon: the penumbra's mean share is the integral of the pointwise one") {
  // W' = V, W(−1) = 0, W(1) = 1 (the two halves of the disc).
  for (double t = -0.99; t < 1.0; t += 0.07) {
    CAPTURE(t);
    const double h = 1e-5;
    CHECK((HeightFieldHorizon::discShareIntegral(t + h) - HeightFieldHorizon::discShareIntegral(t - h)) / (2.0 * h) ==
          doctest::Approx(HeightFieldHorizon::discShareBelow(t)).epsilon(1e-5));
  }
  CHECK(HeightFieldHorizon::discShareIntegral(-1.0) == 0.0);
  CHECK(HeightFieldHorizon::discShareIntegral(1.0) == doctest::Approx(1.0).epsilon(1e-7));
  CHECK(HeightFieldHorizon::discShareIntegral(-1.0 + 1e-12) == doctest::Approx(0.0));
  CHECK(HeightFieldHorizon::discShareIntegral(2.5) == 2.5);
  for (double t = -1.2; t < 1.2; t += 0.0123) {
    CAPTURE(t);
    CHECK(std::abs(HeightFieldHorizon::discShareIntegralTable(t) - HeightFieldHorizon::discShareIntegral(t)) < 1e-7);
  }
  // The mean over a cos γ range against the midpoint rule of the pointwise share on a fine
  // grid, across, before and after each azimuth's penumbra.
  const TriangleMeshView mesh = bumpyReflector(23);
  const std::vector<double> azimuths = evenAzimuths(48);
  HeightFieldHorizon horizon(mesh, Vec3(5.0, -3.0, 10.0), azimuths, 3.0);
  REQUIRE(horizon.update(mesh.positions));
  double worst = 0.0;
  for (std::size_t s = 0; s < azimuths.size(); ++s) {
    const double start = horizon.penumbraStartCosine(s), end = horizon.penumbraEndCosine(s), span = start - end;
    for (const auto& [lower, upper] : {std::pair{end - 0.2 * span, start + 0.2 * span}, std::pair{end + 0.3 * span, end + 0.6 * span},
                                       std::pair{start + 0.1 * span, start + 0.3 * span}, std::pair{end - 0.3 * span, end - 0.1 * span}}) {
      constexpr int kSteps = 4000;
      double sum = 0.0;
      for (int k = 0; k < kSteps; ++k) sum += horizon.leavingShare(s, lower + (upper - lower) * (k + 0.5) / kSteps);
      worst = std::max(worst, std::abs(horizon.meanLeavingShare(s, lower, upper) - sum / kSteps));
    }
  }
  // Measured: 1.9e-3 at worst, over a whole penumbra where M is the minimum of several edges
  // (kinked, not linear in cos γ); a cell's part of one is far smaller.
  CAPTURE(worst);
  CHECK(worst < 4e-3);
}
