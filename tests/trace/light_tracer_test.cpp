#include "trace/light_tracer.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "trace/test_meshes.h"

using namespace reflector;

namespace {

Material mirror(double reflectance) {
  Material m;
  m.reflectance = reflectance;
  return m;
}

Material phongMaterial(double diffuse, double specular, double exponent) {
  Material m;
  m.model = MaterialModel::Phong;
  m.diffuse = diffuse;
  m.specular = specular;
  m.exponent = exponent;
  return m;
}

Lamp isotropicLamp(double flux, Vec3 position = Vec3(0.0)) {
  Lamp lamp;
  lamp.fluxLm = flux;
  lamp.positionMm = position;
  return lamp;
}

// Mean of z² = ((x − expected) / σ)² over the cells where expected(i, j) is defined.
struct Agreement {
  int cells = 0, beyondFiveSigma = 0;
  double meanZSquared = 0;
};
template <class Expected>
Agreement compareCells(const TraceResult& result, Expected expected) {
  Agreement agreement;
  for (std::size_t i = 0; i < result.farField.cCount(); ++i) {
    for (std::size_t j = 0; j < result.farField.gammaCount(); ++j) {
      double value = 0;
      if (!expected(i, j, value)) continue;
      double sigma = result.standardError.at(i, j);
      double z = (result.farField.at(i, j) - value) / sigma;
      ++agreement.cells;
      agreement.meanZSquared += z * z;
      if (!(std::abs(z) < 5.0)) ++agreement.beyondFiveSigma;
    }
  }
  agreement.meanZSquared /= std::max(1, agreement.cells);
  return agreement;
}

// An independent brute-force light tracer: Möller–Trumbore against every triangle, an
// isotropic point lamp, a two-sided mirror, std::mt19937_64, no Russian roulette. Returns
// the flux per cell of grid (lm) and, per cell, the flux of each of `batches` batches.
struct BruteForceResult {
  std::vector<double> cellFlux;
  std::vector<std::vector<double>> batchFlux;
};
BruteForceResult bruteForceTrace(const TriangleMeshView& mesh, const Vec3& lampPosition, double flux,
                                 double reflectance, std::size_t rays, int batches, int maxBounces,
                                 const CGammaMatrix& grid) {
  std::mt19937_64 generator(2024);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  BruteForceResult result;
  result.cellFlux.assign(grid.values.size(), 0.0);
  result.batchFlux.assign(batches, result.cellFlux);
  const double perRay = flux / static_cast<double>(rays);
  for (std::size_t ray = 0; ray < rays; ++ray) {
    double z = 1.0 - 2.0 * uniform(generator), phi = 2.0 * kPi * uniform(generator);
    double r = std::sqrt(1.0 - z * z);
    Vec3 origin = lampPosition, direction(r * std::cos(phi), r * std::sin(phi), z);
    double carried = perRay;
    int previous = -1;
    for (int bounce = 0; bounce <= maxBounces + 1; ++bounce) {
      double nearest = std::numeric_limits<double>::infinity();
      int hitTriangle = -1;
      for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
        if (static_cast<int>(t) == previous) continue;
        Vec3 v0 = mesh.vertex(mesh.indices[3 * t]), v1 = mesh.vertex(mesh.indices[3 * t + 1]);
        Vec3 v2 = mesh.vertex(mesh.indices[3 * t + 2]);
        Vec3 e1 = v1 - v0, e2 = v2 - v0, p = glm::cross(direction, e2);
        double determinant = glm::dot(e1, p);
        if (std::abs(determinant) < 1e-14) continue;
        Vec3 s = origin - v0;
        double u = glm::dot(s, p) / determinant;
        if (u < 0.0 || u > 1.0) continue;
        Vec3 q = glm::cross(s, e1);
        double v = glm::dot(direction, q) / determinant;
        if (v < 0.0 || u + v > 1.0) continue;
        double distance = glm::dot(e2, q) / determinant;
        if (distance > 1e-9 && distance < nearest) {
          nearest = distance;
          hitTriangle = static_cast<int>(t);
        }
      }
      if (hitTriangle < 0) {
        CGammaAngles angles = cGammaFromDirection(direction);
        CellIndex cell;
        if (locateCell(grid, angles.cDeg, angles.gammaDeg, cell)) {
          std::size_t k = cell.cIndex * grid.gammaCount() + cell.gammaIndex;
          result.cellFlux[k] += carried;
          result.batchFlux[ray * batches / rays][k] += carried;
        }
        break;
      }
      if (bounce == maxBounces) break;
      const std::size_t t = static_cast<std::size_t>(hitTriangle);
      Vec3 v0 = mesh.vertex(mesh.indices[3 * t]), v1 = mesh.vertex(mesh.indices[3 * t + 1]);
      Vec3 v2 = mesh.vertex(mesh.indices[3 * t + 2]);
      Vec3 normal = glm::normalize(glm::cross(v1 - v0, v2 - v0));
      origin += nearest * direction;
      direction -= 2.0 * glm::dot(direction, normal) * normal;
      carried *= reflectance;
      previous = hitTriangle;
    }
  }
  return result;
}

}  // namespace

