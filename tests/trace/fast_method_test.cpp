#include "trace/fast_method.h"

#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "core/error.h"
#include "core/rng.h"
#include "trace/light_tracer.h"
#include "trace/test_meshes.h"

using namespace reflector;

namespace {

Lamp isotropicLamp(double flux, Vec3 position = Vec3(0.0)) {
  Lamp lamp;
  lamp.fluxLm = flux;
  lamp.positionMm = position;
  return lamp;
}

// The paper-style shallow reflector: a dome over the 200 × 100 mm rectangle, 30 mm at the
// border rising to 38 mm in the middle.
TriangleMeshView shallowDome(int n) {
  return test::heightFieldLattice(n, -100.0, 100.0, -50.0, 50.0, [](double x, double y) {
    return 30.0 + 8.0 * (1.0 - (x / 100.0) * (x / 100.0)) * (1.0 - (y / 50.0) * (y / 50.0));
  });
}

struct Agreement {
  int cells = 0, beyondFiveSigma = 0;
  double meanZSquared = 0;
};
// Fast result against a traced one, cell by cell, in units of the tracer's error bar plus
// a fraction `sampling` of the fast value for the fast method's own sampling error.
Agreement compare(const CGammaMatrix& fast, const TraceResult& traced, double sampling) {
  Agreement agreement;
  for (std::size_t k = 0; k < fast.values.size(); ++k) {
    double sigma = std::hypot(traced.standardError.values[k], sampling * fast.values[k]);
    if (sigma == 0.0) continue;
    double z = (fast.values[k] - traced.farField.values[k]) / sigma;
    ++agreement.cells;
    agreement.meanZSquared += z * z;
    agreement.beyondFiveSigma += std::abs(z) > 5.0;
  }
  agreement.meanZSquared /= std::max(1, agreement.cells);
  return agreement;
}

// The tracer's far field of mesh under a 0.9 mirror: 400 000 rays in 32 batches on grid.
TraceResult traceMirror(const TriangleMeshView& mesh, const Lamp& lamp, const CGammaMatrix& grid, std::uint64_t seed = 1) {
  TraceOptions options;
  options.rays = 400000;
  options.batches = 32;
  options.grid = grid;
  options.seed = seed;
  Material mirror;
  mirror.reflectance = 0.9;
  return traceFarField(mesh, lamp, mirror, options);
}

// The tracer's noise level in Error_2: sqrt(Σ ω σ²).
double tracerNoise(const TraceResult& traced, const CGammaMatrix& grid) {
  const std::vector<double> omega = cellSolidAngles(grid);
  double noise = 0.0;
  for (std::size_t k = 0; k < omega.size(); ++k) noise += omega[k] * std::pow(traced.standardError.values[k], 2);
  return std::sqrt(noise);
}

}  // namespace

TEST_CASE("FastMethod: the intercepted flux is the lamp's flux into the mirror's exact solid angle") {
  // A square of half-width W at distance h subtends 4 arcsin(W² / (W² + h²)).
  const double halfWidth = 40.0, height = 25.0, flux = 1000.0;
  for (double reflectance : {1.0, 0.7}) {
    FastResult result =
        fastFarField(test::horizontalPlane(halfWidth, height, 9), isotropicLamp(flux), reflectance, makeGridMatrix(36, 37));
    double solidAngle = 4.0 * std::asin(halfWidth * halfWidth / (halfWidth * halfWidth + height * height));
    CHECK(result.interceptedFlux == doctest::Approx(flux * solidAngle / (4.0 * kPi)).epsilon(1e-9));
    CHECK(result.reflectedFlux == doctest::Approx(reflectance * result.interceptedFlux).epsilon(1e-12));
    // The direct light is sampled per cell: it matches the open solid angle to the sampling.
    CHECK(result.directFlux == doctest::Approx(flux - result.interceptedFlux).epsilon(2e-3));
    CHECK(luminousFlux(result.farField) ==
          doctest::Approx(flux - (1.0 - reflectance) * result.interceptedFlux).epsilon(2e-3));
  }
}

TEST_CASE("FastMethod: a measured lamp's intercepted flux includes the band its last gamma cell lights past 90 degrees") {
  // A constant lamp stored over γ 0..90° in 10° steps lights to its last cell's edge, 95°
  // (I0 = Φ / (2π (1 − cos 95°))). A vertical wall x = d, |y| ≤ w, −lower ≤ z ≤ upper seen from
  // the lamp at the origin receives I0 [2 arcsin(lower w / √((lower² + d²)(w² + d²))) −
  // 2 arctan(w / d) cos 95°] (the part below the horizontal plus the band up to 95°). The
  // centroid rule missed the band on a coarse split (−11.7 % on one square) and overshot a
  // little past the edge (+3.2 % on 2 × 2 and 4 × 4).
  const double d = 100.0, w = 100.0, lower = 100.0, upper = 50.0, flux = 1000.0;
  Lamp lamp;
  lamp.fluxLm = flux;
  CGammaMatrix m;
  m.cAngles = {0.0};
  for (int gamma = 0; gamma <= 90; gamma += 10) m.gammaAngles.push_back(gamma);
  m.values.assign(m.gammaAngles.size(), 100.0);
  lamp.distribution = m;
  const double edge = radians(95.0);
  const double i0 = flux / (2.0 * kPi * (1.0 - std::cos(edge)));
  const double wall = i0 * (2.0 * std::asin(lower * w / std::sqrt((lower * lower + d * d) * (w * w + d * d))) -
                            2.0 * std::atan(w / d) * std::cos(edge));
  CHECK(wall == doctest::Approx(173.347).epsilon(1e-5));
  for (int n : {1, 2, 4}) {
    CAPTURE(n);
    TriangleMeshView mesh;  // n × n squares, two triangles each
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; j <= n; ++j) {
        mesh.positions.insert(mesh.positions.end(), {static_cast<float>(d), static_cast<float>(-w + 2.0 * w * i / n),
                                                     static_cast<float>(-lower + (lower + upper) * j / n)});
      }
    }
    auto id = [n](int i, int j) { return static_cast<unsigned>(i * (n + 1) + j); };
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        mesh.indices.insert(mesh.indices.end(), {id(i, j), id(i, j + 1), id(i + 1, j)});
        mesh.indices.insert(mesh.indices.end(), {id(i + 1, j), id(i, j + 1), id(i + 1, j + 1)});
      }
    }
    const FastResult result = fastFarField(mesh, lamp, 0.0, makeGridMatrix(36, 37));
    CHECK(result.interceptedFlux == doctest::Approx(wall).epsilon(2e-3));
  }
}

TEST_CASE("FastMethod: a plane mirror doubles the lower-hemisphere intensity it covers") {
  const double height = 10.0, halfWidth = 20.0, flux = 1000.0;
  CGammaMatrix grid = makeGridMatrix(24, 37);
  FastResult result = fastFarField(test::horizontalPlane(halfWidth, height, 33), isotropicLamp(flux), 1.0, grid,
                                   FastOptions{.subdivision = 4, .directSamples = 12});
  auto covered = [&](double cDeg, double gammaDeg) {
    double reach = height * std::tan(radians(gammaDeg));
    return reach * std::abs(std::cos(radians(cDeg))) < halfWidth && reach * std::abs(std::sin(radians(cDeg))) < halfWidth;
  };
  const double isotropic = flux / (4.0 * kPi);
  int checked = 0;
  for (std::size_t i = 0; i < grid.cCount(); ++i) {
    for (std::size_t j = 0; j < grid.gammaCount(); ++j) {
      CellBounds b = cellBounds(grid, i, j);
      if (b.gammaHiDeg > 90.0) continue;
      int inside = 0;
      for (int a = 0; a <= 4; ++a)
        for (int g = 0; g <= 4; ++g)
          inside += covered(b.cLoDeg + (b.cHiDeg - b.cLoDeg) * a / 4.0, b.gammaLoDeg + (b.gammaHiDeg - b.gammaLoDeg) * g / 4.0);
      if (inside != 25 && inside != 0) continue;
      ++checked;
      // The sampled images of the mirror's facets cover the cell up to their granularity:
      // 3 %, except within 10° of the pole where the C-γ cells are smaller than the
      // sub-triangles' footprints (8 %).
      CAPTURE(b.gammaLoDeg);
      CHECK(result.farField.at(i, j) ==
            doctest::Approx(inside == 25 ? 2.0 * isotropic : isotropic).epsilon(b.gammaLoDeg < 10.0 ? 0.08 : 0.03));
    }
  }
  CHECK(checked > 200);
}

