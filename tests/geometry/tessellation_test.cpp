#include "geometry/tessellation.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <optional>
#include <random>

#include "core/error.h"

#include "geometry/mesh_checks.h"
#include "geometry/reflector_surface.h"

using namespace reflector;

namespace {

double tessellatedArea(const Tessellation& t) {
  double area = 0.0;
  for (const auto& tri : t.triangles) {
    Vec2 a = t.vertices[tri[0]].position, b = t.vertices[tri[1]].position, c = t.vertices[tri[2]].position;
    area += 0.5 * ((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x));
  }
  return area;
}

Border lShape() { return Border::polygon({{-100, -50}, {100, -50}, {100, 0}, {0, 0}, {0, 50}, {-100, 50}}); }

}  // namespace

TEST_CASE("a rectangle's tessellation covers exactly its area, for every lattice size") {
  Border rectangle = Border::rectangle(200, 100);
  for (auto [nx, ny] : {std::pair{2, 4}, {1, 1}, {3, 5}, {16, 16}, {32, 64}, {128, 128}}) {
    Lattice lattice(rectangle, nx, ny);
    Tessellation t = tessellate(lattice);
    CAPTURE(lattice.nx());  // not nx itself: clang 14 cannot capture structured bindings
    CAPTURE(lattice.ny());
    CHECK(tessellatedArea(t) == doctest::Approx(20000.0).epsilon(1e-12));
    std::size_t free = 0;
    for (const auto& v : t.vertices) free += v.latticeIndex >= 0 ? 1 : 0;
    CHECK(free == lattice.freeCount());
    CHECK(free == static_cast<std::size_t>(nx * ny));
    // Every triangle is counter-clockwise with positive area.
    for (const auto& tri : t.triangles) {
      Vec2 a = t.vertices[tri[0]].position, b = t.vertices[tri[1]].position, c = t.vertices[tri[2]].position;
      CHECK((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x) > 0.0);
    }
  }
}

TEST_CASE("the paper's 2x4 rectangle: 8 free points, border strip from crossings and corners") {
  Lattice lattice(Border::rectangle(200, 100), 2, 4);
  Tessellation t = tessellate(lattice);
  // 8 lattice points + 4 corners + crossings: 2 vertical lines × 2 edges + 4 horizontal × 2 edges.
  CHECK(t.vertices.size() == 8 + 4 + 4 + 8);
  // Cells: 3 × 5 = 15; 1 × 3 inner cells give 2 triangles each; border cells are quads or
  // corner squares, each 2 triangles too.
  CHECK(t.triangles.size() == 30);
}

TEST_CASE("circle and L-shaped polygon: area matches the border polygon and converges to the curve") {
  for (int n : {2, 4, 8, 16, 32, 64, 128}) {
    CAPTURE(n);
    Border circle = Border::circle(100, 4 * n + 16);
    Tessellation t = tessellate(Lattice(circle, n, n));
    CHECK(tessellatedArea(t) == doctest::Approx(circle.area()).epsilon(1e-3));
    Border l = lShape();
    Tessellation tl = tessellate(Lattice(l, n, 2 * n));
    CHECK(tessellatedArea(tl) == doctest::Approx(15000.0).epsilon(1e-9));
  }
  double previousError = 1.0;
  for (int n : {4, 16, 64}) {
    Border circle = Border::circle(100, 8 * n);
    double error = std::abs(tessellatedArea(tessellate(Lattice(circle, n, n))) - kPi * 1e4) / (kPi * 1e4);
    CHECK(error < previousError);
    previousError = error;
  }
  CHECK(previousError < 1e-3);
}

TEST_CASE("tessellated meshes are manifold with one boundary loop on the border") {
  std::vector<std::pair<std::string, Border>> borders = {
      {"rectangle", Border::rectangle(200, 100)},
      {"circle", Border::circle(100, 64)},
      {"ellipse", Border::ellipse(120, 60, 72)},
      {"L", lShape()},
      {"triangle", Border::polygon({{0, 0}, {100, 10}, {30, 80}})},
      {"comb", Border::polygon({{0, 0}, {100, 0}, {100, 100}, {80, 100}, {80, 20}, {60, 20}, {60, 100}, {40, 100},
                                {40, 20}, {20, 20}, {20, 100}, {0, 100}})},
  };
  for (const auto& [name, border] : borders) {
    for (auto [nx, ny] : {std::pair{2, 4}, {3, 3}, {7, 5}, {16, 16}, {50, 20}, {128, 128}}) {
      Lattice lattice(border, nx, ny);
      ReflectorSurface surface(lattice);
      std::vector<double> heights(lattice.pointCount(), 20.0);
      surface.setHeights(heights);
      test::checkReflectorMesh(surface.mesh(), border, lattice.snapTolerance(),
                               name + " " + std::to_string(nx) + "x" + std::to_string(ny));
    }
  }
}

