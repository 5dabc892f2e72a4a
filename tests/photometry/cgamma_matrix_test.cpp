#include "photometry/cgamma_matrix.h"

#include <doctest/doctest.h>

#include <cmath>
#include <numeric>
#include <random>

using namespace reflector;

namespace {
double sum(const std::vector<double>& values) { return std::accumulate(values.begin(), values.end(), 0.0); }
}  // namespace

TEST_CASE("direction and (C, gamma) follow the project conventions") {
  auto nadir = directionFromCGamma(0, 0);
  CHECK(nadir.z == doctest::Approx(-1.0));
  auto x = directionFromCGamma(0, 90);
  CHECK(x.x == doctest::Approx(1.0));
  auto y = directionFromCGamma(90, 90);
  CHECK(y.y == doctest::Approx(1.0));
  CHECK(directionFromCGamma(0, 180).z == doctest::Approx(1.0));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> cDist(0, 360), gDist(0.5, 179.5);
  for (int k = 0; k < 1000; ++k) {
    double c = cDist(rng), g = gDist(rng);
    auto angles = cGammaFromDirection(directionFromCGamma(c, g) * 3.0);
    CHECK(angles.cDeg == doctest::Approx(c).epsilon(1e-9));
    CHECK(angles.gammaDeg == doctest::Approx(g).epsilon(1e-9));
  }
}

TEST_CASE("cell solid angles partition the sphere") {
  for (auto [s, t] : {std::pair<std::size_t, std::size_t>{1, 2}, {4, 5}, {34, 25}, {36, 37}, {360, 181}, {7, 13}}) {
    CGammaMatrix m = makeGridMatrix(s, t);
    INFO(m.toString());
    CHECK(sum(cellSolidAngles(m)) == doctest::Approx(4 * kPi).epsilon(1e-12));
    CHECK(cellSolidAngle(m, s - 1, t / 2) == doctest::Approx(cellSolidAngles(m)[(s - 1) * t + t / 2]));
  }
  // Uneven C steps still partition [0, 360).
  CGammaMatrix uneven = makeGridMatrix(1, 19);
  uneven.cAngles = {0, 10, 45, 90, 200, 300};
  uneven.values.assign(6 * 19, 0);
  CHECK(sum(cellSolidAngles(uneven)) == doctest::Approx(4 * kPi).epsilon(1e-12));
}

TEST_CASE("an isotropic 1000 lm matrix integrates to 1000 lm on coarse and fine grids") {
  const double intensity = 1000.0 / (4 * kPi);
  for (auto [s, t] : {std::pair<std::size_t, std::size_t>{4, 3}, {12, 7}, {36, 37}, {72, 181}, {360, 361}}) {
    CGammaMatrix m = makeGridMatrix(s, t, 0, 180, intensity);
    FluxSplit split = fluxSplit(m);
    CHECK(luminousFlux(m) == doctest::Approx(1000).epsilon(1e-3));
    CHECK(split.total == doctest::Approx(1000).epsilon(1e-3));
    CHECK(split.downward == doctest::Approx(500).epsilon(1e-3));
    CHECK(split.upward == doctest::Approx(500).epsilon(1e-3));
  }
  // γ grid with no node at 90° (cells straddle the horizon and are split there).
  CGammaMatrix odd = makeGridMatrix(8, 10, 0, 180, intensity);
  CHECK(fluxSplit(odd).downward == doctest::Approx(500).epsilon(1e-9));
  // A lower hemisphere that ends at 90° holds half the flux when its last cell is split too.
  CGammaMatrix lower = makeGridMatrix(24, 19, 0, 90, intensity);
  CHECK(fluxSplit(lower).downward == doctest::Approx(500).epsilon(1e-9));
}

TEST_CASE("gamma cells end half a step beyond an end angle that is not a pole") {
  CGammaMatrix m = makeGridMatrix(4, 3, 10, 30);
  CellBounds first = cellBounds(m, 0, 0), last = cellBounds(m, 0, 2);
  CHECK(first.gammaLoDeg == doctest::Approx(5));
  CHECK(last.gammaHiDeg == doctest::Approx(35));
  CHECK(cellBounds(m, 0, 1).gammaLoDeg == doctest::Approx(15));
  CHECK(first.cLoDeg == doctest::Approx(-45));
  CHECK(first.cHiDeg == doctest::Approx(45));
}