TEST_CASE("FastMethod and the tracer agree within the noise for a shallow single-bounce mirror") {
  const TriangleMeshView dome = shallowDome(17);
  const CGammaMatrix grid = makeGridMatrix(24, 19);
  SUBCASE("isotropic lamp") {
    Lamp lamp = isotropicLamp(1000.0, Vec3(0, 0, 10));
    TraceResult traced = traceMirror(dome, lamp, grid);
    FastResult fast = fastFarField(dome, lamp, 0.9, grid, FastOptions{.subdivision = 8, .directSamples = 12});
    Agreement agreement = compare(fast.farField, traced, 0.005);
    CAPTURE(agreement.meanZSquared);
    CHECK(agreement.cells > 250);
    CHECK(agreement.beyondFiveSigma <= 1);
    CHECK(agreement.meanZSquared < 1.5);
    // Single bounce: nothing is cut and the traced reflected flux matches.
    CHECK(traced.balance.escaped() == doctest::Approx(1000.0 - 0.1 * fast.interceptedFlux).epsilon(3e-3));
    // The Error_2 between them is the tracer's noise level.
    CHECK(error2(traced.farField, fast.farField) < 1.3 * tracerNoise(traced, grid));
  }
  SUBCASE("measured lamp off the origin") {
    Lamp lamp = isotropicLamp(0.0, Vec3(12, -6, 12));
    CGammaMatrix distribution = makeGridMatrix(12, 19);
    for (std::size_t i = 0; i < 12; ++i)
      for (std::size_t j = 0; j < 19; ++j) {
        double g = distribution.gammaAngles[j], c = distribution.cAngles[i];
        distribution.at(i, j) = 100.0 + 400.0 * std::pow(std::sin(radians(g) / 2.0), 2) * (1.2 + std::cos(radians(c)));
      }
    correctPoles(distribution);
    lamp.distribution = distribution;
    TraceResult traced = traceMirror(dome, lamp, grid);
    FastResult fast = fastFarField(dome, lamp, 0.9, grid, FastOptions{.subdivision = 8, .directSamples = 12});
    Agreement agreement = compare(fast.farField, traced, 0.005);
    CAPTURE(agreement.meanZSquared);
    CHECK(agreement.cells > 250);
    CHECK(agreement.beyondFiveSigma <= 1);
    CHECK(agreement.meanZSquared < 1.5);
  }
}

TEST_CASE("FastMethod: a spherical lamp at a paraboloid's focus spreads the beam as the tracer sees it") {
  // A point at the focus would leave as one parallel beam; a 6 mm sphere leaves as a cone of
  // half-angle asin(6 / d) from each point of the dish, which the footprints now carry.
  const TriangleMeshView dish = test::paraboloidLattice(24, 60.0, 20.0, 80.0);  // focus (0, 0, 60)
  const CGammaMatrix grid = makeGridMatrix(24, 37);
  Lamp lamp = isotropicLamp(1000.0, Vec3(0, 0, 60));
  lamp.radiusMm = 6.0;
  const TraceResult traced = traceMirror(dish, lamp, grid, 11);
  const FastOptions fastOptions{.subdivision = 6, .directSamples = 12, .poleDisc = true};
  const FastResult extended = fastFarField(dish, lamp, 0.9, grid, fastOptions);
  Lamp point = lamp;
  point.radiusMm = 0.0;
  const FastResult asPoint = fastFarField(dish, point, 0.9, grid, fastOptions);
  // The same flux either way: the spread moves light between cells only.
  CHECK(extended.reflectedFlux == doctest::Approx(asPoint.reflectedFlux).epsilon(1e-12));
  // Every triangle here reflects its light within the blur of the nadir, where the footprint
  // is deposited as a disc and the triangles are split five times finer than the lamp's blur:
  // unsplit, the disc of a whole triangle's variance is wider than the beam and its peak low.
  FastOptions unsplit = fastOptions;
  unsplit.subdivision = 1;
  const FastResult extendedUnsplit = fastFarField(dish, lamp, 0.9, grid, unsplit);
  CHECK(fastFarField(dish, point, 0.9, grid, unsplit).farField.values != asPoint.farField.values);
  // Without poleDisc the lamp's image blurs every footprint by more than twice any triangle's
  // size here, so no triangle is split (the split follows the blur): as with subdivision 1,
  // bit for bit.
  FastOptions squares = fastOptions, squaresUnsplit = unsplit;
  squares.poleDisc = squaresUnsplit.poleDisc = false;
  const FastResult asSquares = fastFarField(dish, lamp, 0.9, grid, squares);
  CHECK(fastFarField(dish, lamp, 0.9, grid, squaresUnsplit).farField.values == asSquares.farField.values);
  const double noise = tracerNoise(traced, grid);
  const double extendedError = error2(traced.farField, extended.farField), pointError = error2(traced.farField, asPoint.farField);
  CAPTURE(noise);
  CAPTURE(extendedError);
  CAPTURE(pointError);
  // Measured: traced noise 25, the extended lamp's error 43 (its nadir peak 8 779 cd against
  // the traced 9 186, the point's 35 554; 188 against 176 at 20°), unsplit 108 (8 063), the
  // point's 2 281. Without poleDisc (the square folded into a cap at the pole, split at half
  // the blur): 184, a peak of 7 262; before the split followed the blur: 273, 6 598.)
  CHECK(pointError > 30.0 * extendedError);
  CHECK(extendedError < 2.5 * noise);
  CHECK(error2(traced.farField, extendedUnsplit.farField) > 2.0 * extendedError);
  CHECK(error2(traced.farField, asSquares.farField) > 3.0 * extendedError);
  const double nadir = traced.farField.at(0, 0);
  CHECK(std::abs(extended.farField.at(0, 0) - nadir) < 0.08 * nadir);
  CHECK(std::abs(extendedUnsplit.farField.at(0, 0) - nadir) > 0.1 * nadir);
  CHECK(asPoint.farField.at(0, 0) > 3.0 * nadir);
  // 10° off the axis, where only the sphere's spread reaches (the point's: its direct light).
  for (std::size_t c : {0, 6, 12, 18}) {
    CAPTURE(c);
    CHECK(extended.farField.at(c, 2) == doctest::Approx(traced.farField.at(c, 2)).epsilon(0.15));
    CHECK(asPoint.farField.at(c, 2) < 0.1 * traced.farField.at(c, 2));
  }
}