TEST_CASE("borders through lattice lines and points are snapped, not degenerate") {
  // Vertices exactly on the lattice lines x = ±50 (nx = 2) and on lattice points.
  Border diamond = Border::polygon({{-100, 0}, {-50, -37.5}, {0, -50}, {50, -12.5}, {100, 0}, {50, 37.5}, {0, 50}, {-50, 12.5}});
  for (auto [nx, ny] : {std::pair{2, 4}, {4, 4}, {4, 8}, {8, 16}}) {
    Lattice lattice(diamond, nx, ny);
    ReflectorSurface surface(lattice);
    surface.setHeights(std::vector<double>(lattice.pointCount(), 10.0));
    test::checkReflectorMesh(surface.mesh(), diamond, lattice.snapTolerance(), "diamond " + std::to_string(nx));
    CHECK(tessellatedArea(tessellate(lattice)) == doctest::Approx(diamond.area()).epsilon(1e-9));
  }
  // A circle whose vertices land on grid lines (60° vertex at x = 50).
  Border hexagon = Border::circle(100, 6);
  Lattice lattice(hexagon, 2, 4);
  ReflectorSurface surface(lattice);
  test::checkReflectorMesh(surface.mesh(), hexagon, lattice.snapTolerance(), "hexagon");
}

TEST_CASE("random star polygons, many on a 12.5 mm grid that hits lattice lines and points") {
  std::mt19937 rng(20240601);  // seeded: the same polygons every run
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  int tested = 0;
  for (int trial = 0; trial < 600; ++trial) {
    int n = 3 + static_cast<int>(uniform(rng) * 40);
    bool onGrid = trial % 2 == 0;
    std::vector<Vec2> points;
    for (int k = 0; k < n; ++k) {
      double angle = 2 * kPi * k / n, radius = 30 + 70 * uniform(rng);
      Vec2 p{radius * std::cos(angle), 0.7 * radius * std::sin(angle)};
      points.push_back(onGrid ? glm::round(p / 12.5) * 12.5 : p);
    }
    int nx = 1 + static_cast<int>(uniform(rng) * 40), ny = 1 + static_cast<int>(uniform(rng) * 40);
    std::optional<Border> border;
    try {
      border = Border::polygon(points);
    } catch (const InputError&) {
      continue;  // rounding onto the grid can fold a polygon; those are refused, as they should be
    }
    ++tested;
    Lattice lattice(*border, nx, ny);
    ReflectorSurface surface(lattice);
    MeshTopology topology = surface.mesh().topology();
    CAPTURE(trial);
    CAPTURE(topology.toString());
    CHECK(topology.manifold());
    CHECK(topology.oriented());
    CHECK(topology.boundaryLoops.size() == 1);
    CHECK(topology.degenerateFaceCount == 0);
    CHECK(-surface.mesh().signedProjectedArea() == doctest::Approx(border->area()).epsilon(1e-3));
  }
  CHECK(tested > 400);
}

namespace {

// tessellation.h: border corners win the merge (corner > crossing > lattice point), so they stay
// exactly; a lattice point next to the border is merged onto it, so no fixed vertex is off it.
void checkCornersKeptAndFixedOnBorder(const Lattice& lattice, const std::string& label) {
  INFO(label);
  Tessellation t = tessellate(lattice);
  for (Vec2 corner : lattice.border().points()) {
    bool found = false;
    for (const auto& v : t.vertices) found = found || v.position == corner;
    CHECK(found);
  }
  double worst = 0.0;
  for (const auto& v : t.vertices) {
    if (v.latticeIndex < 0) worst = std::max(worst, lattice.border().distance(v.position));
  }
  CHECK(worst <= 1e-9 * std::max(lattice.cellWidth(), lattice.cellDepth()));
}

}  // namespace

