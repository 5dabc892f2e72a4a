#include "geometry/symmetry_map.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "geometry/reflector_surface.h"

using namespace reflector;

namespace {

std::vector<double> randomParameters(std::size_t count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(5.0, 55.0);
  std::vector<double> eta(count);
  for (double& value : eta) value = uniform(rng);
  return eta;
}

// Every mesh vertex has its mirror image among the vertices, at the same height, to 1e-9.
void checkMirrored(const TriangleMesh& mesh, bool mirrorX, bool mirrorY) {
  std::vector<Vec3> positions = mesh.positions();
  double worst = 0.0;
  for (Vec3 p : positions) {
    Vec3 image{mirrorX ? -p.x : p.x, mirrorY ? -p.y : p.y, p.z};
    double best = 1e300;
    for (Vec3 q : positions) best = std::min(best, glm::length(q - image));
    worst = std::max(worst, best);
  }
  CHECK(worst < 1e-9);
}

}  // namespace

TEST_CASE("the paper's 2x4 start has 4 parameters under bilateral symmetry") {
  Lattice lattice(Border::rectangle(200, 100), 2, 4);
  CHECK(ParameterMap(lattice, SymmetryKind::None).parameterCount() == 8);
  CHECK(ParameterMap(lattice, SymmetryKind::Bilateral).parameterCount() == 4);
  CHECK(ParameterMap(lattice, SymmetryKind::Biaxial).parameterCount() == 2);
  ParameterMap bilateral(lattice, SymmetryKind::Bilateral);
  // (x, y) and (x, -y) share a parameter.
  CHECK(bilateral.parameterOfPoint(lattice.index(0, 0)) == bilateral.parameterOfPoint(lattice.index(0, 3)));
  CHECK(bilateral.parameterOfPoint(lattice.index(1, 1)) == bilateral.parameterOfPoint(lattice.index(1, 2)));
  CHECK(bilateral.parameterOfPoint(lattice.index(0, 0)) != bilateral.parameterOfPoint(lattice.index(1, 0)));
  // Odd ny: the middle row is its own mirror.
  CHECK(ParameterMap(Lattice(Border::rectangle(200, 100), 2, 5), SymmetryKind::Bilateral).parameterCount() == 6);
}

TEST_CASE("symmetric parameters give meshes symmetric to 1e-9, for rectangle, ellipse and circle borders") {
  for (const Border& border : {Border::rectangle(200, 100), Border::ellipse(120, 60, 72), Border::circle(80, 64)}) {
    for (auto [nx, ny] : {std::pair{2, 4}, {7, 6}, {16, 16}}) {
      Lattice lattice(border, nx, ny);
      for (auto [kind, mirrorX, mirrorY] : {std::tuple{SymmetryKind::Bilateral, false, true}, {SymmetryKind::Biaxial, true, true}}) {
        ParameterMap map(lattice, kind);
        ReflectorSurface surface(lattice);
        surface.setHeights(map.heightsFromParameters(randomParameters(map.parameterCount(), 3)));
        // Copies: clang 14 cannot capture structured bindings in CAPTURE's lambda.
        const int latticeNx = nx;
        const char* kindName = symmetryKindName(kind);
        CAPTURE(latticeNx);
        CAPTURE(kindName);
        checkMirrored(surface.mesh(), false, mirrorY);
        if (mirrorX) checkMirrored(surface.mesh(), true, false);
      }
    }
  }
}