TEST_CASE("FastMethod with bounces follows light between a grooved reflector's teeth as the tracer does") {
  // Radial grooves 12 mm deep every 8 mm over a dome: light hitting a tooth's flank reflects
  // into the next one. The paper's hypothesis lets it through; bounces follow it.
  const TriangleMeshView grooved = test::heightFieldLattice(49, -60.0, 60.0, -60.0, 60.0, [](double x, double y) {
    const double r = std::hypot(x, y);
    return 45.0 - r * r / 240.0 + 12.0 * std::abs(std::sin(kPi * r / 8.0));
  });
  const CGammaMatrix grid = makeGridMatrix(24, 37);
  const Lamp lamp = isotropicLamp(1000.0, Vec3(0, 0, 20));
  const TraceResult traced = traceMirror(grooved, lamp, grid, 5);
  const double noise = tracerNoise(traced, grid);
  const FastResult paper = fastFarField(grooved, lamp, 0.9, grid, FastOptions{.subdivision = 4});
  const FastResult once = fastFarField(grooved, lamp, 0.9, grid, FastOptions{.subdivision = 4, .bounces = 1});
  const FastResult followed = fastFarField(grooved, lamp, 0.9, grid, FastOptions{.subdivision = 4, .bounces = 8});
  const double paperError = error2(traced.farField, paper.farField), onceError = error2(traced.farField, once.farField),
               followedError = error2(traced.farField, followed.farField);
  CAPTURE(noise);
  CAPTURE(paperError);
  CAPTURE(onceError);
  CAPTURE(followedError);
  CAPTURE(traced.balance.escaped());
  CAPTURE(paper.directFlux + paper.reflectedFlux);
  CAPTURE(followed.directFlux + followed.reflectedFlux);
  // Measured: noise 12.2; the paper's hypothesis 279 (and 1 330 lm leaving a 1 000 lm lamp:
  // shadowed flanks reflect too), one bounce 76, eight 15.6; leaving 914.8 against 913.1.
  CHECK(paper.directFlux + paper.reflectedFlux > 1100.0);
  CHECK(followedError < 1.6 * noise);
  CHECK(paperError > 10.0 * followedError);
  CHECK(onceError > 2.0 * followedError);
  CHECK(followed.directFlux + followed.reflectedFlux == doctest::Approx(traced.balance.escaped()).epsilon(4e-3));
  CHECK(followed.reflectedFlux < 0.9 * followed.interceptedFlux);
  // Deterministic on any thread count, and a moved simulator gives what a fresh one gives
  // (its BVH refit for the reflected rays).
  const FastResult oneThread = fastFarField(grooved, lamp, 0.9, grid, FastOptions{.subdivision = 4, .bounces = 8, .threads = 1});
  CHECK(oneThread.farField.values == followed.farField.values);
  const TriangleMeshView flat = test::heightFieldLattice(49, -60.0, 60.0, -60.0, 60.0, [](double, double) { return 40.0; });
  FastSimulator moved(flat, lamp, 0.9, grid, FastOptions{.subdivision = 4, .bounces = 8});
  (void)moved.evaluate();
  moved.updatePositions(grooved.positions);
  CHECK(moved.evaluate().farField.values == followed.farField.values);
}

TEST_CASE("FastMethod with bounces and a spherical lamp samples the teeth's shadows as finely as a point lamp's") {
  // The grooved dome above with a 5 mm lamp: its blur would allow one sample per triangle, but
  // each sample's shadow test stands for its part of the triangle, so visibility keeps the
  // geometric split. The light the triangles intercept plus the direct light is the lamp's.
  const TriangleMeshView grooved = test::heightFieldLattice(49, -60.0, 60.0, -60.0, 60.0, [](double x, double y) {
    const double r = std::hypot(x, y);
    return 45.0 - r * r / 240.0 + 12.0 * std::abs(std::sin(kPi * r / 8.0));
  });
  const CGammaMatrix grid = makeGridMatrix(24, 37);
  Lamp sphere = isotropicLamp(1000.0, Vec3(0, 0, 20));
  sphere.radiusMm = 5.0;
  const Lamp point = isotropicLamp(1000.0, Vec3(0, 0, 20));
  const TraceResult traced = traceMirror(grooved, sphere, grid, 7);
  const double noise = tracerNoise(traced, grid);
  const FastOptions options{.subdivision = 4, .bounces = 8};
  const FastResult fast = fastFarField(grooved, sphere, 0.9, grid, options);
  const FastResult pointFast = fastFarField(grooved, point, 0.9, grid, options);
  const double error = error2(traced.farField, fast.farField);
  CAPTURE(noise);
  CAPTURE(error);
  CAPTURE(fast.directFlux);
  CAPTURE(fast.interceptedFlux);
  CAPTURE(pointFast.interceptedFlux);
  CAPTURE(traced.balance.escaped());
  CAPTURE(fast.directFlux + fast.reflectedFlux);
  // Measured: intercepted 416.2, the point lamp's (one sample per triangle, as the blur allows:
  // 438.9); direct + intercepted 1 001.6 of 1 000 lm (1 024.4); leaving 914.8 against the
  // tracer's 913.5 (931.3); Error_2 15.9 against noise 12.0 (45.3).
  CHECK(fast.interceptedFlux == doctest::Approx(pointFast.interceptedFlux).epsilon(3e-3));
  CHECK(fast.directFlux + fast.interceptedFlux < 1004.0);
  CHECK(fast.directFlux + fast.reflectedFlux == doctest::Approx(traced.balance.escaped()).epsilon(4e-3));
  CHECK(error < 1.6 * noise);
}

TEST_CASE("FastMethod with bounces casts rays at a coarser split's points only where that split is fine enough") {
  // Beside the grooved dome, a deep cone on a 9 × 9 lattice (10 mm cells), whose walls throw
  // the light across to each other; its triangles are up to 20° wide as the lamp sees them, and
  // rays from their corners alone would let light through that their insides send into the
  // far wall.
  const TriangleMeshView cone = test::heightFieldLattice(9, -40.0, 40.0, -40.0, 40.0, [](double x, double y) {
    return std::max(0.0, 70.0 - 1.75 * std::hypot(x, y));
  });
  const TriangleMeshView grooved = test::heightFieldLattice(49, -60.0, 60.0, -60.0, 60.0, [](double x, double y) {
    const double r = std::hypot(x, y);
    return 45.0 - r * r / 240.0 + 12.0 * std::abs(std::sin(kPi * r / 8.0));
  });
  const CGammaMatrix grid = makeGridMatrix(24, 37);
  struct Case {
    const char* name;
    const TriangleMeshView* mesh;
    Lamp lamp;
  };
  Lamp sphere = isotropicLamp(1000.0, Vec3(0, 0, 20));
  sphere.radiusMm = 5.0;
  for (const Case& c : {Case{"cone", &cone, isotropicLamp(1000.0, Vec3(0, 0, 10))}, Case{"grooved", &grooved, sphere}}) {
    CAPTURE(std::string(c.name));
    auto run = [&](double degrees) {
      return fastFarField(*c.mesh, c.lamp, 0.9, grid, FastOptions{.subdivision = 4, .bounces = 8, .visibilityLatticeDeg = degrees});
    };
    const FastResult own = run(0.0), lattice = run(4.0), corners = run(180.0);
    const TraceResult traced = traceMirror(*c.mesh, c.lamp, grid, 11);
    const double noise = tracerNoise(traced, grid);
    const double latticeShift = error2(own.farField, lattice.farField), cornerShift = error2(own.farField, corners.farField);
    CAPTURE(noise);
    CAPTURE(error2(traced.farField, own.farField));
    CAPTURE(latticeShift);
    CAPTURE(cornerShift);
    CAPTURE(own.directFlux + own.reflectedFlux);
    CAPTURE(lattice.directFlux + lattice.reflectedFlux);
    CAPTURE(corners.directFlux + corners.reflectedFlux);
    CAPTURE(traced.balance.escaped());
    // Measured: the cone's triangles are too wide for the 4° lattice to be coarser than the
    // samples (shift 0), its corners alone shift it by 18.4 (noise 13.8) and let 1.1 lm more
    // out; the grooved dome's teeth are sharper than its lattice: 0.84 and 2.45 (noise 12.2),
    // 0.1 lm and 0.35 lm more leaving.
    CHECK(own.directFlux + own.reflectedFlux == doctest::Approx(traced.balance.escaped()).epsilon(4e-3));
    CHECK(latticeShift < 0.1 * noise);
    CHECK(cornerShift > 2.0 * latticeShift);
    if (std::string(c.name) == "cone") CHECK(cornerShift > noise);
    CHECK(lattice.reflectedFlux == doctest::Approx(own.reflectedFlux).epsilon(5e-4));
    CHECK(lattice.interceptedFlux == doctest::Approx(own.interceptedFlux).epsilon(5e-4));
  }
}