TEST_CASE("locateCell finds the cell of a direction, wrapping in C") {
  CGammaMatrix m = makeGridMatrix(36, 19, 0, 180);
  CellIndex cell{};
  REQUIRE(locateCell(m, 356, 3, cell));
  CHECK(cell.cIndex == 0);
  CHECK(cell.gammaIndex == 0);
  REQUIRE(locateCell(m, 4.9, 180, cell));
  CHECK(cell.cIndex == 0);
  CHECK(cell.gammaIndex == 18);
  REQUIRE(locateCell(m, 15.1, 95.1, cell));
  CHECK(cell.cIndex == 2);
  CHECK(cell.gammaIndex == 10);
  CGammaMatrix lower = makeGridMatrix(36, 19, 0, 90);
  CHECK_FALSE(locateCell(lower, 0, 93, cell));
  // Every cell found for random directions holds the direction inside its bounds.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> cDist(0, 360), gDist(0, 180);
  CGammaMatrix uneven = makeGridMatrix(1, 7, 0, 180);
  uneven.cAngles = {20, 50, 170, 300};
  uneven.values.assign(4 * 7, 0);
  for (int k = 0; k < 2000; ++k) {
    double c = cDist(rng), g = gDist(rng);
    REQUIRE(locateCell(uneven, c, g, cell));
    CellBounds b = cellBounds(uneven, cell.cIndex, cell.gammaIndex);
    double shifted = c;
    if (shifted < b.cLoDeg) shifted += 360;
    if (shifted >= b.cHiDeg) shifted -= 360;
    CHECK(shifted >= b.cLoDeg);
    CHECK(shifted <= b.cHiDeg);
    CHECK(g >= b.gammaLoDeg);
    CHECK(g <= b.gammaHiDeg);
  }
}

TEST_CASE("interpolation reproduces nodes and is continuous across C = 360 and at both poles") {
  CGammaMatrix m = makeGridMatrix(12, 7, 0, 180);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> value(0, 100);
  for (double& v : m.values) v = value(rng);
  // Without pole correction the pole rows differ along C; interpolation must still be continuous.
  for (std::size_t i = 0; i < m.cCount(); ++i)
    for (std::size_t j = 1; j + 1 < m.gammaCount(); ++j)
      CHECK(interpolate(m, m.cAngles[i], m.gammaAngles[j]) == doctest::Approx(m.at(i, j)));
  for (double g : {1.0, 45.0, 91.0, 179.0}) {
    CHECK(interpolate(m, 359.9999999, g) == doctest::Approx(interpolate(m, 0.0, g)).epsilon(1e-6));
    CHECK(interpolate(m, -1e-9, g) == doctest::Approx(interpolate(m, 0.0, g)).epsilon(1e-6));
  }
  for (double c : {0.0, 33.0, 181.0, 359.0}) {
    double north = interpolate(m, c, 180.0), south = interpolate(m, c, 0.0);
    CHECK(interpolate(m, c, 1e-7) == doctest::Approx(south).epsilon(1e-6));
    CHECK(interpolate(m, c, 180.0 - 1e-7) == doctest::Approx(north).epsilon(1e-6));
    CHECK(north == doctest::Approx(interpolate(m, 0.0, 180.0)));  // one value at the pole
  }
}

TEST_CASE("pole correction sets pole rows to their C-average") {
  CGammaMatrix m = makeGridMatrix(4, 3, 0, 180);
  m.values = {1, 5, 9, 2, 5, 8, 3, 5, 7, 6, 5, 4};
  correctPoles(m);
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK(m.at(i, 0) == doctest::Approx(3.0));
    CHECK(m.at(i, 2) == doctest::Approx(7.0));
  }
  CHECK(m.at(0, 1) == 5);
}