TEST_CASE("heights -> parameters -> heights is exact for symmetric heights and averages the rest") {
  Lattice lattice(Border::rectangle(200, 100), 6, 8);
  ParameterMap map(lattice, SymmetryKind::Biaxial);
  std::vector<double> eta = randomParameters(map.parameterCount(), 5);
  std::vector<double> heights = map.heightsFromParameters(eta);
  std::vector<double> back = map.parametersFromHeights(heights);
  for (std::size_t p = 0; p < eta.size(); ++p) CHECK(back[p] == doctest::Approx(eta[p]).epsilon(1e-14));
  // An asymmetric bump is averaged over its orbit of four.
  std::vector<double> bumped = heights;
  bumped[lattice.index(0, 0)] += 4.0;
  CHECK(map.parametersFromHeights(bumped)[static_cast<std::size_t>(map.parameterOfPoint(lattice.index(0, 0)))] ==
        doctest::Approx(eta[static_cast<std::size_t>(map.parameterOfPoint(lattice.index(0, 0)))] + 1.0));
  // A border that is not symmetric: unmatched points keep their own parameter.
  Lattice l(Border::polygon({{-100, -50}, {100, -50}, {100, 0}, {0, 0}, {0, 50}, {-100, 50}}), 4, 4);
  ParameterMap lMap(l, SymmetryKind::Bilateral);
  // x < 0: 8 free points in 4 mirror pairs; x > 0: 4 free points below y = 0 whose images
  // (in the notch) are fixed, each alone.
  CHECK(lMap.parameterCount() == 4 + 4);
  // ... and are counted and warned about; a symmetric border has none.
  CHECK(lMap.unmatchedPoints() == 4);
  REQUIRE(lMap.unmatchedWarning());
  CHECK(*lMap.unmatchedWarning() ==
        "symmetry 'bilateral': 4 of 12 free points of the 4 x 4 lattice lack a mirror image among its free points (the "
        "border is not symmetric about the axes): they keep heights of their own");
  // Biaxial on the same L: every point lacks one of its three images, none all of them — each
  // shares a height with the images it has (the warning said they kept their own).
  ParameterMap biaxial(l, SymmetryKind::Biaxial);
  CHECK(biaxial.unmatchedPoints() == 12);
  for (const auto& members : biaxial.members()) CHECK(members.size() > 1);
  CHECK(biaxial.unmatchedWarning()->ends_with("each shares its height with the images it has"));
  CHECK(ParameterMap(Lattice(Border::rectangle(200, 100), 2, 4), SymmetryKind::Biaxial).unmatchedPoints() == 0);
  CHECK_FALSE(ParameterMap(Lattice(Border::rectangle(200, 100), 2, 4), SymmetryKind::Biaxial).unmatchedWarning());
  CHECK_FALSE(ParameterMap(l, SymmetryKind::None).unmatchedWarning());
}

TEST_CASE("rotational: a radial profile in knots, exact for piecewise-linear profiles") {
  Lattice lattice(Border::circle(100, 64), 16, 16);
  ParameterMap map(lattice, SymmetryKind::Rotational, Vec2(0.0));
  CHECK(map.parameterCount() == 9);  // max(nx, ny)/2 + 1
  std::vector<double> eta = randomParameters(map.parameterCount(), 9);
  std::vector<double> heights = map.heightsFromParameters(eta);
  // Equal radius, equal height.
  CHECK(heights[lattice.index(3, 8)] == doctest::Approx(heights[lattice.index(8, 3)]).epsilon(1e-12));
  CHECK(heights[lattice.index(3, 8)] == doctest::Approx(heights[lattice.index(12, 7)]).epsilon(1e-12));
  std::vector<double> back = map.parametersFromHeights(heights);
  for (std::size_t k = 0; k < eta.size(); ++k) CHECK(back[k] == doctest::Approx(eta[k]).epsilon(1e-6));
  // An off-centre axis, and a lattice with one radius only.
  ParameterMap offCentre(lattice, SymmetryKind::Rotational, Vec2(20.0, -10.0));
  CHECK(offCentre.knotRadii().front() < offCentre.knotRadii().back());
  ParameterMap single(Lattice(Border::rectangle(100, 100), 2, 2), SymmetryKind::Rotational, Vec2(0.0));
  CHECK(single.parameterCount() == 1);
}