TEST_CASE("LightTracer: with no reflector every cell holds Φ/4π within its error bar") {
  TraceOptions options;
  options.rays = 400000;
  options.batches = 32;
  options.seed = 17;
  options.grid = makeGridMatrix(24, 19);
  TraceResult result = traceFarField(TriangleMeshView{}, isotropicLamp(1000.0), mirror(0.9), options);
  const double expected = 1000.0 / (4.0 * kPi);
  Agreement agreement = compareCells(result, [&](std::size_t, std::size_t, double& value) {
    value = expected;
    return true;
  });
  CHECK(agreement.cells == 24 * 19);
  CHECK(agreement.beyondFiveSigma == 0);
  CHECK(agreement.meanZSquared > 0.7);
  CHECK(agreement.meanZSquared < 1.4);
  // The batch-means bar matches the binomial standard error Φ/N sqrt(N p (1 − p)) / ω.
  std::vector<double> omega = cellSolidAngles(options.grid);
  double ratioSum = 0.0;
  int ratioCells = 0;
  for (std::size_t k = 0; k < omega.size(); ++k) {
    if (options.grid.gammaAngles[k % 19] == 0.0 || options.grid.gammaAngles[k % 19] == 180.0) continue;
    double p = omega[k] / (4.0 * kPi), n = static_cast<double>(options.rays);
    double binomial = 1000.0 / n * std::sqrt(n * p * (1.0 - p)) / omega[k];
    ratioSum += result.standardError.values[k] / binomial;
    ++ratioCells;
  }
  CHECK(ratioSum / ratioCells == doctest::Approx(1.0).epsilon(0.05));
  CHECK(result.balance.escaped() == doctest::Approx(1000.0).epsilon(1e-12));
  CHECK(result.raysCast == options.rays);
}

TEST_CASE("LightTracer: with reflectance 1 the escaped flux equals the emitted flux") {
  TraceOptions options;
  options.rays = 100000;
  options.seed = 3;
  for (const TriangleMeshView& mesh : {test::horizontalPlane(80.0, 20.0, 7), test::paraboloidLattice(24, 100.0, 50.0, 50.0)}) {
    TraceResult result = traceFarField(mesh, isotropicLamp(2500.0), mirror(1.0), options);
    CAPTURE(result.balance.toString());
    CHECK(std::abs(result.balance.escaped() - 2500.0) < 1e-9 * 2500.0);
    CHECK(result.balance.absorbed == 0.0);
    CHECK(result.balance.cutAtMaxBounces == 0.0);
    CHECK(std::abs(luminousFlux(result.farField) - 2500.0) < 1e-9 * 2500.0);
    CHECK(result.raysCast > options.rays);  // some paths reflect
  }
}

TEST_CASE("LightTracer: the flux balance closes for a lossy Phong reflector with roulette and cuts") {
  const Material phong = phongMaterial(0.4, 0.5, 8.0);
  TraceOptions options;
  options.rays = 60000;
  options.maxBounces = 3;
  options.rouletteStartBounce = 2;
  // A deep dish traps light: many paths need several bounces, some are cut.
  TraceResult result =
      traceFarField(test::paraboloidLattice(16, 60.0, 10.0, 150.0), isotropicLamp(1000.0, Vec3(0, 0, 60)), phong,
                    options);
  CAPTURE(result.balance.toString());
  CHECK(std::abs(result.balance.residual()) < 1e-9 * 1000.0);
  CHECK(result.balance.cutAtMaxBounces > 0.0);
  CHECK(result.balance.absorbed > 0.0);
  CHECK(result.balance.escapedUpward > 0.0);
  // Roulette is unbiased: its net flux is zero within its noise. Over 8 other seeds it spreads
  // with a standard deviation of 0.46 lm (this seed: 0.79 lm), so 3 lm is ≈ 6.5σ; a survivor
  // boost of s^-0.6 instead of 1/s gives 18.5 lm.
  CHECK(std::abs(result.balance.rouletteNet) < 3.0);
}

TEST_CASE("LightTracer: Russian roulette's net flux is zero within its spread over seeds") {
  // The dish of the flux-balance case traced with 8 seeds: a t-test of rouletteNet's mean
  // against 0. |t| < 5 fails an unbiased roulette with odds of 2e-3 (t with 7 degrees of
  // freedom; the seeds are fixed, so the run is deterministic); a s^-0.6 boost gives t ≈ 90.
  const Lamp lamp = isotropicLamp(1000.0, Vec3(0, 0, 60));
  const LampSampler sampler(lamp);
  const TriangleMeshView dish = test::paraboloidLattice(16, 60.0, 10.0, 150.0);
  const Scene scene(dish);
  const Material phong = phongMaterial(0.4, 0.5, 8.0);
  const LightTracer tracer(scene, sampler, phong);  // (it keeps references: all named)
  TraceOptions options;
  options.rays = 60000;
  options.maxBounces = 3;
  options.rouletteStartBounce = 2;
  const int seeds = 8;
  double sum = 0.0, sumSquares = 0.0;
  for (int seed = 1; seed <= seeds; ++seed) {
    options.seed = 100 + static_cast<std::uint64_t>(seed);
    const double net = tracer.trace(options).balance.rouletteNet;
    sum += net;
    sumSquares += net * net;
  }
  const double mean = sum / seeds, sd = std::sqrt((sumSquares - seeds * mean * mean) / (seeds - 1));
  CAPTURE(mean);
  CAPTURE(sd);
  REQUIRE(sd > 0.0);
  CHECK(std::abs(mean) < 5.0 * sd / std::sqrt(static_cast<double>(seeds)));
}

