#include "photometry/smoothing.h"

#include <doctest/doctest.h>

#include <cmath>

#include "core/error.h"

using namespace reflector;

namespace {
// A spot: intensity 1000 cd in the cells of one C row around γ, 0 elsewhere.
CGammaMatrix spot(double gammaDeg) {
  CGammaMatrix m = makeGridMatrix(36, 37);
  for (std::size_t j = 0; j < m.gammaCount(); ++j) {
    if (std::abs(m.gammaAngles[j] - gammaDeg) < 2.6) m.at(0, j) = 1000.0;
  }
  return m;
}
}  // namespace

TEST_CASE("AngularSmoother: the identity at sigma 0, constants unchanged, bad sigma refused") {
  CGammaMatrix grid = makeGridMatrix(36, 37);
  CGammaMatrix s = spot(60.0);
  CHECK(AngularSmoother().apply(s).values == s.values);
  CHECK(AngularSmoother(grid, 0.0).apply(s).values == s.values);
  CGammaMatrix constant = grid;
  for (double& v : constant.values) v = 79.577;
  for (double sigma : {2.0, 10.0, 40.0}) {
    CGammaMatrix smoothed = AngularSmoother(grid, sigma).apply(constant);
    for (double v : smoothed.values) CHECK(v == doctest::Approx(79.577).epsilon(1e-12));
  }
  CHECK_THROWS_AS(AngularSmoother(grid, -1.0), InputError);
  CHECK_THROWS_AS(AngularSmoother(grid, std::nan("")), InputError);
}

TEST_CASE("AngularSmoother: a spot spreads over about sigma and keeps its flux to a few per cent") {
  CGammaMatrix grid = makeGridMatrix(72, 73);
  CGammaMatrix s = grid;
  // One cell at C = 0, γ = 60°.
  std::size_t j60 = 24;
  REQUIRE(grid.gammaAngles[j60] == doctest::Approx(60.0));
  s.at(0, j60) = 1000.0;
  const std::vector<double> omega = cellSolidAngles(grid);
  for (double sigma : {5.0, 10.0}) {
    CGammaMatrix smoothed = AngularSmoother(grid, sigma).apply(s);
    const Vec3 centre = directionFromCGamma(0.0, 60.0);
    double flux = 0.0, second = 0.0;
    for (std::size_t i = 0; i < grid.cCount(); ++i) {
      for (std::size_t j = 0; j < grid.gammaCount(); ++j) {
        const std::size_t k = i * grid.gammaCount() + j;
        const double angle = std::acos(std::min(1.0, glm::dot(centre, directionFromCGamma(grid.cAngles[i], grid.gammaAngles[j]))));
        flux += smoothed.values[k] * omega[k];
        second += smoothed.values[k] * omega[k] * angle * angle;
      }
    }
    const double original = 1000.0 * omega[j60];
    CHECK(flux == doctest::Approx(original).epsilon(0.05));
    // A 2-D Gaussian: the mean squared angle is 2σ².
    CHECK(std::sqrt(second / flux / 2.0) == doctest::Approx(radians(sigma)).epsilon(0.15));
  }
}

TEST_CASE("AngularSmoother: smoothed Error_2 grows with the distance between two spots where raw Error_2 is flat") {
  CGammaMatrix grid = makeGridMatrix(36, 37);
  const CGammaMatrix target = spot(30.0);
  AngularSmoother smoother(grid, 12.0);
  const CGammaMatrix smoothTarget = smoother.apply(target);
  double lastRaw = -1.0, lastSmooth = -1.0;
  for (double offset : {15.0, 25.0, 35.0, 45.0}) {
    const CGammaMatrix candidate = spot(30.0 + offset);
    const double raw = error2(candidate, target), smooth = error2(smoother.apply(candidate), smoothTarget);
    if (lastRaw >= 0.0) {
      // The spots no longer overlap: raw Error_2 cannot tell near from far (within the cells' solid angles)...
      CHECK(raw < 1.3 * lastRaw);
      // ...smoothed it can.
      CHECK(smooth > 1.05 * lastSmooth);
    }
    lastRaw = raw;
    lastSmooth = smooth;
  }
}