namespace {
// mesh without the triangles whose centroid lies farther than radius from the z axis.
TriangleMeshView cutToDisc(TriangleMeshView mesh, double radius) {
  std::vector<unsigned> kept;
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
    Vec3 centroid(0.0);
    for (int v = 0; v < 3; ++v) centroid += mesh.vertex(mesh.indices[3 * t + v]) / 3.0;
    if (std::hypot(centroid.x, centroid.y) > radius) continue;
    kept.insert(kept.end(), {mesh.indices[3 * t], mesh.indices[3 * t + 1], mesh.indices[3 * t + 2]});
  }
  mesh.indices = kept;
  return mesh;
}

}  // namespace

TEST_CASE("FastMethod: a rotationally symmetric reflector's light from one triangle per orbit is the whole's, spread over C") {
  // The grooved dish of the test above cut to a disc (its lattice is symmetric under the
  // square's eight symmetries but for the fixed diagonal split), the lamp on its axis.
  const TriangleMeshView grooved = cutToDisc(test::heightFieldLattice(49, -60.0, 60.0, -60.0, 60.0, [](double x, double y) {
    const double r = std::hypot(x, y);
    return 45.0 - r * r / 240.0 + 12.0 * std::abs(std::sin(kPi * r / 8.0));
  }), 58.0);
  const CGammaMatrix grid = makeGridMatrix(34, 25);  // 34 C planes: no multiple of 8
  const Lamp lamp = isotropicLamp(1000.0, Vec3(0, 0, 20));
  // One diagonal per cell: the plan is symmetric under the half turn and the two diagonal
  // mirrors, not under the quarter turn, so a quarter of the triangles reflect (off the
  // anti-diagonal, where the mirror maps a triangle onto itself, orbits have four members).
  const std::size_t triangles = grooved.triangleCount();
  const std::size_t emitters = FastSimulator(grooved, lamp, 0.9, grid, FastOptions{.rotationalSymmetry = true}).emitterCount();
  CHECK(emitters > triangles / 4);
  CHECK(emitters < triangles / 4 + 60);
  // Off the lamp's axis the plan has no symmetry about it: every triangle reflects.
  CHECK(FastSimulator(grooved, isotropicLamp(1000.0, Vec3(1, 0, 20)), 0.9, grid, FastOptions{.rotationalSymmetry = true})
            .emitterCount() == triangles);
  for (int bounces : {0, 8}) {
    CAPTURE(bounces);
    const FastResult whole = fastFarField(grooved, lamp, 0.9, grid, FastOptions{.subdivision = 4, .bounces = bounces});
    const FastResult orbits =
        fastFarField(grooved, lamp, 0.9, grid, FastOptions{.subdivision = 4, .bounces = bounces, .rotationalSymmetry = true});
    const FastResult dark = fastFarField(grooved, lamp, 0.0, grid, FastOptions{.subdivision = 4, .bounces = bounces});
    // The same flux and the same direct light (with bounces, rays that graze an edge may
    // decide otherwise for a triangle than for its mirror image).
    const double tolerance = bounces == 0 ? 1e-9 : 1e-4;
    CHECK(orbits.interceptedFlux == doctest::Approx(whole.interceptedFlux).epsilon(tolerance));
    CHECK(orbits.reflectedFlux == doctest::Approx(whole.reflectedFlux).epsilon(tolerance));
    CHECK(orbits.directFlux == whole.directFlux);
    // What is reflected is the same in every C plane …
    double spread = 0.0, peak = 0.0;
    for (std::size_t j = 0; j < grid.gammaCount(); ++j) {
      for (std::size_t i = 0; i < grid.cCount(); ++i) {
        const double reflected = orbits.farField.at(i, j) - dark.farField.at(i, j);
        const double first = orbits.farField.at(0, j) - dark.farField.at(0, j);
        spread = std::max(spread, std::abs(reflected - first));
        peak = std::max(peak, std::abs(reflected));
      }
    }
    CHECK(spread <= 1e-9 * peak);
    // … and what the whole reflects, averaged over C (the direct light is the same in both).
    CGammaMatrix reflected = whole.farField;
    for (std::size_t k = 0; k < reflected.values.size(); ++k) reflected.values[k] -= dark.farField.values[k];
    CGammaMatrix expected = averagedOverC(reflected);
    for (std::size_t k = 0; k < expected.values.size(); ++k) expected.values[k] += dark.farField.values[k];
    const double size = error2(whole.farField, makeGridMatrix(34, 25));
    const double difference = error2(orbits.farField, expected), ripple = error2(whole.farField, expected);
    CAPTURE(difference / size);
    CAPTURE(ripple / size);
    // Measured: below 1e-6 of the far field's size (paper), 1.2e-5 (bounces); the whole's own
    // C ripple, which the average drops, is 0.28 and 0.13 of it (the lattice's octants differ).
    CHECK(difference < tolerance * 10.0 * size);
    CHECK(ripple > 0.05 * size);
  }
}

TEST_CASE("FastMethod: updatePositions gives what a fresh simulator gives, direct light included") {
  // The paper's setting: the border at z = 0, the lamp 10 mm up, the dome above it; then a dome
  // that dips below the lamp (a ridge 20 mm out), which shadows part of the opening although no
  // border vertex moves.
  const int n = 9;
  auto dome = [&](double rise) {
    return test::heightFieldLattice(n, -100.0, 100.0, -50.0, 50.0, [rise](double x, double y) {
      double u = 1.0 - (x / 100.0) * (x / 100.0), v = 1.0 - (y / 50.0) * (y / 50.0);
      return rise * std::sqrt(std::max(0.0, u * v));
    });
  };
  const CGammaMatrix grid = makeGridMatrix(36, 37);
  const Lamp lamp = isotropicLamp(1000.0, Vec3(0, 0, 10));
  const TriangleMeshView high = dome(60.0);
  TriangleMeshView low = dome(60.0);
  for (std::size_t v = 0; v < low.positions.size() / 3; ++v) {
    const float x = low.positions[3 * v];
    if (x > 20.0f && x < 40.0f) low.positions[3 * v + 2] = 2.0f;  // a trench below the lamp
  }
  FastSimulator simulator(high, lamp, 0.9, grid);
  const FastResult before = simulator.evaluate();
  simulator.updatePositions(low.positions);
  const FastResult updated = simulator.evaluate();
  const FastResult fresh = fastFarField(low, lamp, 0.9, grid);
  CHECK(updated.farField.values == fresh.farField.values);
  CHECK(updated.directFlux == fresh.directFlux);
  // The trench shadows part of the opening.
  CHECK(updated.directFlux < before.directFlux - 10.0);
  // Back to the first shape: the first result again, bit for bit.
  simulator.updatePositions(high.positions);
  CHECK(simulator.evaluate().farField.values == before.farField.values);
}