TEST_CASE("LightTracer: a Lambertian plane's far field is Φ/4π + kd·Φ_int·cos γ/π, lit on its front or its back") {
  // A planar Lambertian reflector's intensity is its reflected flux · cos θ/π, however it is
  // lit. The square of half-width w at distance h from the lamp intercepts
  // Φ_int = Φ · 4 asin(w²/(w² + h²))/4π. Lit on its back (the lamp above a two-sided
  // material), the same lobe points up. Cells straddling the horizon are skipped.
  const double w = 40.0, h = 25.0, flux = 1000.0, kd = 0.6;
  const double intercepted = flux * 4.0 * std::asin(w * w / (w * w + h * h)) / (4.0 * kPi);
  // cos γ averaged over a cell's solid angle, γ in [g0, g1] degrees.
  auto meanCos = [](double g0, double g1) {
    const double a = radians(g0), b = radians(g1);
    return 0.5 * (std::sin(b) * std::sin(b) - std::sin(a) * std::sin(a)) / (std::cos(a) - std::cos(b));
  };
  TraceOptions options;
  options.rays = 400000;
  options.batches = 32;
  options.seed = 31;
  options.grid = makeGridMatrix(24, 19);
  for (bool back : {false, true}) {
    CAPTURE(back);
    TraceResult result = traceFarField(test::horizontalPlane(w, h), isotropicLamp(flux, Vec3(0, 0, back ? 2 * h : 0)),
                                       phongMaterial(kd, 0.0, 1.0), options);
    Agreement agreement = compareCells(result, [&](std::size_t i, std::size_t j, double& value) {
      const CellBounds b = cellBounds(options.grid, i, j);
      const bool lit = back ? b.gammaLoDeg >= 90.0 : b.gammaHiDeg <= 90.0;
      if (!lit) return false;
      value = flux / (4.0 * kPi) + kd * intercepted / kPi * std::abs(meanCos(b.gammaLoDeg, b.gammaHiDeg));
      return true;
    });
    CAPTURE(agreement.meanZSquared);
    CHECK(agreement.cells == 24 * 9);
    // z is (traced − exact)/(the cell's batch standard error); 216 cells: none beyond 5σ, and
    // mean z² is 1 within its spread (≈ √(2/216) ≈ 0.1, plus the bars' own 32-batch noise).
    CHECK(agreement.beyondFiveSigma == 0);
    CHECK(agreement.meanZSquared < 1.5);
    CHECK(agreement.meanZSquared > 0.6);
  }
}

TEST_CASE("LightTracer: a glossy plane sends down Φ/2 plus the flux it intercepts times its directional albedo") {
  // kd 0.3, ks 0.6, n 4 on a 200 × 200 mm plane 10 mm over the lamp: mostly oblique
  // incidence, where the mixture's weights matter. Everything reflected goes down, once:
  // escapedDownward = Φ/2 + Φ/4π ∫_square A(θi) dΩ, A = ∫ phongBrdf cos θo dω.
  const double w = 100.0, h = 10.0, flux = 1000.0;
  const Material material = phongMaterial(0.3, 0.6, 4.0);
  const Vec3 up(0, 0, 1);
  // A(θi) every 0.5° by the midpoint rule in (cos θo, φ), 200 × 200 nodes: the n = 4 lobe is
  // smooth, so the rule's error is far below the 0.05 % noise of the trace.
  const int table = 181, steps = 200;
  std::vector<double> albedo(table);
  for (int t = 0; t < table; ++t) {
    const double theta = radians(0.5 * t);
    const Vec3 incoming(std::sin(theta), 0.0, -std::cos(theta));
    double sum = 0.0;
    for (int a = 0; a < steps; ++a) {
      const double c = (a + 0.5) / steps, s = std::sqrt(1.0 - c * c);
      for (int q = 0; q < steps; ++q) {
        const double phi = 2.0 * kPi * (q + 0.5) / steps;
        sum += phongBrdf(material, incoming, Vec3(s * std::cos(phi), s * std::sin(phi), c), up) * c;
      }
    }
    albedo[t] = sum * 2.0 * kPi / (static_cast<double>(steps) * steps);
  }
  auto directionalAlbedo = [&](double theta) {
    const double x = degrees(theta) / 0.5;
    const int k = std::min(table - 2, static_cast<int>(x));
    const double f = x - k;
    return albedo[k] * (1.0 - f) + albedo[k + 1] * f;
  };
  // ∫ A dΩ over the square, dΩ = h dA / r³, midpoint rule on one quadrant (800² cells).
  const int n = 800;
  double reflected = 0.0;
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      const double x = w * (a + 0.5) / n, y = w * (b + 0.5) / n, r = std::sqrt(x * x + y * y + h * h);
      reflected += 4.0 * (w / n) * (w / n) * h / (r * r * r) * directionalAlbedo(std::acos(h / r));
    }
  }
  reflected *= flux / (4.0 * kPi);
  const double expected = 0.5 * flux + reflected;

  TraceOptions options;
  options.rays = 400000;
  options.batches = 32;
  options.seed = 5;
  options.grid = makeGridMatrix(24, 36, 2.5, 177.5);  // no cell straddles the horizon
  TraceResult result = traceFarField(test::horizontalPlane(w, h), isotropicLamp(flux), material, options);
  // The bar of the downward flux from the spread of the 32 batches' downward flux.
  const std::vector<double> omega = cellSolidAngles(options.grid);
  auto downward = [&](const CGammaMatrix& field) {
    double sum = 0.0;
    for (std::size_t k = 0; k < omega.size(); ++k) {
      if (options.grid.gammaAngles[k % options.grid.gammaCount()] < 90.0) sum += omega[k] * field.values[k];
    }
    return sum;
  };
  const double mean = downward(result.farField);
  double spread = 0.0;
  for (const CGammaMatrix& batch : result.batchFarFields) spread += (downward(batch) - mean) * (downward(batch) - mean);
  const double batches = static_cast<double>(result.batchFarFields.size());
  const double sigma = std::sqrt(spread / (batches * (batches - 1.0)));
  CAPTURE(expected);
  CAPTURE(result.balance.escapedDownward);
  CAPTURE(sigma);
  CHECK(mean == doctest::Approx(result.balance.escapedDownward).epsilon(1e-9));
  // Measured: expected 795.87 lm, traced 795.20, σ 0.52 (z = −1.3). 5σ from the batches.
  CHECK(std::abs(result.balance.escapedDownward - expected) < 5.0 * sigma);
}

