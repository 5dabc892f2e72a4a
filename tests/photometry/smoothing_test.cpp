#include "photometry/smoothing.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>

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

// grid with seeded values uniform in [0, 1000) cd.
CGammaMatrix randomValues(CGammaMatrix grid, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> value(0.0, 1000.0);
  for (double& v : grid.values) v = value(rng);
  return grid;
}

// The largest |a − b| / |b| over the cells.
double maxRelativeDifference(const CGammaMatrix& a, const CGammaMatrix& b) {
  double largest = 0.0;
  for (std::size_t k = 0; k < a.values.size(); ++k) {
    largest = std::max(largest, std::abs(a.values[k] - b.values[k]) / std::abs(b.values[k]));
  }
  return largest;
}

// matrix turned by steps C indices: value(i + steps, j) = matrix(i, j).
CGammaMatrix rotateC(const CGammaMatrix& matrix, std::size_t steps) {
  CGammaMatrix rotated = matrix;
  for (std::size_t i = 0; i < matrix.cCount(); ++i) {
    for (std::size_t j = 0; j < matrix.gammaCount(); ++j) rotated.at((i + steps) % matrix.cCount(), j) = matrix.at(i, j);
  }
  return rotated;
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

TEST_CASE("AngularSmoother: the periodic layout equals the general one on uniform C grids") {
  for (const CGammaMatrix& grid : {makeGridMatrix(34, 25, 0.0, 90.0), makeGridMatrix(36, 37), makeGridMatrix(35, 19)}) {
    CAPTURE(grid.toString());
    const CGammaMatrix input = randomValues(grid, 20240611u);
    for (double sigma : {2.5, 5.0, 20.0, 60.0}) {
      CAPTURE(sigma);
      const AngularSmoother periodic(grid, sigma), general(grid, sigma, SmoothingLayout::General);
      REQUIRE(periodic.periodic());
      REQUIRE_FALSE(general.periodic());
      // Wide kernels go through the spectral form (fewer multiplications), narrow ones not.
      CHECK(periodic.spectral() == (sigma >= 20.0));
      CHECK_FALSE(general.spectral());
      CHECK(maxRelativeDifference(periodic.apply(input), general.apply(input)) < 1e-12);
    }
  }
  // A fine γ grid: γ rows beyond the cut skipped unread, short kernels summed over their entries
  // alone, long ones dense (the build's shortcuts since 2026-12-25, which must leave the weights
  // as they were).
  const CGammaMatrix fine = makeGridMatrix(12, 181, 0.0, 180.0);
  const CGammaMatrix input = randomValues(fine, 20261225u);
  for (double sigma : {1.25, 5.0, 20.0}) {
    CAPTURE(sigma);
    const AngularSmoother periodic(fine, sigma), general(fine, sigma, SmoothingLayout::General);
    CHECK(maxRelativeDifference(periodic.apply(input), general.apply(input)) < 1e-12);
  }
}

TEST_CASE("AngularSmoother: from 64 C planes on the spectral form's rows go through an FFT, with the same sums") {
  // 64 (a power of two), 72 (2^3 3^2), 90 (2 · 3^2 · 5: not a multiple of 4, kissfft's complex
  // path), 75 (odd) and 67 (a prime: its FFT costs as much as the direct DFT, which it keeps),
  // each against the general layout's sparse sums, which no transform touches.
  struct Case {
    std::size_t cCount;
    bool fft;
  };
  for (const Case& c : {Case{64, true}, Case{72, true}, Case{90, true}, Case{75, true}, Case{67, false}, Case{34, false}}) {
    const CGammaMatrix grid = makeGridMatrix(c.cCount, 19, 0.0, 180.0);
    CAPTURE(grid.toString());
    const CGammaMatrix input = randomValues(grid, 20261226u);
    const AngularSmoother periodic(grid, 20.0), general(grid, 20.0, SmoothingLayout::General);
    REQUIRE(periodic.spectral());
    CHECK(periodic.fft() == c.fft);
    CHECK_FALSE(general.fft());
    CHECK(maxRelativeDifference(periodic.apply(input), general.apply(input)) < 1e-12);
  }
  // Narrow kernels stay direct whatever the grid; on 360 × 19 a wide one goes through the FFT.
  const CGammaMatrix wide = makeGridMatrix(360, 19, 0.0, 180.0);
  const CGammaMatrix input = randomValues(wide, 7u);
  const AngularSmoother fine(wide, 0.5), broad(wide, 20.0), reference(wide, 20.0, SmoothingLayout::General);
  CHECK_FALSE(fine.spectral());
  CHECK(broad.fft());
  CHECK(maxRelativeDifference(broad.apply(input), reference.apply(input)) < 1e-12);
  // The spectral form holds its pair spectra alone (at most 19 × 19 pairs of 181 frequencies):
  // the direct form's entries it was built from, and the DFT's tables, are released (helper-84:
  // their capacity stayed, 3× the spectra on 360 × 181).
  CHECK(broad.bytes() <= 19u * 19u * (181u + 1u) * sizeof(double) + 20u * sizeof(std::size_t));
  CHECK(broad.bytes() > 0u);
}

TEST_CASE("AngularSmoother: smoothing commutes with turning the distribution in C, also at the 3 sigma cut") {
  // On this grid many pairs lie exactly 3σ apart (γ steps of 3.75°, C steps of 360°/34): they
  // must be kept or cut alike in every C row, whatever the rounding of cos θ.
  const CGammaMatrix grid = makeGridMatrix(34, 25, 0.0, 90.0);
  const CGammaMatrix input = randomValues(grid, 7u);
  for (SmoothingLayout layout : {SmoothingLayout::Automatic, SmoothingLayout::General}) {
    for (double sigma : {2.5, 5.0, 20.0, 60.0}) {
      CAPTURE(sigma);
      const AngularSmoother smoother(grid, sigma, layout);
      for (std::size_t steps : {1u, 5u, 17u}) {
        CAPTURE(steps);
        CHECK(maxRelativeDifference(smoother.apply(rotateC(input, steps)), rotateC(smoother.apply(input), steps)) < 1e-12);
      }
    }
  }
}

TEST_CASE("AngularSmoother: a non-uniform C grid takes the general layout, keeps constants and means") {
  CGammaMatrix grid;
  grid.cAngles = {0.0, 15.0, 30.0, 60.0, 90.0, 135.0, 180.0, 240.0, 300.0, 330.0};
  grid.gammaAngles = makeGridMatrix(1, 19, 0.0, 90.0).gammaAngles;
  grid.values.assign(grid.cCount() * grid.gammaCount(), 79.577);
  const CGammaMatrix input = randomValues(grid, 99u);
  const auto [lowest, highest] = std::minmax_element(input.values.begin(), input.values.end());
  for (double sigma : {5.0, 20.0}) {
    CAPTURE(sigma);
    const AngularSmoother smoother(grid, sigma);
    CHECK_FALSE(smoother.periodic());
    for (double v : smoother.apply(grid).values) CHECK(v == doctest::Approx(79.577).epsilon(1e-12));
    // Each cell becomes a weighted mean: within the input's range, and not the input itself.
    const CGammaMatrix smoothed = smoother.apply(input);
    CHECK(*std::min_element(smoothed.values.begin(), smoothed.values.end()) >= *lowest);
    CHECK(*std::max_element(smoothed.values.begin(), smoothed.values.end()) <= *highest);
    CHECK(maxRelativeDifference(smoothed, input) > 0.01);
  }
}