TEST_CASE("FastMethod: evaluations after moves of a few vertices equal fresh simulators bit for bit") {
  // The optimizer's pattern: one or two vertices move per evaluation, sometimes back to where
  // they were (the triangles around the others are replayed from the per-triangle cache).
  // Fixed and adaptive split, isotropic and measured lamp, 512 triangles (four blocks) on two
  // threads, a point moved twice in a row, and every vertex moved at once.
  CGammaMatrix measured = makeGridMatrix(1, 19);
  for (std::size_t j = 0; j < measured.gammaCount(); ++j) measured.values[j] = 40.0 + 6.0 * static_cast<double>(j);
  Lamp measuredLamp = isotropicLamp(1000.0, Vec3(0, 0, 10));
  measuredLamp.distribution = measured;
  const CGammaMatrix grid = makeGridMatrix(24, 19);
  for (const Lamp& lamp : {isotropicLamp(1000.0, Vec3(0, 0, 10)), measuredLamp}) {
    for (double footprint : {0.0, 0.5}) {
      CAPTURE(footprint);
      FastOptions options;
      options.footprintCells = footprint;
      options.threads = 2;
      const TriangleMeshView start = shallowDome(17);
      FastSimulator simulator(start, lamp, 0.9, grid, options);
      std::vector<float> positions = start.positions;
      Rng rng(5, 17);
      for (int step = 0; step < 24; ++step) {
        CAPTURE(step);
        const int moved = step == 20 ? 289 : 1 + step % 2;
        for (int m = 0; m < moved; ++m) {
          const std::size_t v = moved == 289 ? static_cast<std::size_t>(m)
                                             : static_cast<std::size_t>(rng.uniform() * 289.0);
          if (step == 9 && m == 0) continue;  // nothing moves: every triangle replayed
          positions[3 * v + 2] = static_cast<float>(20.0 + 30.0 * rng.uniform());
        }
        simulator.updatePositions(positions);
        const FastResult result = simulator.evaluate();
        TriangleMeshView now = start;
        now.positions = positions;
        const FastResult fresh = fastFarField(now, lamp, 0.9, grid, options);
        REQUIRE(result.farField.values == fresh.farField.values);
        CHECK(result.interceptedFlux == fresh.interceptedFlux);
        CHECK(result.directFlux == fresh.directFlux);
      }
    }
  }
}

TEST_CASE("FastMethod: the direct light is the lamp's flux through the opening, exact for open and covered cells") {
  // A flat mirror at z = 0 over the rectangle and the lamp 10 mm below it: the upper
  // hemisphere's cells that look through the rectangle get nothing direct, the rest of the
  // sphere exactly Φ/4π · Ω.
  const TriangleMeshView plane = test::heightFieldLattice(5, -100.0, 100.0, -50.0, 50.0, [](double, double) { return 0.0; });
  const CGammaMatrix grid = makeGridMatrix(24, 19);
  const Lamp lamp = isotropicLamp(1000.0, Vec3(0, 0, -10));
  FastOptions options;
  options.occlusionSamples = 6;
  FastResult result = fastFarField(plane, lamp, 0.0, grid, options);
  const std::vector<double> omega = cellSolidAngles(grid);
  double lowerFlux = 0.0, upperFlux = 0.0;
  for (std::size_t i = 0; i < grid.cCount(); ++i) {
    for (std::size_t j = 0; j < grid.gammaCount(); ++j) {
      const std::size_t k = i * grid.gammaCount() + j;
      const CellBounds b = cellBounds(grid, i, j);
      if (b.gammaHiDeg <= 90.0) CHECK(result.farField.values[k] == doctest::Approx(1000.0 / (4.0 * kPi)).epsilon(1e-9));
      (b.gammaHiDeg <= 90.0 ? lowerFlux : upperFlux) += result.farField.values[k] * omega[k];
      // Straight up through the mirror: covered.
      if (b.gammaLoDeg >= 150.0) CHECK(result.farField.values[k] == 0.0);
    }
  }
  // The open cells reach γ = 85° (the γ = 90° cell straddles the horizon).
  CHECK(lowerFlux == doctest::Approx(500.0 * (1.0 - std::cos(radians(85.0)))).epsilon(1e-3));
  CHECK(result.directFlux == doctest::Approx(lowerFlux + upperFlux).epsilon(1e-9));
  // The 200 × 100 mm plane 10 mm away covers the solid angle Ω = 4 asin(ab/√((a²+h²)(b²+h²)))
  // exactly, so the direct flux is Φ(1 − Ω/4π) = 570.295 lm. Measured 569.804 (−0.09 %): the
  // cells the rectangle's edge crosses get their leaving share from 6 × 6 visibility rays each
  // (this mesh takes the ray path), so 2e-3 is about twice that sampling error.
  const double a = 100.0, b = 50.0, h = 10.0;
  const double covered = 4.0 * std::asin(a * b / std::sqrt((a * a + h * h) * (b * b + h * h)));
  CHECK(1000.0 * (1.0 - covered / (4.0 * kPi)) == doctest::Approx(570.295).epsilon(1e-6));
  CHECK(result.directFlux == doctest::Approx(1000.0 * (1.0 - covered / (4.0 * kPi))).epsilon(2e-3));
}

TEST_CASE("FastMethod: the result is the same bit for bit on 1, 2 and 4 threads") {
  const TriangleMeshView dome = shallowDome(33);  // over 2000 triangles: several blocks
  REQUIRE(dome.triangleCount() > 3 * 128);
  const CGammaMatrix grid = makeGridMatrix(34, 25, 0, 90);
  const Lamp lamp = isotropicLamp(1000.0, Vec3(5, -3, 10));
  std::vector<FastResult> results;
  for (int threads : {1, 2, 4}) {
    FastOptions options;
    options.threads = threads;
    results.push_back(fastFarField(dome, lamp, 0.9, grid, options));
  }
  for (std::size_t k = 1; k < results.size(); ++k) {
    CHECK(results[k].farField.values == results[0].farField.values);
    CHECK(results[k].interceptedFlux == results[0].interceptedFlux);
    CHECK(results[k].directFlux == results[0].directFlux);
  }
  CHECK(results[0].interceptedFlux > 0);
  // After an update to a surface that dips below the lamp (so many cells are crossed and
  // refined), still bit for bit.
  std::vector<float> dipped = dome.positions;
  for (std::size_t v = 0; v < dipped.size() / 3; ++v) {
    if (dipped[3 * v] > 10.0f && dipped[3 * v] < 50.0f) dipped[3 * v + 2] = 4.0f;
  }
  std::vector<FastResult> updated;
  for (int threads : {1, 2, 4}) {
    FastOptions options;
    options.threads = threads;
    FastSimulator simulator(dome, lamp, 0.9, grid, options);
    simulator.updatePositions(dipped);
    updated.push_back(simulator.evaluate());
  }
  for (std::size_t k = 1; k < updated.size(); ++k) {
    CHECK(updated[k].farField.values == updated[0].farField.values);
    CHECK(updated[k].directFlux == updated[0].directFlux);
  }
  CHECK(updated[0].directFlux < results[0].directFlux - 10.0);  // the dip shadows part of the opening
}