TEST_CASE("LightTracer: a plane mirror over the lamp doubles the lower-hemisphere intensity it covers") {
  // Lamp at the origin, mirror z = 10 mm over [−20, 20]²: the downward direction (C, γ)
  // is also reached by the mirror image of the upward direction (C, 180° − γ), which hits
  // the mirror where 10 tan γ (|cos C|, |sin C|) stays within 100 mm.
  const double height = 10.0, halfWidth = 20.0, flux = 1000.0;
  TraceOptions options;
  options.rays = 400000;
  options.batches = 32;
  options.seed = 23;
  options.grid = makeGridMatrix(24, 37);
  TraceResult result = traceFarField(test::horizontalPlane(halfWidth, height), isotropicLamp(flux), mirror(1.0), options);
  auto covered = [&](double cDeg, double gammaDeg) {
    double reach = height * std::tan(radians(gammaDeg));
    return reach * std::abs(std::cos(radians(cDeg))) < halfWidth && reach * std::abs(std::sin(radians(cDeg))) < halfWidth;
  };
  // 1: fully covered, 0: fully uncovered, −1: mixed or straddling the horizon.
  auto coverage = [&](std::size_t i, std::size_t j) {
    CellBounds b = cellBounds(options.grid, i, j);
    if (b.gammaHiDeg > 90.0) return -1;
    int inside = 0, total = 0;
    for (int a = 0; a <= 4; ++a)
      for (int g = 0; g <= 4; ++g) {
        ++total;
        inside += covered(b.cLoDeg + (b.cHiDeg - b.cLoDeg) * a / 4.0, b.gammaLoDeg + (b.gammaHiDeg - b.gammaLoDeg) * g / 4.0);
      }
    return inside == total ? 1 : inside == 0 ? 0 : -1;
  };
  const double isotropic = flux / (4.0 * kPi);
  int doubled = 0, single = 0;
  Agreement agreement = compareCells(result, [&](std::size_t i, std::size_t j, double& value) {
    int c = coverage(i, j);
    if (c < 0) return false;
    value = c == 1 ? 2.0 * isotropic : isotropic;
    (c == 1 ? doubled : single) += 1;
    return true;
  });
  CHECK(doubled > 200);
  CHECK(single > 20);
  CHECK(agreement.beyondFiveSigma == 0);
  CHECK(agreement.meanZSquared > 0.6);
  CHECK(agreement.meanZSquared < 1.5);
  // The upper hemisphere the mirror covers is dark: exactly nothing escapes upward there.
  for (std::size_t i = 0; i < options.grid.cCount(); ++i) CHECK(result.farField.at(i, 36) == 0.0);
}

TEST_CASE("LightTracer: a paraboloid lattice with the lamp at its focus sends the reflected flux to nadir") {
  // Bound for an n × n lattice of spacing a on a paraboloid of focal length f: a facet's
  // normal differs from the surface normal at any of its points by at most κ_max · a√2 with
  // κ_max = 1/(2f), so the reflected ray leaves within a√2/f of nadir. Here n = 64, a = 200/63
  // mm, f = 50 mm: 5.1°. 95 % of the reflected flux must lie within that bound.
  const int n = 64;
  const double halfWidth = 100.0, focal = 50.0;
  const double boundDeg = degrees(2.0 * halfWidth / (n - 1) * std::sqrt(2.0) / focal);
  TriangleMeshView dish = test::paraboloidLattice(n, halfWidth, focal, focal);  // focus at the origin
  TraceOptions options;
  options.rays = 200000;
  options.grid = makeGridMatrix(36, 181);
  // The same seed with reflectance 0 traces the identical direct light; the difference is
  // the reflected light alone.
  TraceResult reflecting = traceFarField(dish, isotropicLamp(1000.0), mirror(1.0), options);
  TraceResult absorbing = traceFarField(dish, isotropicLamp(1000.0), mirror(0.0), options);
  std::vector<double> omega = cellSolidAngles(options.grid);
  auto nearNadirFraction = [&](const CGammaMatrix& withMirror, const CGammaMatrix& direct, double limitDeg) {
    double near = 0, total = 0;
    for (std::size_t k = 0; k < omega.size(); ++k) {
      double reflected = (withMirror.values[k] - direct.values[k]) * omega[k];
      total += reflected;
      if (cellBounds(options.grid, k / 181, k % 181).gammaHiDeg <= limitDeg + 1e-9) near += reflected;
    }
    return near / total;
  };
  double fraction = nearNadirFraction(reflecting.farField, absorbing.farField, std::ceil(boundDeg));
  std::vector<double> batchFractions;
  for (std::size_t b = 0; b < reflecting.batchFarFields.size(); ++b) {
    batchFractions.push_back(
        nearNadirFraction(reflecting.batchFarFields[b], absorbing.batchFarFields[b], std::ceil(boundDeg)));
  }
  double mean = 0.0, spread = 0.0;
  for (double f : batchFractions) mean += f / static_cast<double>(batchFractions.size());
  for (double f : batchFractions) spread += (f - mean) * (f - mean);
  const double batchCount = static_cast<double>(batchFractions.size());
  double bar = std::sqrt(spread / (batchCount * (batchCount - 1.0)));
  CAPTURE(boundDeg);
  CAPTURE(fraction);
  CAPTURE(nearNadirFraction(reflecting.farField, absorbing.farField, 3.0));
  CHECK(fraction - 4.0 * bar >= 0.95);
  // The dish reflects about half of the flux (the upper hemisphere and a little more).
  CHECK((reflecting.balance.escaped() - absorbing.balance.escaped()) / 1000.0 > 0.5);
}

