#include "geometry/heights_csv.h"

#include <doctest/doctest.h>

#include "core/error.h"
#include "test_support.h"

using namespace reflector;

TEST_CASE("heights CSV round trip, fixed points as '-'") {
  Lattice lattice(Border::polygon({{-100, -50}, {100, -50}, {100, 0}, {0, 0}, {0, 50}, {-100, 50}}), 4, 4);
  std::vector<double> heights(lattice.pointCount(), 0.0);
  for (std::size_t i : lattice.freeIndices()) heights[i] = 10.0 + 0.1 * static_cast<double>(i) + 1e-13;
  std::string text = heightsCsvText(lattice, heights);
  CHECK(text.rfind("# reflector heights nx=4 ny=4 xmin=-100 xmax=100 ymin=-50 ymax=50\n", 0) == 0);
  HeightsGrid grid = parseHeightsCsv(text, "h.csv");
  CHECK(grid.nx == 4);
  CHECK(grid.ny == 4);
  CHECK(heightsOnLattice(grid, lattice) == heights);
  // Where each point is: the cells' centres.
  CHECK(text.find("# point (k, l) at the centre of its cell: x = xmin + (k + 0.5) (xmax - xmin) / nx") != std::string::npos);
  // Row 3 (largest y) has the notch: its two right points are '-'.
  CHECK(text.find("-,-\n") != std::string::npos);
}

TEST_CASE("a coarser CSV is resampled bilinearly: a plane stays a plane") {
  Lattice coarse(Border::rectangle(200, 100), 4, 4), fine(Border::rectangle(200, 100), 8, 8);
  auto plane = [](Vec2 p) { return 30.0 + 0.05 * p.x - 0.1 * p.y; };
  std::vector<double> heights(coarse.pointCount());
  for (std::size_t i = 0; i < heights.size(); ++i) heights[i] = plane(coarse.point(i));
  std::vector<double> resampled = heightsOnLattice(parseHeightsCsv(heightsCsvText(coarse, heights), "c.csv"), fine);
  for (std::size_t i = 0; i < fine.pointCount(); ++i) {
    Vec2 p = fine.point(i);
    // Inside the coarse points' hull bilinear is exact for planes; outside it is clamped.
    if (std::abs(p.x) <= 75.0 && std::abs(p.y) <= 37.5) CHECK(resampled[i] == doctest::Approx(plane(p)).epsilon(1e-12));
  }
}

TEST_CASE("a coarser CSV is resampled bilinearly: x·y, which bilinear reproduces and a triangulation does not") {
  // Bilinear interpolation is exact for a + bx + cy + dxy inside the coarse points' hull; a
  // piecewise-linear one over triangles is exact for planes only (at the fine points, a quarter
  // of a coarse cell in, it is off by d·Δx·Δy/16 = 0.01 · 50 · 25/16 = 0.78 mm).
  Lattice coarse(Border::rectangle(200, 100), 4, 4), fine(Border::rectangle(200, 100), 8, 8);
  auto saddle = [](Vec2 p) { return 30.0 + 0.01 * p.x * p.y; };
  std::vector<double> heights(coarse.pointCount());
  for (std::size_t i = 0; i < heights.size(); ++i) heights[i] = saddle(coarse.point(i));
  std::vector<double> resampled = heightsOnLattice(parseHeightsCsv(heightsCsvText(coarse, heights), "c.csv"), fine);
  int inside = 0;
  for (std::size_t i = 0; i < fine.pointCount(); ++i) {
    const Vec2 p = fine.point(i);
    if (std::abs(p.x) > 75.0 || std::abs(p.y) > 37.5) continue;  // outside the hull it is clamped
    ++inside;
    // 1e-12: the CSV writes 17 significant digits; only the weights' rounding is left.
    CHECK(resampled[i] == doctest::Approx(saddle(p)).epsilon(1e-12));
  }
  CHECK(inside == 36);
}