TEST_CASE("border corners are kept exactly and every fixed vertex lies on the border") {
  // Two designed borders (a corner 0.4 tolerance from the line x = 25, whose edge crosses it
  // 0.0108 mm away; lattice points 0.6 tolerance inside a notch edge) and seeded random stars.
  checkCornersKeptAndFixedOnBorder(Lattice(Border::polygon({{-100, -50}, {100, -50}, {100, 0}, {25.01, 0}, {-100, 50}}), 4, 4),
                                   "corner near a line");
  checkCornersKeptAndFixedOnBorder(
      Lattice(Border::polygon({{-100, -50}, {100, -50}, {100, 0}, {25.015, 0}, {25.015, 50}, {-100, 50}}), 4, 4),
      "lattice points next to an edge");
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    int n = 3 + static_cast<int>(uniform(rng) * 30);
    std::vector<Vec2> points;
    for (int k = 0; k < n; ++k) {
      double angle = 2 * kPi * k / n, radius = 30 + 70 * uniform(rng);
      points.push_back({radius * std::cos(angle), 0.7 * radius * std::sin(angle)});
    }
    int nx = 1 + static_cast<int>(uniform(rng) * 30), ny = 1 + static_cast<int>(uniform(rng) * 30);
    checkCornersKeptAndFixedOnBorder(Lattice(Border::polygon(points), nx, ny), "star " + std::to_string(trial));
  }
}

TEST_CASE("an inner cell is split along its lower-left to upper-right diagonal") {
  // Heights 10 at the cell's lower-left and upper-right points, 0 elsewhere: on that diagonal the
  // surface is 10 (the other diagonal gives 5 there); at (3/4, 1/4) barycentric (1/4, 1/2, 1/4) gives 5.
  Lattice lattice(Border::rectangle(100, 100), 4, 4);
  ReflectorSurface surface(lattice);
  std::vector<double> heights(lattice.pointCount(), 0.0);
  heights[lattice.index(1, 1)] = 10.0;
  heights[lattice.index(2, 2)] = 10.0;
  surface.setHeights(heights);
  CHECK(surface.heightAt({-12.5 + 0.25 * 25, -12.5 + 0.25 * 25}) == doctest::Approx(10.0));
  CHECK(surface.heightAt({-12.5 + 0.75 * 25, -12.5 + 0.75 * 25}) == doctest::Approx(10.0));
  CHECK(surface.heightAt({-12.5 + 0.75 * 25, -12.5 + 0.25 * 25}) == doctest::Approx(5.0));
}

namespace {

// Whether every triangle's mirror image (y -> −y, or x -> −x) is a triangle of the tessellation
// to within tolerance (mm: a vertex merged by snapping may lie that far off its image), the
// middle row of cells (between the two lattice lines nearest the axis) left out.
bool mirrorInvariant(const Tessellation& t, const Lattice& lattice, bool mirrorY, double tolerance = 1e-9) {
  const int n = mirrorY ? lattice.ny() : lattice.nx();
  const double low = mirrorY ? lattice.y(n / 2 - 1) : lattice.x(n / 2 - 1), high = mirrorY ? lattice.y(n / 2) : lattice.x(n / 2);
  auto image = [&](Vec2 p) { return mirrorY ? Vec2(p.x, -p.y) : Vec2(-p.x, p.y); };
  auto corners = [&](const std::array<unsigned, 3>& tri) {
    return std::array<Vec2, 3>{t.vertices[tri[0]].position, t.vertices[tri[1]].position, t.vertices[tri[2]].position};
  };
  auto near = [&](Vec2 a, Vec2 b) { return glm::length(a - b) <= tolerance; };
  auto same = [&](const std::array<Vec2, 3>& a, const std::array<Vec2, 3>& b) {
    std::array<int, 3> order{0, 1, 2};
    do {
      if (near(a[0], b[order[0]]) && near(a[1], b[order[1]]) && near(a[2], b[order[2]])) return true;
    } while (std::next_permutation(order.begin(), order.end()));
    return false;
  };
  for (const auto& tri : t.triangles) {
    const auto c = corners(tri);
    const double centre = mirrorY ? (c[0].y + c[1].y + c[2].y) / 3 : (c[0].x + c[1].x + c[2].x) / 3;
    if (n % 2 == 0 && centre > low && centre < high) continue;
    const std::array<Vec2, 3> mirrored{image(c[0]), image(c[1]), image(c[2])};
    if (std::none_of(t.triangles.begin(), t.triangles.end(), [&](const auto& other) { return same(mirrored, corners(other)); })) {
      return false;
    }
  }
  return true;
}

}  // namespace