TEST_CASE("LightTracer: an independent brute-force tracer reproduces the far field within the noise") {
  // Off-axis lamp in a deep faceted dish: interreflections, shadowing and missed facets matter.
  TriangleMeshView dish = test::paraboloidLattice(10, 60.0, 20.0, 80.0);
  const Vec3 lampPosition(7.0, -4.0, 30.0);
  const std::size_t rays = 120000;
  TraceOptions options;
  options.rays = rays;
  options.batches = 16;
  options.maxBounces = 40;
  options.rouletteStartBounce = 41;  // no roulette, like the brute-force tracer
  options.grid = makeGridMatrix(12, 13);
  TraceResult result = traceFarField(dish, isotropicLamp(1000.0, lampPosition), mirror(0.9), options);
  BruteForceResult brute = bruteForceTrace(dish, lampPosition, 1000.0, 0.9, rays, 16, 40, options.grid);
  // The brute-force intensities, pole rows corrected like the tracer's.
  std::vector<double> omega = cellSolidAngles(options.grid);
  auto intensities = [&](const std::vector<double>& flux, double upscale) {
    CGammaMatrix m = options.grid;
    for (std::size_t k = 0; k < omega.size(); ++k) m.values[k] = upscale * flux[k] / omega[k];
    correctPoles(m);
    return m;
  };
  CGammaMatrix bruteMean = intensities(brute.cellFlux, 1.0);
  std::vector<CGammaMatrix> bruteBatches;
  for (const auto& batch : brute.batchFlux) bruteBatches.push_back(intensities(batch, 16.0));
  double zSquaredSum = 0.0;
  int cells = 0, beyond = 0;
  for (std::size_t k = 0; k < omega.size(); ++k) {
    double spread = 0.0;
    for (const CGammaMatrix& batch : bruteBatches) {
      double d = batch.values[k] - bruteMean.values[k];
      spread += d * d;
    }
    double bruteError = std::sqrt(spread / (16.0 * 15.0));
    double sigma = std::hypot(bruteError, result.standardError.values[k]);
    if (sigma == 0.0) {
      CHECK(bruteMean.values[k] == 0.0);
      CHECK(result.farField.values[k] == 0.0);
      continue;
    }
    double z = (result.farField.values[k] - bruteMean.values[k]) / sigma;
    zSquaredSum += z * z;
    ++cells;
    beyond += std::abs(z) > 5.0;
  }
  CAPTURE(zSquaredSum / cells);
  CHECK(cells > 60);
  CHECK(beyond <= 1);
  CHECK(zSquaredSum / cells < 1.6);
  CHECK(luminousFlux(result.farField) == doctest::Approx(result.balance.escaped()).epsilon(1e-9));
}

TEST_CASE("LightTracer: the result is bit-identical for 1, 2 and 4 threads") {
  const Material phong = phongMaterial(0.3, 0.6, 20.0);
  TriangleMeshView dish = test::paraboloidLattice(20, 60.0, 15.0, 100.0);
  Scene scene(dish);
  LampSampler lamp(isotropicLamp(1000.0, Vec3(0, 0, 85)));
  LightTracer tracer(scene, lamp, phong);
  TraceOptions options;
  options.rays = 300000;  // more than one wave of chunks
  options.recordPaths = 20;
  std::vector<TraceResult> results;
  for (int threads : {1, 2, 4}) {
    options.threads = threads;
    results.push_back(tracer.trace(options));
  }
  for (std::size_t r = 1; r < results.size(); ++r) {
    CHECK(results[r].farField.values == results[0].farField.values);
    CHECK(results[r].standardError.values == results[0].standardError.values);
    CHECK(results[r].balance.absorbed == results[0].balance.absorbed);
    CHECK(results[r].balance.rouletteNet == results[0].balance.rouletteNet);
    CHECK(results[r].raysCast == results[0].raysCast);
    REQUIRE(results[r].recordedPaths.size() == 20);
    CHECK(results[r].recordedPaths[7].pointsMm == results[0].recordedPaths[7].pointsMm);
  }
  // Another seed is another result.
  options.seed = 2;
  CHECK(tracer.trace(options).farField.values != results[0].farField.values);
  // On a grid of 4.15 M cells a wave holds fewer chunks (2 on one or two threads, 4 on four:
  // their tallies stay within 64 MB of doubles): the sums are the same bit for bit.
  TraceOptions fine;
  fine.rays = 200000;
  fine.batches = 2;
  fine.grid = makeGridMatrix(2880, 1441);
  std::vector<TraceResult> fineResults;
  for (int threads : {1, 2, 4}) {
    fine.threads = threads;
    fineResults.push_back(tracer.trace(fine));
  }
  for (std::size_t r = 1; r < fineResults.size(); ++r) {
    CHECK(fineResults[r].farField.values == fineResults[0].farField.values);
    CHECK(fineResults[r].balance.absorbed == fineResults[0].balance.absorbed);
  }
  CHECK(std::abs(fineResults[0].balance.residual()) < 1e-9 * fineResults[0].balance.emitted);
}