TEST_CASE("the average over C keeps each gamma zone's flux and is the same in every C plane") {
  // Uneven C cells (0, 30, 180, 270): the mean is weighted by their solid angles.
  CGammaMatrix m;
  m.cAngles = {0, 30, 180, 270};
  m.gammaAngles = {0, 45, 90, 135, 180};
  m.values.resize(20);
  for (std::size_t k = 0; k < m.values.size(); ++k) m.values[k] = 1.0 + static_cast<double>((7 * k) % 11);
  const CGammaMatrix averaged = averagedOverC(m);
  const std::vector<double> omega = cellSolidAngles(m);
  for (std::size_t j = 0; j < 5; ++j) {
    double before = 0.0, after = 0.0;
    for (std::size_t i = 0; i < 4; ++i) {
      before += m.at(i, j) * omega[i * 5 + j];
      after += averaged.at(i, j) * omega[i * 5 + j];
      CHECK(averaged.at(i, j) == averaged.at(0, j));
    }
    CHECK(after == doctest::Approx(before).epsilon(1e-12));
  }
  CHECK(averaged.at(0, 1) != doctest::Approx((m.at(0, 1) + m.at(1, 1) + m.at(2, 1) + m.at(3, 1)) / 4.0));  // weighted, not plain
  CHECK(averagedOverC(averaged).values == averaged.values);  // bit for bit
}

TEST_CASE("resampling a smooth distribution keeps its flux") {
  CGammaMatrix m = makeGridMatrix(72, 181, 0, 180);
  for (std::size_t i = 0; i < m.cCount(); ++i)
    for (std::size_t j = 0; j < m.gammaCount(); ++j)
      m.at(i, j) = 100.0 * std::pow(std::cos(radians(m.gammaAngles[j] / 2)), 2) + 10 * std::cos(radians(m.cAngles[i]));
  correctPoles(m);
  CGammaMatrix fine = resample(m, makeGridMatrix(144, 1).cAngles, makeGridMatrix(1, 361).gammaAngles);
  CHECK(luminousFlux(fine) == doctest::Approx(luminousFlux(m)).epsilon(1e-3));
  CGammaMatrix same = resample(m, m.cAngles, m.gammaAngles);
  CHECK(error2(same, m) == doctest::Approx(0.0).epsilon(1e-12));
}

TEST_CASE("error2 follows equation (1) and its relative form") {
  CGammaMatrix target = makeGridMatrix(36, 19, 0, 180, 10.0);
  CGammaMatrix candidate = target;
  CHECK(error2(candidate, target) == 0.0);
  scale(candidate, 1.5);
  // Constant difference 5 over the whole sphere: sqrt(4π × 25).
  CHECK(error2(candidate, target) == doctest::Approx(std::sqrt(4 * kPi * 25.0)));
  CHECK(relativeError2(candidate, target) == doctest::Approx(0.5));
  CGammaMatrix zero = makeGridMatrix(36, 19, 0, 180, 0.0);
  CHECK(relativeError2(zero, target) == doctest::Approx(1.0));
  // A candidate on another grid is interpolated at the target's angles.
  CGammaMatrix other = makeGridMatrix(72, 37, 0, 180, 15.0);
  CHECK(error2(other, target) == doctest::Approx(std::sqrt(4 * kPi * 25.0)));
}