TEST_CASE("a mirrored cell split makes the tessellation of a symmetric border its own mirror image") {
  const std::vector<std::pair<std::string, Border>> borders = {
      {"rectangle", Border::rectangle(200, 100)},
      {"circle", Border::circle(100, 64)},
      {"ellipse", Border::ellipse(120, 60, 72)},
      {"T", Border::polygon({{-100, 20}, {-20, 20}, {-20, -50}, {20, -50}, {20, 20}, {100, 20}, {100, 50}, {-100, 50}})},
  };
  for (const auto& entry : borders) {
    // (Plain names, not structured bindings: clang 14 cannot capture those in CAPTURE's lambda.)
    const std::string& name = entry.first;
    const Border& border = entry.second;
    for (auto [nx, ny] : {std::pair{2, 4}, {4, 8}, {8, 8}, {16, 32}, {7, 5}}) {
      CAPTURE(name);
      const int cells = nx * 1000 + ny;
      CAPTURE(cells);
      const bool aboutX = name != "T";  // the T is symmetric about the y axis only
      Lattice paper(border, nx, ny);
      Tessellation plain = tessellate(paper);
      CHECK_FALSE(plain.mirrored);
      Lattice mirroredY(border, nx, ny, aboutX ? CellSplit::MirroredY : CellSplit::MirroredXY);
      Tessellation t = tessellate(mirroredY);
      // The same vertices and area, the triangles mirrored.
      CHECK(t.vertices.size() == plain.vertices.size());
      CHECK(tessellatedArea(t) == doctest::Approx(tessellatedArea(plain)).epsilon(1e-12));
      if (aboutX) {
        CHECK(t.mirrored);
        CHECK(mirrorInvariant(t, mirroredY, true));
        // The paper's one diagonal is not (a test that could not fail would prove nothing).
        if (nx > 1 && ny > 2) CHECK_FALSE(mirrorInvariant(plain, paper, true));
        ReflectorSurface surface(mirroredY);
        surface.setHeights(std::vector<double>(mirroredY.pointCount(), 20.0));
        test::checkReflectorMesh(surface.mesh(), border, mirroredY.snapTolerance(), name + " mirrored");
      } else {
        // Not symmetric about the x axis: the whole mirrored split is refused, the paper's kept.
        CHECK_FALSE(t.mirrored);
        CHECK(t.triangles == plain.triangles);
      }
      Lattice biaxial(border, nx, ny, CellSplit::MirroredXY);
      Tessellation both = tessellate(biaxial);
      if (aboutX) {
        CHECK(both.mirrored);
        CHECK(mirrorInvariant(both, biaxial, true));
        CHECK(mirrorInvariant(both, biaxial, false));
        ReflectorSurface surface(biaxial);
        surface.setHeights(std::vector<double>(biaxial.pointCount(), 20.0));
        test::checkReflectorMesh(surface.mesh(), border, biaxial.snapTolerance(), name + " biaxial");
      }
    }
  }
  // Borders where snapping merges a vertex near the border into the one made first, which on the
  // two sides of the axis are not mirror images (0.0085 mm apart on the octagon): still mirrored,
  // each image within the snap tolerance (the paper's split was kept before).
  const Border octagon = Border::polygon({{127.84, 0.0}, {62.003, 40.9}, {-25.327, 92.437}, {-69.951, 58.315}, {-123.353, 0.0},
                                          {-69.951, -58.315}, {-25.327, -92.437}, {62.003, -40.9}});
  const Border twelve = Border::polygon({{114.534, 0.0}, {117.426, 14.189}, {108.114, 14.382}, {84.168, 45.535}, {52.193, 31.359},
                                         {-5.921, 69.083}, {-4.581, 53.166}, {-13.323, 100.879}, {-80.976, 16.337}, {-83.077, 0.0},
                                         {-80.976, -16.337}, {-13.323, -100.879}, {-4.581, -53.166}, {-5.921, -69.083},
                                         {52.193, -31.359}, {84.168, -45.535}, {108.114, -14.382}, {117.426, -14.189}});
  for (const auto& [border, size] : {std::pair{octagon, std::pair{19, 15}}, {twelve, std::pair{4, 8}}}) {
    Lattice lattice(border, size.first, size.second, CellSplit::MirroredY);
    const Tessellation t = tessellate(lattice);
    CHECK(t.mirrored);
    CHECK_FALSE(mirrorInvariant(t, lattice, true));
    CHECK(mirrorInvariant(t, lattice, true, lattice.snapTolerance()));
    CHECK(tessellatedArea(t) == doctest::Approx(border.area()).epsilon(1e-9));
    ReflectorSurface surface(lattice);
    surface.setHeights(std::vector<double>(lattice.pointCount(), 20.0));
    test::checkReflectorMesh(surface.mesh(), border, lattice.snapTolerance(), "snapped, mirrored");
  }
  // An asymmetric border keeps the paper's split.
  Lattice l(lShape(), 8, 8, CellSplit::MirroredY);
  CHECK_FALSE(tessellate(l).mirrored);
  CHECK(tessellate(l).triangles == tessellate(Lattice(lShape(), 8, 8)).triangles);
  // Doubling keeps the split.
  CHECK(Lattice(Border::rectangle(200, 100), 2, 4, CellSplit::MirroredY).withResolution(4, 8).cellSplit() == CellSplit::MirroredY);
}