TEST_CASE("LightTracer: recording paths changes nothing traced, and castRays casts in trace's order") {
  // The paths are traced as a wavefront per chunk; recording is done inside the same wave, so the
  // far field is the same bit for bit whatever recordPaths is, and a path's record does not
  // depend on how many others are recorded.
  const Material phong = phongMaterial(0.2, 0.7, 30.0);
  TriangleMeshView dish = test::paraboloidLattice(16, 60.0, 15.0, 100.0);
  Scene scene(dish);
  const Lamp point = isotropicLamp(1000.0, Vec3(0, 0, 85));
  LampSampler lamp(point);
  LightTracer tracer(scene, lamp, phong);
  TraceOptions options;
  options.rays = 10000;
  options.batches = 3;  // batches of 3 333, 3 333 and 3 334 paths: chunks cut at 3 333, not 4 096
  options.threads = 1;
  std::vector<TraceResult> results;
  for (std::size_t recorded : {0, 1, 5000}) {
    options.recordPaths = recorded;
    results.push_back(tracer.trace(options));
    CHECK(results.back().recordedPaths.size() == recorded);
  }
  for (std::size_t r = 1; r < results.size(); ++r) {
    CHECK(results[r].farField.values == results[0].farField.values);
    CHECK(results[r].balance.absorbed == results[0].balance.absorbed);
    CHECK(results[r].raysCast == results[0].raysCast);
  }
  const RecordedPath& alone = results[1].recordedPaths[0];
  const RecordedPath& among = results[2].recordedPaths[0];
  CHECK(alone.pointsMm == among.pointsMm);
  CHECK(alone.fluxLm == among.fluxLm);
  CHECK(alone.bounces == among.bounces);
  CHECK(alone.escaped == among.escaped);
  CHECK(alone.escapeDirection == among.escapeDirection);
  int scattered = 0;
  for (const RecordedPath& path : results[2].recordedPaths) scattered += path.bounces > 0;
  CHECK(scattered > 500);

  // castRays: every ray trace casts, chunk by chunk as trace cuts them, wave by wave within a
  // chunk: the first chunk's 3 333 lamp rays, then their reflections, then the next chunk's.
  options.recordPaths = 0;
  const std::vector<LightTracer::CastRay> cast = tracer.castRays(options, static_cast<std::size_t>(-1));
  CHECK(cast.size() == results[0].raysCast);
  auto fromLamp = [&](const LightTracer::CastRay& ray) {
    return ray.originMm[0] == static_cast<float>(point.positionMm.x) && ray.originMm[1] == static_cast<float>(point.positionMm.y) &&
           ray.originMm[2] == static_cast<float>(point.positionMm.z);
  };
  std::size_t primaries = 0;
  for (const LightTracer::CastRay& ray : cast) primaries += fromLamp(ray);
  CHECK(primaries == options.rays);
  for (std::size_t k = 0; k < 3333; ++k) REQUIRE(fromLamp(cast[k]));
  CHECK_FALSE(fromLamp(cast[3333]));  // a reflection of the first chunk, not the next chunk's lamp ray

  // No scattering at all (max_bounces 0): a path ends at its first hit, cut there.
  options.maxBounces = 0;
  options.recordPaths = 100;
  const TraceResult cut = tracer.trace(options);
  CHECK(cut.raysCast == options.rays);
  CHECK(cut.balance.cutAtMaxBounces > 0.0);
  for (const RecordedPath& path : cut.recordedPaths) {
    CHECK(path.bounces <= 1);
    CHECK(path.escaped == (path.bounces == 0));
  }
}

TEST_CASE("LightTracer: error bars shrink as 1/sqrt(rays)") {
  TriangleMeshView dish = test::paraboloidLattice(16, 80.0, 40.0, 60.0);
  Scene scene(dish);
  LampSampler lamp(isotropicLamp(1000.0, Vec3(0, 0, 20)));
  Material material = mirror(0.9);
  LightTracer tracer(scene, lamp, material);
  TraceOptions options;
  options.grid = makeGridMatrix(24, 19);
  options.batches = 32;
  options.rays = 50000;
  TraceResult small = tracer.trace(options);
  options.rays = 200000;
  options.seed = 9;
  TraceResult large = tracer.trace(options);
  double ratioSum = 0.0;
  int cells = 0;
  for (std::size_t k = 0; k < small.farField.values.size(); ++k) {
    if (small.standardError.values[k] > 0 && large.standardError.values[k] > 0 &&
        small.farField.values[k] > 0.002 * peakIntensity(small.farField).value) {
      ratioSum += small.standardError.values[k] / large.standardError.values[k];
      ++cells;
    }
  }
  REQUIRE(cells > 50);
  // Each ratio scatters by ~18 % (32 batches); the mean over the cells by a few percent.
  CHECK(ratioSum / cells == doctest::Approx(2.0).epsilon(0.08));
  // So does the bar on Error_2, here against the lamp alone as a target.
  CGammaMatrix target = makeGridMatrix(24, 19, 0.0, 180.0, 1000.0 / (4.0 * kPi));
  Error2WithBar e1 = error2Estimate(small, target), e2 = error2Estimate(large, target);
  CHECK(e1.error2Bar / e2.error2Bar == doctest::Approx(2.0).epsilon(0.35));
  CHECK(e1.error2 == doctest::Approx(e2.error2).epsilon(0.05));
  CHECK(e2.relative == doctest::Approx(relativeError2(large.farField, target)));
}

TEST_CASE("LightTracer: the Error_2 bar matches the spread of Error_2 over independent seeds") {
  // Target: the lamp's own distribution; candidate: the bare lamp traced, so Error_2 is the
  // noise and its spread over seeds is what the bar must predict.
  TraceOptions options;
  options.rays = 40000;
  options.grid = makeGridMatrix(12, 13);
  CGammaMatrix target = makeGridMatrix(12, 13, 0.0, 180.0, 80.0);  // slightly off the 1000/4π ≈ 79.6 cd
  std::vector<double> errors;
  double meanBar = 0.0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    options.seed = seed;
    TraceResult result = traceFarField(TriangleMeshView{}, isotropicLamp(1000.0), mirror(1.0), options);
    Error2WithBar estimate = error2Estimate(result, target);
    errors.push_back(estimate.error2);
    meanBar += estimate.error2Bar / 12.0;
  }
  double mean = 0.0, spread = 0.0;
  for (double e : errors) mean += e / 12.0;
  for (double e : errors) spread += (e - mean) * (e - mean);
  double standardDeviation = std::sqrt(spread / 11.0);
  CAPTURE(standardDeviation);
  CAPTURE(meanBar);
  CHECK(meanBar / standardDeviation > 0.5);
  CHECK(meanBar / standardDeviation < 2.0);
}