TEST_CASE("resampled, a '-' counts as the border's height 0") {
  // The notched border of the round trip: coarse 4 x 4 points at x = -75, -25, 25, 75 and
  // y = -37.5 ... 37.5; the notch (x > 0, y > 0) makes (25, 12.5) a '-'. The fine point
  // (-12.5, 6.25) sits at u = 1.25, v = 1.75 between (-25, -12.5) and (25, 12.5): that '-' weighs
  // 0.25 * 0.75, so a surface at 40 mm resamples to 40 * (1 - 0.1875) there.
  auto notched = Border::polygon({{-100, -50}, {100, -50}, {100, 0}, {0, 0}, {0, 50}, {-100, 50}});
  Lattice coarse(notched, 4, 4), fine(notched, 8, 8);
  std::vector<double> heights(coarse.pointCount(), 0.0);
  for (std::size_t i : coarse.freeIndices()) heights[i] = 40.0;
  HeightsGrid grid = parseHeightsCsv(heightsCsvText(coarse, heights), "c.csv");
  REQUIRE_FALSE(grid.present[2 * 4 + 2]);
  std::vector<double> resampled = heightsOnLattice(grid, fine);
  long at = fine.indexAt({-12.5, 6.25});
  REQUIRE(at >= 0);
  REQUIRE(fine.isFree(static_cast<std::size_t>(at)));
  CHECK(resampled[static_cast<std::size_t>(at)] == doctest::Approx(32.5).epsilon(1e-12));
  // Every resampled height is finite and within the surface's range.
  for (std::size_t i : fine.freeIndices()) {
    CHECK(std::isfinite(resampled[i]));
    CHECK(resampled[i] >= 0.0);
    CHECK(resampled[i] <= 40.0 + 1e-12);
  }
}

TEST_CASE("malformed heights CSVs name the file and line") {
  CHECK_THROWS_WITH_AS(parseHeightsCsv("1,2\n", "h.csv"), doctest::Contains("h.csv:1"), InputError);
  CHECK_THROWS_WITH_AS(parseHeightsCsv("# reflector heights nx=2 ny=1 xmin=0 xmax=1 ymin=0\n1,2\n", "h.csv"),
                       doctest::Contains("ymax"), InputError);
  const std::string header = "# reflector heights nx=2 ny=2 xmin=0 xmax=1 ymin=0 ymax=1\n";
  CHECK_THROWS_WITH_AS(parseHeightsCsv(header + "1,2\n3\n", "h.csv"), doctest::Contains("h.csv:3"), InputError);
  CHECK_THROWS_WITH_AS(parseHeightsCsv(header + "1,2\n3,abc\n", "h.csv"), doctest::Contains("'abc'"), InputError);
  CHECK_THROWS_WITH_AS(parseHeightsCsv(header + "1,2\n", "h.csv"), doctest::Contains("expected ny = 2"), InputError);
  CHECK_THROWS_WITH_AS(parseHeightsCsv(header + "1,2\n3,4\n5,6\n", "h.csv"), doctest::Contains("h.csv:4"), InputError);
  CHECK(parseHeightsCsv(header + "1,-\n,4\n", "h.csv").present == std::vector<bool>{true, false, false, true});
}

TEST_CASE("a grid whose bounds are not the lattice's is warned about; the lattice's own is not") {
  Lattice lattice(Border::rectangle(200, 100), 4, 4);
  std::vector<double> heights(lattice.pointCount(), 10.0);
  HeightsGrid grid = parseHeightsCsv(heightsCsvText(lattice, heights), "h.csv");
  CHECK_FALSE(boundsMismatchWarning(grid, lattice, "h.csv"));
  CHECK_FALSE(boundsMismatchWarning(grid, Lattice(Border::rectangle(200, 100), 8, 16), "h.csv"));  // bounds, not counts
  grid.bounds.max.x += 1.0;
  const auto warning = boundsMismatchWarning(grid, lattice, "h.csv");
  REQUIRE(warning);
  CHECK(*warning == "h.csv: its header's bounds x -100..101, y -50..50 are not the border's (x -100..100, y -50..50): "
                    "resampled onto the border's lattice");
}

TEST_CASE("a file finer than the lattice it is read onto is warned about; the same or a coarser one is not") {
  const Lattice fine(Border::rectangle(200, 100), 4, 8);
  std::vector<double> heights(fine.pointCount(), 30.0);
  const HeightsGrid grid = parseHeightsCsv(heightsCsvText(fine, heights), "h.csv");
  CHECK_FALSE(finerLatticeWarning(grid, fine, "h.csv"));
  CHECK_FALSE(finerLatticeWarning(grid, Lattice(Border::rectangle(200, 100), 8, 16), "h.csv"));  // interpolated onto a finer one
  const auto warning = finerLatticeWarning(grid, Lattice(Border::rectangle(200, 100), 2, 4), "h.csv");
  REQUIRE(warning);
  CHECK(*warning == "h.csv: its 4 x 8 lattice is finer than the 2 x 4 one it is read onto: resampled, the finer detail lost "
                    "(to start from it as written, give the problem's grid nx 4 and ny 8)");
  CHECK(finerLatticeWarning(grid, Lattice(Border::rectangle(200, 100), 4, 4), "h.csv"));  // finer on one axis
  // Other bounds: boundsMismatchWarning's to say.
  CHECK_FALSE(finerLatticeWarning(grid, Lattice(Border::rectangle(100, 100), 2, 4), "h.csv"));
}