TEST_CASE("symmetrizeWithin keeps a shape clamped at 0 in the case, where the rotational fit overshoots") {
  // The 64 × 64 circle's start, a sphere of radius 60 about the border's centre clamped at 0
  // beyond r = 60: the profile's least-squares fit rings below 0 at that kink (the case penalty
  // read 13 960 against its Error_2 of 804).
  Lattice lattice(Border::circle(80, 96), 64, 64);
  ParameterMap map(lattice, SymmetryKind::Rotational, Vec2(0.0));
  std::vector<double> sphere(lattice.pointCount(), 0.0);
  for (std::size_t i : lattice.freeIndices()) {
    const Vec2 p = lattice.point(i);
    sphere[i] = std::sqrt(std::max(0.0, 3600.0 - p.x * p.x - p.y * p.y));
  }
  const std::vector<double> fitted = map.symmetrize(sphere), within = map.symmetrizeWithin(sphere, 0.0, 70.0);
  double lowest = 0.0, lowestWithin = 1e9, largestMove = 0.0;
  for (std::size_t i : lattice.freeIndices()) {
    lowest = std::min(lowest, fitted[i]);
    lowestWithin = std::min(lowestWithin, within[i]);
    CHECK(within[i] <= 70.0);
    largestMove = std::max(largestMove, std::abs(within[i] - fitted[i]));
  }
  CHECK(lowest < -0.01);        // the plain fit leaves the case
  CHECK(lowestWithin >= 0.0);   // the clamped one does not
  // Its parameters are the fit's, clamped (no height moves by more than the worst knot's
  // overshoot), and a round trip keeps them.
  std::vector<double> clamped = map.parametersFromHeights(sphere);
  double overshoot = 0.0;
  for (double& value : clamped) {
    overshoot = std::max(overshoot, -value);
    value = std::clamp(value, 0.0, 70.0);
  }
  CHECK(largestMove <= overshoot + 1e-12);
  const std::vector<double> back = map.parametersFromHeights(within);
  for (std::size_t k = 0; k < clamped.size(); ++k) CHECK(back[k] == doctest::Approx(clamped[k]).epsilon(1e-6).scale(1.0));
  // A class map's means stay where the heights are: the same as symmetrize, bit for bit.
  Lattice rectangle(Border::rectangle(200, 100), 6, 8);
  ParameterMap bilateral(rectangle, SymmetryKind::Bilateral);
  std::vector<double> heights = randomParameters(rectangle.pointCount(), 4);
  CHECK(bilateral.symmetrizeWithin(heights, 0.0, 60.0) == bilateral.symmetrize(heights));
}

TEST_CASE("the symmetrized start's warning names a rotational fit as a fit, a class map's as asymmetry") {
  // An exactly rotational sphere, clamped at 0 inside the border, moves under the rotational
  // map's least-squares profile: the warning says why, not that the shape is asymmetric.
  Lattice circle(Border::circle(75, 64), 16, 16);
  ParameterMap rotational(circle, SymmetryKind::Rotational, Vec2(0.0));
  const std::string fit = symmetrizedShapeWarning(rotational, 3.42181);
  CHECK(fit.find("rotational profile of " + std::to_string(rotational.parameterCount()) + " knots") != std::string::npos);
  CHECK(fit.find("moved by up to 3.42 mm") != std::string::npos);
  CHECK(fit.find("not rotational-symmetric") == std::string::npos);
  Lattice rectangle(Border::rectangle(200, 100), 6, 8);
  ParameterMap bilateral(rectangle, SymmetryKind::Bilateral);
  CHECK(symmetrizedShapeWarning(bilateral, 0.5) == "the start shape is not bilateral-symmetric; symmetrized (heights moved by up to 0.5 mm)");
}

TEST_CASE("equalHeightGroups: a class map's mirror images, a rotational map's rings of one radius") {
  const Lattice lattice(Border::circle(80, 96), 16, 16);
  // Rotational about an axis off the centre: every group at one radius from it, every free
  // point whose radius another shares in one group, none with fewer than two.
  const Vec2 axis(3.0, -2.0);
  const auto rings = ParameterMap(lattice, SymmetryKind::Rotational, axis).equalHeightGroups();
  std::size_t grouped = 0;
  for (const auto& ring : rings) {
    REQUIRE(ring.size() >= 2);
    grouped += ring.size();
    for (std::size_t i : ring)
      CHECK(glm::length(lattice.point(i) - axis) == doctest::Approx(glm::length(lattice.point(ring.front()) - axis)).epsilon(1e-9));
  }
  std::size_t shared = 0;
  for (std::size_t i : lattice.freeIndices()) {
    std::size_t sameRadius = 0;
    for (std::size_t j : lattice.freeIndices())
      sameRadius += std::abs(glm::length(lattice.point(i) - axis) - glm::length(lattice.point(j) - axis)) <= 1e-6 ? 1 : 0;
    shared += sameRadius >= 2 ? 1 : 0;
  }
  CHECK(grouped == shared);
  // Bilateral about y = 0 on the centred lattice: pairs of mirror images (points on y = 0 are
  // their own image, in no group).
  const auto pairs = ParameterMap(lattice, SymmetryKind::Bilateral).equalHeightGroups();
  REQUIRE(!pairs.empty());
  for (const auto& pair : pairs) {
    REQUIRE(pair.size() == 2);
    CHECK(lattice.point(pair[0]).x == doctest::Approx(lattice.point(pair[1]).x));
    CHECK(lattice.point(pair[0]).y == doctest::Approx(-lattice.point(pair[1]).y));
  }
  CHECK(ParameterMap(lattice, SymmetryKind::None).equalHeightGroups().empty());
}