namespace {

// Solid angle (sr) of the rectangle [0, x] × [0, y] at distance z below a point over its corner.
double cornerRectangleSolidAngle(double x, double y, double z) { return std::atan(x * y / (z * std::sqrt(z * z + x * x + y * y))); }

// Pyramids with their apex over the origin: every face is a plane through the apex and a
// border edge, so along any azimuth from the origin the surface falls linearly to the border and a lamp
// under the apex sees exactly the pyramid's base. The first over [−100, xSplit] × [−50, 50]
// (apex 30 mm), the second, when xSplit < 100, over the rest (apex 20 mm at (75, 0)).
TriangleMeshView pyramids(double xSplit) {
  TriangleMeshView mesh;
  auto add = [&](double x, double y, double z) {
    for (double coordinate : {x, y, z}) mesh.positions.push_back(static_cast<float>(coordinate));
    return static_cast<unsigned>(mesh.positions.size() / 3 - 1);
  };
  const unsigned apex = add(0, 0, 30), p1 = add(-100, -50, 0), p2 = add(xSplit, -50, 0), p3 = add(xSplit, 50, 0),
                 p4 = add(-100, 50, 0);
  // Clockwise seen from above: the fronts face down.
  mesh.indices = {apex, p2, p1, apex, p3, p2, apex, p4, p3, apex, p1, p4};
  if (xSplit < 100.0) {
    const unsigned second = add(0.5 * (xSplit + 100.0), 0, 20), q2 = add(100, -50, 0), q3 = add(100, 50, 0);
    mesh.indices.insert(mesh.indices.end(), {second, q2, p2, second, q3, q2, second, p3, q3, second, p2, p3});
  }
  return mesh;
}

}  // namespace

TEST_CASE("FastMethod: a height-field reflector's direct light is the lamp's flux through its opening, exactly") {
  const CGammaMatrix grid = makeGridMatrix(34, 25, 0, 90);
  const Lamp lamp = isotropicLamp(1000.0, Vec3(0, 0, 10));
  const double intensity = 1000.0 / (4.0 * kPi);
  FastOptions rays;
  rays.exactVisibility = false;
  SUBCASE("one pyramid: the whole 200 x 100 mm opening") {
    const double expected = intensity * 4.0 * cornerRectangleSolidAngle(100.0, 50.0, 10.0);
    CHECK(fastFarField(pyramids(100.0), lamp, 0.0, grid).directFlux == doctest::Approx(expected).epsilon(1e-5));
    // The occlusion rays get it to about 1e-4.
    CHECK(fastFarField(pyramids(100.0), lamp, 0.0, grid, rays).directFlux == doctest::Approx(expected).epsilon(1e-3));
  }
  SUBCASE("two pyramids meeting at z = 0 along x = 50: the opening ends there") {
    const double expected = intensity * 2.0 * (cornerRectangleSolidAngle(100.0, 50.0, 10.0) + cornerRectangleSolidAngle(50.0, 50.0, 10.0));
    CHECK(fastFarField(pyramids(50.0), lamp, 0.0, grid).directFlux == doctest::Approx(expected).epsilon(1e-5));
    CHECK(fastFarField(pyramids(50.0), lamp, 0.0, grid, rays).directFlux == doctest::Approx(expected).epsilon(1e-3));
  }
}

TEST_CASE("FastMethod: a spherical lamp's direct light has the tracer's penumbra at a height field's opening") {
  // A round dish meeting z = 0 at r = 80 mm (flat beyond, out to the square's border) and a
  // 5 mm lamp 15 mm up on its axis (assets/problems/circle.json's): its direct light is cut
  // off around γ* = atan(80 / 15) = 79.4°, blurred by ±asin(5 / 81.4) = ±3.5°. Reflectance 0:
  // the direct light alone, in both.
  const TriangleMeshView dish = test::heightFieldLattice(33, -100.0, 100.0, -100.0, 100.0, [](double x, double y) {
    return std::max(0.0, 40.0 - (x * x + y * y) / 160.0);
  });
  const CGammaMatrix grid = makeGridMatrix(24, 25, 0, 90);
  Lamp lamp = isotropicLamp(1000.0, Vec3(0, 0, 15));
  lamp.radiusMm = 5.0;
  Lamp point = lamp;
  point.radiusMm = 0.0;
  TraceOptions options;
  options.rays = 2000000;
  options.batches = 32;
  options.grid = grid;
  options.seed = 3;
  Material black;
  black.reflectance = 0.0;
  const TraceResult traced = traceFarField(dish, lamp, black, options);
  const FastResult extended = fastFarField(dish, lamp, 0.0, grid), sharp = fastFarField(dish, point, 0.0, grid);
  // The blur moves light between γ rows, hardly in total (the two sides of a chord add to one).
  CHECK(extended.directFlux == doctest::Approx(sharp.directFlux).epsilon(2e-3));
  CHECK(extended.directFlux == doctest::Approx(traced.balance.escaped()).epsilon(3e-3));
  // Row by row (C averaged), in units of the traced row's bar.
  double worstExtended = 0.0, worstSharp = 0.0;
  for (std::size_t j = 0; j < grid.gammaCount(); ++j) {
    double tracedRow = 0.0, variance = 0.0, extendedRow = 0.0, sharpRow = 0.0;
    const double planes = static_cast<double>(grid.cCount());
    for (std::size_t i = 0; i < grid.cCount(); ++i) {
      tracedRow += traced.farField.at(i, j) / planes;
      variance += std::pow(traced.standardError.at(i, j) / planes, 2);
      extendedRow += extended.farField.at(i, j) / planes;
      sharpRow += sharp.farField.at(i, j) / planes;
    }
    // (The γ = 0 row is one cell, its C values made equal: its bar is one value's. Plus the
    // fast method's sampling.)
    const double bar = (j == 0 ? traced.standardError.at(0, 0) : std::sqrt(variance)) + 1e-3 * tracedRow;
    CAPTURE(j);
    CAPTURE(tracedRow);
    CAPTURE(extendedRow);
    CAPTURE(sharpRow);
    worstExtended = std::max(worstExtended, std::abs(extendedRow - tracedRow) / std::max(bar, 1e-9));
    worstSharp = std::max(worstSharp, std::abs(sharpRow - tracedRow) / std::max(bar, 1e-9));
    if (grid.gammaAngles[j] == 75.0 || grid.gammaAngles[j] == 78.75 || grid.gammaAngles[j] == 82.5) {
      CHECK(tracedRow > 1.0);  // inside the penumbra
      CHECK(extendedRow == doctest::Approx(tracedRow).epsilon(0.03));
    }
  }
  // Measured: the worst row 2.0 bars off (the γ = 78.75° row 53.06 traced, 52.62 fast, 59.63
  // sharp; 82.5°: 7.23, 7.26, 0); with the point lamp's sharp edge 71 bars.
  CAPTURE(worstExtended);
  CAPTURE(worstSharp);
  CHECK(worstExtended < 3.5);
  CHECK(worstSharp > 20.0);
  // A measured lamp (here a flat matrix of the same candela) takes the same penumbra, its
  // flux from the column's samples.
  Lamp measured = lamp;
  measured.fluxLm = 0.0;
  CGammaMatrix flat = makeGridMatrix(12, 19);
  for (double& value : flat.values) value = 1000.0 / (4.0 * kPi);
  measured.distribution = flat;
  const FastResult fromMatrix = fastFarField(dish, measured, 0.0, grid);
  CHECK(fromMatrix.directFlux == doctest::Approx(extended.directFlux).epsilon(1e-9));
  for (std::size_t k = 0; k < grid.values.size(); ++k) {
    CHECK(fromMatrix.farField.values[k] == doctest::Approx(extended.farField.values[k]).epsilon(1e-9));
  }
}