TEST_CASE("error2Split parts Error_2 in quadrature into the C-averaged error and the C ripple") {
  const CGammaMatrix target = makeGridMatrix(36, 19, 0, 180, 10.0);
  // A difference the same in every C: all of it C average.
  CGammaMatrix offset = target;
  scale(offset, 1.5);
  Error2Split split = error2Split(offset, target);
  CHECK(split.cAverage == doctest::Approx(error2(offset, target)));
  CHECK(split.ripple == doctest::Approx(0.0).epsilon(1e-12));
  // A difference of cos 2C (mean 0 over every row): all of it ripple.
  CGammaMatrix wave = target;
  for (std::size_t i = 0; i < wave.cCount(); ++i)
    for (std::size_t j = 0; j < wave.gammaCount(); ++j) wave.at(i, j) += 3.0 * std::cos(2.0 * wave.cAngles[i] * kPi / 180.0);
  split = error2Split(wave, target);
  CHECK(split.cAverage == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(split.ripple == doctest::Approx(error2(wave, target)));
  // Both: the parts add in quadrature to Error_2 (here to 4 pi (2^2 + 3^2 / 2)).
  CGammaMatrix both = wave;
  for (double& value : both.values) value += 2.0;
  split = error2Split(both, target);
  CHECK(std::hypot(split.cAverage, split.ripple) == doctest::Approx(error2(both, target)).epsilon(1e-12));
  CHECK(split.cAverage == doctest::Approx(std::sqrt(4 * kPi * 4.0)).epsilon(1e-9));
  CHECK(split.ripple == doctest::Approx(std::sqrt(4 * kPi * 4.5)).epsilon(1e-9));
}

TEST_CASE("validateMatrix refuses unsorted, out-of-range and negative data") {
  CGammaMatrix m = makeGridMatrix(4, 3);
  CHECK_NOTHROW(validateMatrix(m, "m"));
  CGammaMatrix bad = m;
  bad.cAngles[2] = bad.cAngles[1];
  CHECK_THROWS_WITH(validateMatrix(bad, "m"), doctest::Contains("ascending"));
  bad = m;
  bad.gammaAngles[2] = 181;
  CHECK_THROWS_WITH(validateMatrix(bad, "m"), doctest::Contains("outside"));
  bad = m;
  bad.values[3] = -1;
  CHECK_THROWS_WITH(validateMatrix(bad, "m"), doctest::Contains("negative"));
}

TEST_CASE("validateMatrix refuses an intensity above kMaxIntensity, accepts it at the bound") {
  CGammaMatrix m = makeGridMatrix(4, 3);
  m.values[5] = kMaxIntensity;
  CHECK_NOTHROW(validateMatrix(m, "m"));
  m.values[5] = 1e308;  // its flux would be inf
  CHECK_THROWS_WITH(validateMatrix(m, "m"), doctest::Contains("m: intensity at C index 1, gamma index 2 is above 1e12"));
}

TEST_CASE("interpolate is bilinear between nodes and wraps in C; error2 weights a cell by the root of its solid angle") {
  CGammaMatrix m;
  m.cAngles = {0, 30, 90, 200};
  m.gammaAngles = {0, 40, 100, 180};
  for (double c : m.cAngles)
    for (double g : m.gammaAngles) m.values.push_back(g == 0 || g == 180 ? 7.0 : 10.0 + c + 3.0 * g);
  // Inside the brackets the value is bilinear: at C = 50 (1/3 from 30 to 90), γ = 70 (half way 40..100).
  CHECK(interpolate(m, 50.0, 70.0) == doctest::Approx(10.0 + 50.0 + 3.0 * 70.0));
  // Wrapping: C = 300 is 100/160 of the way from 200 to 360.
  CHECK(interpolate(m, 300.0, 40.0) == doctest::Approx(10.0 + 120.0 + 200.0 * 60.0 / 160.0));
  CGammaMatrix target = makeGridMatrix(12, 7, 0, 180, 10.0), candidate = target;
  candidate.at(3, 2) += 4.0;
  CHECK(error2(candidate, target) == doctest::Approx(4.0 * std::sqrt(cellSolidAngles(target)[3 * 7 + 2])));
}

TEST_CASE("resampleByCells keeps the flux onto a coarser grid, where resample point-samples it") {
  // I = 100 + 80 cos C (1 + cos γ)/2: 24 C planes × 19 γ rows over the sphere.
  CGammaMatrix m = makeGridMatrix(24, 19, 0.0, 180.0, 0.0);
  for (std::size_t i = 0; i < m.cCount(); ++i) {
    for (std::size_t j = 0; j < m.gammaCount(); ++j) {
      m.at(i, j) = 100.0 + 80.0 * std::cos(radians(m.cAngles[i])) * 0.5 * (1.0 + std::cos(radians(m.gammaAngles[j])));
    }
  }
  correctPoles(m);
  const double flux = luminousFlux(m);
  // One C plane: the C average (100 cd in every row), not the C = 0 plane (up to 180 cd).
  const CGammaMatrix plane = resampleByCells(m, {0.0}, m.gammaAngles, false);
  for (std::size_t j = 0; j < plane.gammaCount(); ++j) CHECK(plane.at(0, j) == doctest::Approx(100.0).epsilon(1e-9));
  CHECK(luminousFlux(plane) == doctest::Approx(flux).epsilon(1e-9));
  CHECK(luminousFlux(resample(m, {0.0}, m.gammaAngles)) > 1.3 * flux);
  // 90° C steps and 30° γ steps: each cell's mean, the flux kept to the midpoint rule's 1e-3.
  const std::vector<double> gamma30 = {0, 30, 60, 90, 120, 150, 180};
  const CGammaMatrix coarse = resampleByCells(m, {0, 90, 180, 270}, gamma30, false);
  CHECK(luminousFlux(coarse) == doctest::Approx(flux).epsilon(1e-3));
  // An uneven source (1° steps to 60°, 10° beyond: a narrow beam at 12°) onto 5° and 6° steps:
  // the cells holding several source rows are averaged (point samples gave −15 % and +27 %).
  CGammaMatrix beam;
  beam.cAngles = {0, 90, 180, 270};
  for (int g = 0; g <= 60; ++g) beam.gammaAngles.push_back(g);
  for (int g = 70; g <= 180; g += 10) beam.gammaAngles.push_back(g);
  for (std::size_t i = 0; i < 4; ++i) {
    for (double g : beam.gammaAngles) beam.values.push_back(5.0 + 2000.0 * std::exp(-0.5 * std::pow((g - 12.0) / 1.5, 2)));
  }
  for (double step : {5.0, 6.0}) {
    CAPTURE(step);
    std::vector<double> rows;
    for (double g = 0.0; g < 180.0 - 1e-9; g += step) rows.push_back(g);
    rows.push_back(180.0);
    CHECK(luminousFlux(resampleByCells(beam, beam.cAngles, rows, false)) == doctest::Approx(luminousFlux(beam)).epsilon(2e-3));
  }
  // Whole halvings put source angles on the cells' edges: still averaged (a 1° table lit at 45°
  // alone read 0 lm at a 2° step, alternating rows twice their flux, C lit at 350° nothing at a
  // 20° C step), and light ends where the source's last cell does (a 0–80° table of 10° rows
  // gained 9.5 % onto 20° rows, whose last cell reaches 90°).
  auto rowsEvery = [](double step, double last) {
    std::vector<double> rows;
    for (double g = 0.0; g < last - 1e-9; g += step) rows.push_back(g);
    rows.push_back(last);
    return rows;
  };
  CGammaMatrix spike = makeGridMatrix(4, 181, 0.0, 180.0, 0.0), alternating = spike;
  for (std::size_t i = 0; i < 4; ++i) {
    spike.at(i, 45) = 1000.0;
    for (std::size_t j = 1; j < 180; j += 2) alternating.at(i, j) = 1000.0;
  }
  for (double step : {2.0, 3.0, 4.0, 5.0, 10.0}) {
    CAPTURE(step);
    CHECK(luminousFlux(resampleByCells(spike, spike.cAngles, rowsEvery(step, 180.0), false)) ==
          doctest::Approx(luminousFlux(spike)).epsilon(1e-9));
    CHECK(luminousFlux(resampleByCells(alternating, alternating.cAngles, rowsEvery(step, 180.0), false)) ==
          doctest::Approx(luminousFlux(alternating)).epsilon(1e-9));
  }
  CGammaMatrix lit350 = makeGridMatrix(36, 19, 0.0, 180.0, 0.0);
  for (std::size_t j = 1; j + 1 < 19; ++j) lit350.at(35, j) = 500.0;
  std::vector<double> c20;
  for (int c = 0; c < 360; c += 20) c20.push_back(c);
  CHECK(luminousFlux(resampleByCells(lit350, c20, lit350.gammaAngles, false)) == doctest::Approx(luminousFlux(lit350)).epsilon(1e-9));
  const CGammaMatrix to80 = makeGridMatrix(8, 9, 0.0, 80.0, 100.0);
  for (double step : {20.0, 40.0, 80.0}) {
    CAPTURE(step);
    CHECK(luminousFlux(resampleByCells(to80, to80.cAngles, rowsEvery(step, 80.0), false)) ==
          doctest::Approx(luminousFlux(to80)).epsilon(1e-9));
  }
  // Onto a finer grid it interpolates, as resample does.
  const CGammaMatrix fine = makeGridMatrix(48, 37, 0.0, 180.0, 0.0);
  CHECK(resampleByCells(m, fine.cAngles, fine.gammaAngles, false).values == resample(m, fine.cAngles, fine.gammaAngles).values);
  CHECK(resampleByCells(m, fine.cAngles, fine.gammaAngles, true).horizonBounded);
}

TEST_CASE("forEachCellMidpointDirection visits the directions of forEachCellMidpoint's midpoints, to the bit") {
  const CGammaMatrix grid = makeGridMatrix(7, 9, 0.0, 180.0);
  for (int n : {1, 2, 6, 12}) {
    for (std::size_t i = 0; i < grid.cCount(); ++i) {
      for (std::size_t j = 0; j < grid.gammaCount(); ++j) {
        const CellBounds bounds = cellBounds(grid, i, j);
        std::vector<Vec3> expected, visited;
        forEachCellMidpoint(bounds, n, [&](double cDeg, double gammaDeg) { expected.push_back(directionFromCGamma(cDeg, gammaDeg)); });
        forEachCellMidpointDirection(bounds, n, [&](const Vec3& d) { visited.push_back(d); });
        REQUIRE(visited.size() == expected.size());
        for (std::size_t k = 0; k < visited.size(); ++k) {
          CHECK(visited[k].x == expected[k].x);
          CHECK(visited[k].y == expected[k].y);
          CHECK(visited[k].z == expected[k].z);
        }
      }
    }
  }
}

TEST_CASE("spreadAngle: beam and field angles of cos^n distributions, an uplight about the zenith, none for a flat one") {
  // I = 1000 cos^n γ below the horizon on a 1° grid: the intensity falls to f of its peak at
  // γ = acos(f^(1/n)), so the spread is twice that (within the grid's linear interpolation).
  for (int n : {1, 10}) {
    CAPTURE(n);
    CGammaMatrix m = makeGridMatrix(36, 91, 0.0, 90.0);
    m.horizonBounded = true;
    for (std::size_t i = 0; i < m.cCount(); ++i)
      for (std::size_t j = 0; j < m.gammaCount(); ++j) m.at(i, j) = 1000.0 * std::pow(std::cos(radians(m.gammaAngles[j])), n);
    for (double fraction : {0.5, 0.1}) {
      CAPTURE(fraction);
      const double expected = 2.0 * degrees(std::acos(std::pow(fraction, 1.0 / n)));
      for (double c : {0.0, 90.0, 45.0}) {
        const std::optional<double> spread = spreadAngle(m, c, fraction);
        REQUIRE(spread.has_value());
        CHECK(*spread == doctest::Approx(expected).epsilon(0.002));
      }
    }
  }
  // Spread unevenly: 20° each side of the nadir in C0-C180, 40° towards C90, 10° towards C270.
  CGammaMatrix spot = makeGridMatrix(4, 181, 0.0, 180.0);
  for (std::size_t i = 0; i < 4; ++i) {
    const double halfWidth = i == 0 || i == 2 ? 20.0 : i == 1 ? 40.0 : 10.0;
    for (std::size_t j = 0; j < spot.gammaCount(); ++j) spot.at(i, j) = spot.gammaAngles[j] <= halfWidth ? 500.0 : 0.0;
  }

  CHECK(*spreadAngle(spot, 0.0, 0.5) == doctest::Approx(41.0).epsilon(0.01));  // (each edge halfway to the next 1° row)
  CHECK(*spreadAngle(spot, 90.0, 0.5) == doctest::Approx(51.0).epsilon(0.01));
  // An uplight: the beam about the zenith, across θ = ±180°.
  CGammaMatrix up = makeGridMatrix(8, 181, 0.0, 180.0);
  for (std::size_t i = 0; i < up.cCount(); ++i)
    for (std::size_t j = 0; j < up.gammaCount(); ++j) up.at(i, j) = std::max(0.0, -1000.0 * std::cos(radians(up.gammaAngles[j])));
  CHECK(*spreadAngle(up, 0.0, 0.5) == doctest::Approx(120.0).epsilon(0.002));
  // Nothing falls that far: none.
  CHECK_FALSE(spreadAngle(makeGridMatrix(8, 19, 0.0, 180.0, 100.0), 0.0, 0.5).has_value());
  CHECK_FALSE(spreadAngle(makeGridMatrix(8, 19, 0.0, 180.0, 0.0), 0.0, 0.5).has_value());
}