TEST_CASE("LightTracer: recorded paths start at the lamp and end as they were counted") {
  TraceOptions options;
  options.rays = 5000;
  options.recordPaths = 50;
  Lamp lamp = isotropicLamp(1000.0, Vec3(1, 2, 3));
  TraceResult result = traceFarField(test::horizontalPlane(50.0, 20.0), lamp, mirror(0.5), options);
  REQUIRE(result.recordedPaths.size() == 50);
  int reflected = 0;
  for (const RecordedPath& path : result.recordedPaths) {
    CHECK(path.pointsMm.front() == lamp.positionMm);
    CHECK(path.escaped);
    CHECK(glm::length(path.escapeDirection) == doctest::Approx(1.0));
    CHECK(path.bounces == static_cast<int>(path.pointsMm.size()) - 1);
    if (path.bounces == 1) {
      ++reflected;
      CHECK(path.pointsMm[1].z == doctest::Approx(20.0).epsilon(1e-5));
      CHECK(path.fluxLm == doctest::Approx(0.5 * 1000.0 / 5000));
      CHECK(path.escapeDirection.z < 0.0);
    }
  }
  CHECK(reflected > 5);
}

TEST_CASE("LightTracer: bad options are refused") {
  TraceOptions options;
  options.batches = 1;
  CHECK_THROWS_AS(validateTraceOptions(options, "o"), InputError);
  options = {};
  options.rays = 0;
  CHECK_THROWS_AS(validateTraceOptions(options, "o"), InputError);
  options = {};
  options.threads = -2;
  CHECK_THROWS_AS(validateTraceOptions(options, "o"), InputError);
  options = {};
  options.rays = 4;
  options.batches = 5;  // more batches than rays
  CHECK_THROWS_AS(validateTraceOptions(options, "o"), InputError);
  options = {};
  options.maxBounces = -1;
  CHECK_THROWS_AS(validateTraceOptions(options, "o"), InputError);
  options = {};
  options.rouletteStartBounce = 0;
  CHECK_THROWS_AS(validateTraceOptions(options, "o"), InputError);
  options = {};
  options.grid.gammaAngles.clear();  // an invalid grid
  CHECK_THROWS_AS(validateTraceOptions(options, "o"), InputError);
  options = {};
  options.rays = 5;
  options.batches = 5;  // as many batches as rays is allowed
  CHECK_NOTHROW(validateTraceOptions(options, "o"));
  CHECK_NOTHROW(validateTraceOptions(TraceOptions{}, "o"));
}

TEST_CASE("pathsTracedInProcess counts every path every trace traced") {
  TraceOptions options;
  options.rays = 12345;
  options.batches = 5;
  options.grid = makeGridMatrix(8, 7);
  const std::uint64_t before = pathsTracedInProcess();
  (void)traceFarField(TriangleMeshView{}, isotropicLamp(1000.0), mirror(0.9), options);
  options.rays = 1000;
  (void)traceFarField(TriangleMeshView{}, isotropicLamp(1000.0), mirror(0.9), options);
  CHECK(pathsTracedInProcess() - before == 13345);
}

TEST_CASE("the escaped flux splits downward and upward as the far field does, half and half with no reflector") {
  TraceOptions o;
  o.rays = 200000;
  o.seed = 4;
  o.grid = makeGridMatrix(24, 36, 2.5, 177.5);  // γ = 90° is a cell edge
  TraceResult bare = traceFarField(TriangleMeshView{}, isotropicLamp(1000.0), mirror(0.9), o);
  const double sigma = 1000.0 * 0.5 / std::sqrt(200000.0);
  CHECK(std::abs(bare.balance.escapedDownward - 500.0) < 5.0 * sigma);
  // A mirror above the lamp: everything it intercepts goes down.
  TraceResult lit = traceFarField(test::horizontalPlane(40.0, 25.0), isotropicLamp(1000.0), mirror(1.0), o);
  FluxSplit split = fluxSplit(lit.farField);
  CHECK(lit.balance.escapedDownward == doctest::Approx(split.downward).epsilon(1e-9));
  CHECK(lit.balance.escapedUpward == doctest::Approx(split.upward).epsilon(1e-9));
}

TEST_CASE("max_bounces 0 cuts exactly the flux the mirror intercepts (closed-form solid angle)") {
  const double w = 40.0, h = 25.0;
  TraceOptions o;
  o.rays = 200000;
  o.seed = 8;
  o.maxBounces = 0;
  TraceResult r = traceFarField(test::horizontalPlane(w, h), isotropicLamp(1000.0), mirror(1.0), o);
  const double p = 4.0 * std::asin(w * w / (w * w + h * h)) / (4.0 * kPi);
  const double sigma = 1000.0 * std::sqrt(p * (1 - p) / 200000.0);
  CAPTURE(r.balance.toString());
  CHECK(std::abs(r.balance.cutAtMaxBounces - 1000.0 * p) < 5.0 * sigma);
}