TEST_CASE("FastMethod: exact and ray visibility give the same far field, measured lamp and fallback included") {
  // A rippled reflector, 0 at the border, whose ripples shadow part of the opening; a lamp
  // with a C-dependent distribution off the origin.
  const TriangleMeshView rippled = test::heightFieldLattice(23, -100.0, 100.0, -50.0, 50.0, [](double x, double y) {
    const double bump = (1.0 - (x / 100.0) * (x / 100.0)) * (1.0 - (y / 50.0) * (y / 50.0));
    return 40.0 * bump * (1.0 + 0.6 * std::sin(x / 9.0) * std::cos(y / 7.0));
  });
  const CGammaMatrix grid = makeGridMatrix(34, 25, 0, 90);
  Lamp lamp = isotropicLamp(0.0, Vec3(5, -3, 10));
  CGammaMatrix distribution = makeGridMatrix(12, 19);
  for (std::size_t i = 0; i < 12; ++i)
    for (std::size_t j = 0; j < 19; ++j)
      distribution.at(i, j) = 100.0 + 300.0 * std::sin(radians(distribution.gammaAngles[j])) * (1.2 + std::cos(radians(distribution.cAngles[i])));
  correctPoles(distribution);
  lamp.distribution = distribution;
  FastOptions fine;  // rays fine enough to stand for the truth
  fine.exactVisibility = false;
  fine.occlusionSamples = 6;
  fine.visibilitySamples = 30;
  FastOptions coarse;
  coarse.exactVisibility = false;
  const std::vector<double> omega = cellSolidAngles(grid);
  auto distance = [&](const FastResult& a, const FastResult& b) {
    double sum = 0.0;
    for (std::size_t k = 0; k < omega.size(); ++k) sum += omega[k] * std::pow(a.farField.values[k] - b.farField.values[k], 2);
    return std::sqrt(sum);
  };
  const FastResult truth = fastFarField(rippled, lamp, 0.9, grid, fine);
  const FastResult exact = fastFarField(rippled, lamp, 0.9, grid);
  const FastResult usual = fastFarField(rippled, lamp, 0.9, grid, coarse);
  CHECK(exact.directFlux == doctest::Approx(truth.directFlux).epsilon(2e-4));
  CAPTURE(distance(exact, truth));
  CAPTURE(distance(usual, truth));
  CHECK(distance(exact, truth) < 0.5 * distance(usual, truth));
  // Moving to a surface the horizon declines (here the lamp above it) and back: the rays take
  // over and give way again, each time what a fresh simulator gives.
  std::vector<float> low = rippled.positions;
  for (std::size_t v = 0; v < low.size() / 3; ++v) low[3 * v + 2] *= 0.1f;
  TriangleMeshView lowMesh = rippled;
  lowMesh.positions = low;
  FastSimulator simulator(rippled, lamp, 0.9, grid);
  simulator.updatePositions(low);
  CHECK(simulator.evaluate().farField.values == fastFarField(lowMesh, lamp, 0.9, grid).farField.values);
  CHECK(simulator.evaluate().directFlux == fastFarField(lowMesh, lamp, 0.9, grid, coarse).directFlux);
  simulator.updatePositions(rippled.positions);
  CHECK(simulator.evaluate().farField.values == exact.farField.values);
}

TEST_CASE("FastMethod: a height field's faces lit from behind get no light: the flux balance holds and nothing reflects upward") {
  // A dome over 200 × 100 mm that meets z = 0 on the ellipse (x/70)² + (y/35)² = 1 and lies flat
  // at 0 beyond it, the lamp 10 mm up under its 30 mm crown: the flat ring's upper side faces the
  // lamp, but every lamp ray to it crosses the dome first. (The paper's method lit the ring:
  // direct + intercepted above the lamp's flux, and upward light a down-facing mirror cannot send.)
  const TriangleMeshView dome = test::heightFieldLattice(41, -100.0, 100.0, -50.0, 50.0, [](double x, double y) {
    return std::max(0.0, 30.0 * (1.0 - (x / 70.0) * (x / 70.0) - (y / 35.0) * (y / 35.0)));
  });
  const CGammaMatrix sphere = makeGridMatrix(36, 18, 5.0, 175.0);  // γ = 90° is a cell edge
  for (double radius : {0.0, 2.0}) {
    INFO("lamp radius " << radius);
    Lamp lamp = isotropicLamp(1000.0, Vec3(0, 0, 10));
    lamp.radiusMm = radius;
    const FastResult result = fastFarField(dome, lamp, 0.9, sphere);
    // (The penumbra of a spherical lamp is integrated to about 1e-4.)
    CHECK(result.directFlux + result.interceptedFlux <= 1000.0 * (1.0 + (radius > 0.0 ? 1e-3 : 1e-5)));
    CHECK(result.directFlux + result.interceptedFlux == doctest::Approx(1000.0).epsilon(2e-3));
    CHECK(fluxSplit(result.farField).upward == 0.0);
  }
}

TEST_CASE("rotational symmetry averages by solid angle on an uneven C grid") {
  const TriangleMeshView dish = test::paraboloidLattice(17, 60.0, 40.0, 50.0);
  CGammaMatrix grid;
  grid.cAngles = {0, 10, 20, 45, 90, 135, 180, 200, 270, 315};
  for (int g = 0; g <= 180; g += 10) grid.gammaAngles.push_back(g);
  grid.values.assign(grid.cAngles.size() * grid.gammaAngles.size(), 0.0);
  const Lamp lamp = isotropicLamp(1000.0, Vec3(0, 0, 20));
  const FastResult orbits = fastFarField(dish, lamp, 0.9, grid, FastOptions{.subdivision = 4, .rotationalSymmetry = true});
  const FastResult dark = fastFarField(dish, lamp, 0.0, grid, FastOptions{.subdivision = 4});
  for (std::size_t j = 1; j + 1 < grid.gammaCount(); ++j) {
    const double first = orbits.farField.at(0, j) - dark.farField.at(0, j);
    for (std::size_t i = 1; i < grid.cCount(); ++i)
      CHECK(orbits.farField.at(i, j) - dark.farField.at(i, j) == doctest::Approx(first).epsilon(1e-9));
  }
}

TEST_CASE("a measured lamp's open direct light is its exact flux, cell by cell") {
  // One tiny far triangle: the direct light is (almost) all of the lamp's flux; the lamp's own
  // closed-form patch integral (LampSampler::emittedFlux) is the reference.
  CGammaMatrix d = makeGridMatrix(12, 19);
  for (std::size_t i = 0; i < 12; ++i)
    for (std::size_t j = 0; j < 19; ++j)
      d.at(i, j) = 100.0 + 400.0 * std::pow(std::sin(radians(d.gammaAngles[j]) / 2.0), 2) * (1.2 + std::cos(radians(d.cAngles[i])));
  correctPoles(d);
  Lamp lamp = isotropicLamp(0.0);
  lamp.distribution = d;
  TriangleMeshView speck;
  speck.positions = {1000.f, 0.f, 1000.f, 1000.1f, 0.f, 1000.f, 1000.f, 0.1f, 1000.f};
  speck.indices = {0, 1, 2};
  const CGammaMatrix grid = makeGridMatrix(20, 13);  // cells straddle the lamp's C and γ nodes
  const FastResult r = fastFarField(speck, lamp, 0.0, grid);
  const std::vector<double> expected = LampSampler(lamp).cellFluxes(grid), omega = cellSolidAngles(grid);
  double worst = 0.0;
  std::size_t at = 0;
  for (std::size_t k = 0; k < omega.size(); ++k) {
    if (k % 13 == 0 || k % 13 == 12) continue;  // pole rows: the far field holds their C average
    const double e = std::abs(r.farField.values[k] * omega[k] / expected[k] - 1.0);
    if (e > worst) worst = e, at = k;
  }
  CAPTURE(worst);
  CAPTURE(at);
  CAPTURE(r.farField.values[at] * omega[at]);
  CAPTURE(expected[at]);
  CHECK(worst < 1e-3);
  CHECK(r.directFlux == doctest::Approx(LampSampler(lamp).emittedFlux()).epsilon(2e-4));
}