TEST_CASE("a '-' at a point inside the border is warned about with its line; the lattice's own '-' are not") {
  // The L-shape's notch points are '-' in its own file: no warning. A hand edit that puts '-'
  // at a free point made a 0 mm pit without a word.
  Lattice lattice(Border::polygon({{-100, -50}, {100, -50}, {100, 0}, {0, 0}, {0, 50}, {-100, 50}}), 4, 4);
  std::vector<double> heights(lattice.pointCount(), 0.0);
  for (std::size_t i : lattice.freeIndices()) heights[i] = 20.0;
  const std::string text = heightsCsvText(lattice, heights);
  CHECK_FALSE(dashAtFreePointWarning(parseHeightsCsv(text, "h.csv"), lattice, "h.csv"));
  // Line 4 is row 0 (smallest y, after the header and two comments): its second value made '-', and two of row 1 (line 5).
  std::string edited = text;
  const std::size_t row0 = edited.find("20,20,20,20\n");
  REQUIRE(row0 != std::string::npos);
  edited.replace(row0, 12, "20,-,20,20\n");
  const std::size_t row1 = edited.find("20,20,20,20\n", row0);
  REQUIRE(row1 != std::string::npos);
  edited.replace(row1, 12, "-,20,-,20\n");
  const HeightsGrid grid = parseHeightsCsv(edited, "h.csv");
  const auto warning = dashAtFreePointWarning(grid, lattice, "h.csv");
  REQUIRE(warning);
  CHECK(*warning ==
        "h.csv:4: value 2 has no height ('-' or empty) at a point inside the border (and 2 more): height 0 there, a pit in the reflector");
  // On another lattice the file is resampled ('-' as the border's 0): not this warning's case.
  CHECK_FALSE(dashAtFreePointWarning(grid, Lattice(lattice.border(), 8, 8), "h.csv"));
}

TEST_CASE("a heights CSV header needs whole nx, ny in [1, 4096], min < max and name=value fields") {
  // Each documented refusal of the header, with its message; a 1 x 1 grid is the smallest accepted.
  auto header = [](const std::string& fields) { return "# reflector heights " + fields + "\n"; };
  CHECK_THROWS_WITH_AS(parseHeightsCsv(header("nx=2.5 ny=1 xmin=0 xmax=1 ymin=0 ymax=1") + "1,2\n", "h.csv"),
                       doctest::Contains("whole numbers"), InputError);
  CHECK_THROWS_WITH_AS(parseHeightsCsv(header("nx=0 ny=1 xmin=0 xmax=1 ymin=0 ymax=1") + "\n", "h.csv"),
                       doctest::Contains("whole numbers"), InputError);
  CHECK_THROWS_WITH_AS(parseHeightsCsv(header("nx=1 ny=4097 xmin=0 xmax=1 ymin=0 ymax=1"), "h.csv"),
                       doctest::Contains("whole numbers"), InputError);
  CHECK_THROWS_WITH_AS(parseHeightsCsv(header("nx=1 ny=1 xmin=1 xmax=0 ymin=0 ymax=1") + "1\n", "h.csv"),
                       doctest::Contains("xmin < xmax"), InputError);
  CHECK_THROWS_WITH_AS(parseHeightsCsv(header("nx=1 ny=1 xmin=0 xmax=1 ymin=0 ymax=0") + "1\n", "h.csv"),
                       doctest::Contains("ymin < ymax"), InputError);
  CHECK_THROWS_WITH_AS(parseHeightsCsv(header("nx ny=1 xmin=0 xmax=1 ymin=0 ymax=1") + "1\n", "h.csv"),
                       doctest::Contains("unknown header field 'nx'"), InputError);
  CHECK(parseHeightsCsv(header("nx=1 ny=1 xmin=0 xmax=1 ymin=0 ymax=1") + "7\n", "h.csv").heights == std::vector<double>{7.0});
}

TEST_CASE("a heights CSV with a UTF-8 byte-order mark is read") {
  const HeightsGrid grid = parseHeightsCsv("\xEF\xBB\xBF# reflector heights nx=2 ny=1 xmin=-1 xmax=1 ymin=-1 ymax=1\n3,4\n", "h.csv");
  CHECK(grid.heights == std::vector<double>{3.0, 4.0});
}