TEST_CASE("an absorbing back face absorbs exactly the flux that reaches it") {
  const double w = 40.0, h = 25.0;
  Material m = mirror(1.0);
  m.backFace = BackFace::Absorbing;
  TraceOptions o;
  o.rays = 200000;
  o.seed = 6;
  const double p = 4.0 * std::asin(w * w / (w * w + h * h)) / (4.0 * kPi);
  const double sigma = 1000.0 * std::sqrt(p * (1 - p) / 200000.0);
  // The plane at z = 25 faces down: a lamp 25 mm above it meets its back face.
  TraceResult back = traceFarField(test::horizontalPlane(w, h), isotropicLamp(1000.0, Vec3(0, 0, 2 * h)), m, o);
  CHECK(std::abs(back.balance.absorbed - 1000.0 * p) < 5.0 * sigma);
  TraceResult front = traceFarField(test::horizontalPlane(w, h), isotropicLamp(1000.0), m, o);
  CHECK(front.balance.absorbed == 0.0);
}

namespace {

// Error_2's spread over many synthetic seeds against the mean of its bar: the batches drawn
// Gaussian per cell (standard deviation sigma_c of the mean, √B times that per batch) about a
// far field off the target by misfit_c.
struct BarCheck {
  double spread = 0, meanBar = 0, meanError = 0;
};
BarCheck syntheticBarCheck(const std::vector<double>& sigma, const std::vector<double>& misfit, int batches,
                           int replicates) {
  CGammaMatrix target = makeGridMatrix(24, 19, 0.0, 180.0, 100.0);
  const std::size_t cells = target.values.size();
  std::vector<double> errors;
  BarCheck check;
  for (int r = 0; r < replicates; ++r) {
    Rng rng(20261224, static_cast<std::uint64_t>(r));
    TraceResult result;
    result.farField = target;
    std::fill(result.farField.values.begin(), result.farField.values.end(), 0.0);
    result.batchFarFields.assign(static_cast<std::size_t>(batches), result.farField);
    for (CGammaMatrix& batch : result.batchFarFields) {
      for (std::size_t c = 0; c < cells; ++c) {
        batch.values[c] = target.values[c] + misfit[c] + std::sqrt(static_cast<double>(batches)) * sigma[c] * rng.normal();
        result.farField.values[c] += batch.values[c] / batches;
      }
    }
    Error2WithBar estimate = error2Estimate(result, target);
    errors.push_back(estimate.error2);
    check.meanBar += estimate.error2Bar / replicates;
    check.meanError += estimate.error2 / replicates;
  }
  double sum = 0.0;
  for (double e : errors) sum += (e - check.meanError) * (e - check.meanError);
  check.spread = std::sqrt(sum / (replicates - 1));
  return check;
}

}  // namespace

TEST_CASE("error2Estimate: the bar is Error_2's spread over seeds, near the noise floor as far from it") {
  // Cells of unequal noise (a beam's cells noisier than the rest, as a specular reflector's),
  // and three misfits: none (the target reflector against itself), the target's own noise of
  // the same size (a design at the floor against a traced target), and a large smooth one.
  const std::size_t cells = 24 * 19;
  std::vector<double> sigma(cells), none(cells, 0.0), targetNoise(cells), smooth(cells);
  Rng rng(7, 0);
  for (std::size_t c = 0; c < cells; ++c) {
    const double u = rng.uniform();
    sigma[c] = 0.3 + 4.0 * u * u * u;
    targetNoise[c] = sigma[c] * rng.normal();
    smooth[c] = 20.0 * std::cos(0.05 * static_cast<double>(c));
  }
  // {batches, replicates, tolerance}: the default 16; 130, over more than 64 batches in 43
  // groups of three (one batch left out); 3, the fewest with a noise term, whose bar is itself
  // noisy (its mean ~15 % low: the square root of a two-degrees-of-freedom estimate).
  for (const auto& [batches, replicates, tolerance] : {std::tuple{16, 3000, 0.05}, std::tuple{130, 600, 0.07},
                                                       std::tuple{3, 3000, 0.2}}) {
    for (const auto& regime : {std::pair{"at the floor", none}, std::pair{"off by the target's noise", targetNoise},
                                std::pair{"far off", smooth}}) {
      BarCheck check = syntheticBarCheck(sigma, regime.second, batches, replicates);
      const std::string name = regime.first;
      const int batchCount = batches;
      CAPTURE(batchCount);
      CAPTURE(name);
      CAPTURE(check.meanError);
      CAPTURE(check.spread);
      CAPTURE(check.meanBar);
      // With 16 batches the batch means' spread of each batch's own Error_2 gave 1.01, 0.82 and
      // 1.04 here; this estimate's mean runs ~3 % low (the square root of an estimate).
      CHECK(std::abs(check.meanBar / check.spread - 1.0) < tolerance);
    }
  }
}

TEST_CASE("error2Estimate: a far field equal to its target still has a bar") {
  // The target made from this very trace (Error_2 = 0): the bar stands for the noise, not 0.
  TraceOptions options;
  options.rays = 20000;
  options.grid = makeGridMatrix(12, 13);
  TraceResult result = traceFarField(TriangleMeshView{}, isotropicLamp(1000.0), mirror(1.0), options);
  Error2WithBar same = error2Estimate(result, result.farField);
  CHECK(same.error2 == 0.0);
  CHECK(std::isfinite(same.error2Bar));
  CHECK(same.error2Bar > 0.0);
  // Of the order of the bar against a target off by the noise (the lamp's exact 1000/4π cd).
  Error2WithBar exact = error2Estimate(result, makeGridMatrix(12, 13, 0.0, 180.0, 1000.0 / (4.0 * kPi)));
  CHECK(same.error2Bar > 0.3 * exact.error2Bar);
  CHECK(same.error2Bar < 3.0 * exact.error2Bar);
}