TEST_CASE("FastMethod: pieces at most maxSubtriangleDeg across give a coarse plane mirror the image lamp's far field") {
  // A 200 mm square mirror of 4 x 4 cells (two triangles each) 30 mm over an isotropic lamp,
  // straight under its middle vertex, on a 5 degree grid. The image lamp: below the mirror the
  // intensity is I0 (1 + R) wherever the mirrored direction meets the square (every gamma < 73
  // degrees). The paper's fixed 3 x 3 split leaves pieces up to ~25 degrees across, each one
  // square footprint about its centre's reflection: the nadir cap got no reflected light at all
  // and a cell at gamma 40 degrees 40 % too much (helper-79); pieces of 1 degree meet the image
  // lamp to the footprints' granularity.
  const TriangleMeshView plane = test::horizontalPlane(100.0, 30.0, 5);
  const CGammaMatrix grid = makeGridMatrix(36, 37);
  const Lamp lamp = isotropicLamp(1000.0);
  const double reflectance = 0.9, isotropic = 1000.0 / (4.0 * kPi), expected = isotropic * (1.0 + reflectance);
  // The largest relative deviation from the image lamp over the cells with gamma in [low, high].
  auto worst = [&](const CGammaMatrix& farField, double low, double high) {
    double largest = 0.0;
    for (std::size_t i = 0; i < grid.cCount(); ++i) {
      for (std::size_t j = 0; j < grid.gammaCount(); ++j) {
        if (grid.gammaAngles[j] >= low && grid.gammaAngles[j] <= high)
          largest = std::max(largest, std::abs(farField.at(i, j) / expected - 1.0));
      }
    }
    return largest;
  };
  const FastResult fixed = fastFarField(plane, lamp, reflectance, grid, FastOptions{});
  const FastResult fine = fastFarField(plane, lamp, reflectance, grid, FastOptions{.maxSubtriangleDeg = 1.0});
  // Both keep the flux: the same solid angle intercepted, R of it reflected.
  CHECK(fine.interceptedFlux == doctest::Approx(fixed.interceptedFlux).epsilon(1e-9));
  CHECK(fixed.farField.at(0, 0) == doctest::Approx(isotropic).epsilon(1e-6));  // the lamp's own light only
  CHECK(worst(fixed.farField, 15.0, 60.0) > 0.3);
  CHECK(fine.farField.at(0, 0) == doctest::Approx(expected).epsilon(0.01));
  CHECK(worst(fine.farField, 15.0, 60.0) < 0.02);
  // Next to the pole the C cells are arcs narrower than the pieces (at gamma 5 degrees, 10
  // degrees of C are 0.9 degree): 9 % there, 3 % at 10 degrees.
  CHECK(worst(fine.farField, 5.0, 10.0) < 0.1);
  // What the split leaves, as splitCoarseness measures it.
  const SplitCoarseness coarse = splitCoarseness(plane, lamp, FastOptions{}, 5.0);
  const SplitCoarseness capped = splitCoarseness(plane, lamp, FastOptions{.maxSubtriangleDeg = 1.0}, 5.0);
  CHECK(coarse.widestDeg > 20.0);
  CHECK(coarse.shareWider == doctest::Approx(1.0));
  CHECK(coarse.samples == doctest::Approx(32 * 9));
  CHECK(capped.widestDeg <= 1.2);  // (64 pieces a side at most: a 75 degree triangle's are 1.17 degrees)
  CHECK(capped.shareWider == 0.0);
  CHECK(capped.samples > 100 * coarse.samples);
}

TEST_CASE("checkFastSplit: a finer split's far field, its worst cell, and when it is not worth computing") {
  const Lamp lamp = isotropicLamp(1000.0);
  const CGammaMatrix grid = makeGridMatrix(36, 37);
  // 16 x 16 cells: the whole grid moves by 4 %, but the nadir cap, which weighs little, by 28 %
  // (108.8 cd against 151): warned of by its worst cell (helper-80). (The cells at 5 degrees,
  // arcs narrower than the finer pieces, do not count: grained in the finer far field too.)
  const TriangleMeshView plane16 = test::horizontalPlane(100.0, 30.0, 17);
  const FastResult fixed = fastFarField(plane16, lamp, 0.9, grid, FastOptions{});
  const FastSplitCheck check = checkFastSplit(plane16, lamp, 0.9, grid, FastOptions{}, fixed.farField);
  REQUIRE(check.checked);
  CHECK(check.spacingDeg == doctest::Approx(5.0));
  CHECK(check.widestDeg > 5.0);
  CHECK(check.finerWidestDeg <= 2.5);
  CHECK(check.relativeChange < 0.05);
  CHECK(check.worstGamma == 0.0);
  CHECK(check.worstCd == doctest::Approx(fixed.farField.at(0, 0)));
  CHECK(check.worstCd < 0.8 * check.worstFinerCd);
  CHECK(check.significant());
  // A sliver beside the lamp, whose pieces stay wide, does not take the nadir out of the worst
  // cells' count (the cells counted are those as wide as the finer pieces asked for; they were
  // those as wide as the widest finer piece anywhere; helper-81).
  // (A 0.5 mm lamp, whose blur keeps the sliver whole: one piece 30 degrees across.)
  Lamp small = lamp;
  small.radiusMm = 0.5;
  TriangleMeshView withSliver = plane16;
  const unsigned first = static_cast<unsigned>(withSliver.positions.size() / 3);
  for (const float value : {3.0f, -3.0f, 0.0f, 3.0f, 3.0f, 0.0f, 3.0f, 0.0f, 0.3f}) withSliver.positions.push_back(value);
  for (unsigned k = 0; k < 3; ++k) withSliver.indices.push_back(first + k);
  const FastResult withSliverFixed = fastFarField(withSliver, small, 0.9, grid, FastOptions{});
  const FastSplitCheck sliver = checkFastSplit(withSliver, small, 0.9, grid, FastOptions{}, withSliverFixed.farField);
  REQUIRE(sliver.checked);
  CHECK(sliver.finerWidestDeg > 5.0);
  CHECK(sliver.worstGamma == 0.0);
  CHECK(sliver.significant());
  // The one-off evaluation (no replay records) is the simulator's own, bit for bit.
  CHECK(FastSimulator(plane16, lamp, 0.9, grid, FastOptions{}).evaluate().farField.values == fixed.farField.values);
  // Fine enough already: nothing computed.
  const TriangleMeshView plane100 = test::horizontalPlane(100.0, 30.0, 101);
  const FastSplitCheck fine = checkFastSplit(plane100, lamp, 0.9, grid, FastOptions{}, fixed.farField);
  CHECK_FALSE(fine.checked);
  CHECK(fine.skipped.empty());
  // A split that cannot get finer (64 pieces a side already on one 200 mm triangle pair asked
  // for 0.1 degree): not evaluated again for the same far field.
  // (On a 1 degree grid, where its 1.6 degree pieces are wide.)
  const TriangleMeshView plane1 = test::horizontalPlane(100.0, 30.0, 2);
  const FastOptions capped{.maxSubtriangleDeg = 0.1};
  const CGammaMatrix degreeGrid = makeGridMatrix(36, 181);
  const FastSplitCheck same =
      checkFastSplit(plane1, lamp, 0.9, degreeGrid, capped, fastFarField(plane1, lamp, 0.9, degreeGrid, capped).farField);
  CHECK_FALSE(same.checked);
  CHECK(same.widestDeg > 1.0);  // (wider than the 1 degree grid's spacing)
  // … which the key asked for: said (it was silent; helper-81).
  CHECK(same.skipped.find("fast_subtriangle_deg 0.1 is not reached: the pieces stay up to") == 0);
  // A grid of over 2^18 cells: skipped before any evaluation, saying why (the far field given is not read).
  const CGammaMatrix fineGrid = makeGridMatrix(1024, 257);
  const FastSplitCheck big = checkFastSplit(plane16, lamp, 0.9, fineGrid, FastOptions{}, fineGrid);
  CHECK_FALSE(big.checked);
  CHECK(big.skipped.find("262144 cells") != std::string::npos);
}
