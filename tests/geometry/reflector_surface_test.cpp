#include "geometry/reflector_surface.h"

#include <doctest/doctest.h>

#include "core/error.h"

using namespace reflector;

TEST_CASE("setHeights moves free vertices only, keeps the topology and bumps the version") {
  Lattice lattice(Border::rectangle(200, 100), 4, 8);
  ReflectorSurface surface(lattice);
  std::vector<unsigned> before = surface.triangleIndices();
  CHECK(surface.version() == 0);
  std::vector<double> heights(lattice.pointCount());
  for (std::size_t i = 0; i < heights.size(); ++i) heights[i] = 10.0 + static_cast<double>(i);
  surface.setHeights(heights);
  CHECK(surface.version() == 1);
  CHECK(surface.triangleIndices() == before);
  for (std::size_t v = 0; v < surface.mesh().vertexCount(); ++v) {
    Vec3 p = surface.mesh().position(v);
    if (surface.isFreeVertex(v)) {
      auto index = static_cast<std::size_t>(surface.latticeIndexOfVertex(v));
      CHECK(p.z == heights[index]);
      CHECK(p.x == doctest::Approx(lattice.point(index).x));
      CHECK(surface.mesh().latticeIndex(v) == surface.latticeIndexOfVertex(v));
    } else {
      CHECK(p.z == 0.0);
    }
  }
  CHECK_THROWS_AS(surface.setHeights({1.0}), std::invalid_argument);
}

TEST_CASE("normals point down, towards a lamp below the dome") {
  Lattice lattice(Border::circle(100, 48), 8, 8);
  ReflectorSurface surface(lattice);
  surface.setHeights(std::vector<double>(lattice.pointCount(), 40.0));
  for (std::size_t f = 0; f < surface.mesh().faceCount(); ++f) CHECK(surface.mesh().faceNormal(f).z < 0.0);
}

TEST_CASE("heightAt interpolates the piecewise-linear surface exactly for a plane") {
  Lattice lattice(Border::rectangle(200, 100), 8, 8);
  ReflectorSurface surface(lattice);
  // A tilted plane on the free points: z = 20 + 0.1 x + 0.05 y.
  std::vector<double> heights(lattice.pointCount());
  for (std::size_t i = 0; i < heights.size(); ++i) heights[i] = 20.0 + 0.1 * lattice.point(i).x + 0.05 * lattice.point(i).y;
  surface.setHeights(heights);
  // Inside the hull of the lattice points the surface is that plane.
  for (Vec2 p : {Vec2{0, 0}, Vec2{-80, -30}, Vec2{70, 40}, Vec2{lattice.x(3), lattice.y(5)}}) {
    CHECK(surface.heightAt(p) == doctest::Approx(20.0 + 0.1 * p.x + 0.05 * p.y).epsilon(1e-12));
  }
  CHECK(surface.heightAt({-100, 0}) == doctest::Approx(0.0).epsilon(1e-12));  // on the border
  CHECK(surface.heightAt({300, 0}) == 0.0);                                   // outside
}

TEST_CASE("a border closer to itself than the lattice resolves is the user's input: InputError naming it and where") {
  // A comb of 30 teeth 0.002 mm apart along 45 degree edges: on 64 x 64 its cut pieces met as a
  // non-manifold mesh, "internal error" (exit 1).
  std::vector<Vec2> comb;
  for (int k = 0; k < 30; ++k) {
    comb.push_back({0.002 * k, 0.0});
    comb.push_back({0.002 * k + 100.0, 100.0});
  }
  comb.push_back({0.002 * 30 + 100.0, -10.0});
  comb.push_back({-10.0, -10.0});
  Border border = Border::polygon(comb);
  CHECK_NOTHROW(ReflectorSurface(Lattice(border, 32, 32)));
  border.setOrigin("comb.json: key 'border.points_mm'");
  try {
    ReflectorSurface surface(Lattice(border, 64, 64));
    FAIL("the comb was tessellated on 64 x 64");
  } catch (const InputError& error) {
    const std::string message = error.what();
    CHECK(message.starts_with("comb.json: key 'border.points_mm': the 64 x 64 lattice cannot be tessellated near ("));
    CHECK(message.find("mm: parts of the border lie closer together there than its cells resolve") != std::string::npos);
  }
}
