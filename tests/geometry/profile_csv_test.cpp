#include "geometry/profile_csv.h"

#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>

#include "core/error.h"
#include "test_support.h"

using namespace reflector;

namespace {

// A saw-tooth paraboloid's knots on a rotational map: the kind of profile a shop is handed.
std::vector<double> toothedKnots(const ParameterMap& map) {
  std::vector<double> knots;
  for (std::size_t k = 0; k < map.knotRadii().size(); ++k) {
    const double r = map.knotRadii()[k];
    knots.push_back(std::max(0.0, 50.0 - r * r / 160.0) + (k % 2 == 0 ? 2.0 : -1.5));
  }
  return knots;
}

}  // namespace

TEST_CASE("a rotational design's profile reads back onto its lattice as the design's heights") {
  Lattice lattice(Border::circle(80, 64), 16, 16);
  ParameterMap map(lattice, SymmetryKind::Rotational, Vec2(0.0));
  const std::vector<double> heights = map.heightsFromParameters(toothedKnots(map));
  ProfileTable profile = profileOfDesign(map, lattice, heights);
  // The axis row, the knots and the rim.
  REQUIRE(profile.radiusMm.size() == map.knotRadii().size() + 2);
  CHECK(profile.radiusMm.front() == 0.0);
  CHECK(profile.heightMm[0] == doctest::Approx(profile.heightMm[1]).epsilon(1e-12));
  CHECK(profile.radiusMm.back() == doctest::Approx(80.0).epsilon(1e-12));
  CHECK(profile.heightMm.back() == 0.0);

  const std::string text = profileCsvText(profile);
  CHECK(text.rfind("# reflector profile axis_x=0 axis_y=0 nx=16 ny=16\n", 0) == 0);
  CHECK(isProfileCsvText(text));
  ProfileTable read = parseProfileCsv(text, "profile.csv");
  CHECK(read.nx == 16);
  CHECK(read.ny == 16);
  REQUIRE(read.radiusMm.size() == profile.radiusMm.size());
  for (std::size_t k = 0; k < read.radiusMm.size(); ++k) {
    CHECK(std::abs(read.radiusMm[k] - profile.radiusMm[k]) <= 5e-7);
    CHECK(std::abs(read.heightMm[k] - profile.heightMm[k]) <= 5e-7);
  }
  CHECK(read.radiusMm.back() == 80.0);  // "80", not 80.000000000000014
  const std::vector<double> back = heightsOnLattice(read, lattice);
  double worst = 0.0;
  for (std::size_t i = 0; i < lattice.pointCount(); ++i) worst = std::max(worst, std::abs(back[i] - heights[i]));
  CHECK(worst < 1e-6);  // (written to the nanometre)
}

TEST_CASE("on a finer lattice a profile is read at each point's radius about its axis") {
  // Off-centre axis: the lamp at (5, -3).
  Lattice coarse(Border::circle(80, 64), 8, 8), fine(Border::circle(80, 64), 32, 32);
  ParameterMap map(coarse, SymmetryKind::Rotational, Vec2(5.0, -3.0));
  const std::vector<double> heights = map.heightsFromParameters(toothedKnots(map));
  ProfileTable profile = profileOfDesign(map, coarse, heights);
  CHECK(profile.axis.x == 5.0);
  // Not every border vertex is one distance from (5, -3): no rim row.
  CHECK(profile.radiusMm.back() == doctest::Approx(map.knotRadii().back()).epsilon(1e-12));
  ProfileTable read = parseProfileCsv(profileCsvText(profile), "p.csv");
  const std::vector<double> onFine = heightsOnLattice(read, fine);
  std::size_t between = 0;
  for (std::size_t i : fine.freeIndices()) {
    const double r = glm::length(fine.point(i) - Vec2(5.0, -3.0));
    // Linear between the knots: find the pair and interpolate by hand.
    const auto& radii = map.knotRadii();
    const std::vector<double> knots = map.parametersFromHeights(heights);
    double expected = knots.front();
    if (r >= radii.back()) expected = knots.back();
    for (std::size_t k = 0; k + 1 < radii.size(); ++k) {
      if (r >= radii[k] && r <= radii[k + 1]) {
        expected = knots[k] + (knots[k + 1] - knots[k]) * (r - radii[k]) / (radii[k + 1] - radii[k]);
        ++between;
      }
    }
    CHECK(std::abs(onFine[i] - expected) <= 1e-6);
  }
  CHECK(between > fine.freeIndices().size() / 2);
  for (std::size_t i = 0; i < fine.pointCount(); ++i) {
    if (!fine.isFree(i)) CHECK(onFine[i] == 0.0);
  }
}

TEST_CASE("a knot at the case or at 0 is written as exactly that") {
  // The knots' least-squares fit leaves ~1e-8 mm: a knot at the case read 40.000000000437,
  // one at 0 3.9e-08 (and simulate called such heights outside the case).
  Lattice lattice(Border::circle(50, 64), 8, 8);
  ParameterMap map(lattice, SymmetryKind::Rotational, Vec2(0.0));
  std::vector<double> knots(map.knotRadii().size(), 0.0);
  knots[0] = knots[1] = 40.0;
  knots[2] = 31.25;
  const ProfileTable table = profileOfDesign(map, lattice, map.heightsFromParameters(knots));
  // The table itself, before the writer's rounding: within the heights' range.
  for (double h : table.heightMm) {
    CHECK(h >= 0.0);
    CHECK(h <= 40.0);
  }
  const std::string text = profileCsvText(table);
  INFO(text);
  CHECK(text.find("\n0,40\n") != std::string::npos);
  CHECK(text.find(",31.25\n") != std::string::npos);
  CHECK(text.find("\n50,0\n") != std::string::npos);
  const ProfileTable read = parseProfileCsv(text, "p.csv");
  for (double h : read.heightMm) {
    CHECK(h >= 0.0);
    CHECK(h <= 40.0);
  }
}

TEST_CASE("heights that do not follow the knots are written at every radius, exactly; a square has no rim row") {
  // The paper's wrapper interpolates between its vertices (Akima), the slope limit lowers single
  // radii: such heights are rotational but not linear between the knots. Written as knots they
  // came back 0.25 mm off on a square border; and the square's corner radius was written as a rim.
  Lattice lattice(Border::rectangle(160, 160), 16, 16);
  ParameterMap map(lattice, SymmetryKind::Rotational, Vec2(0.0));
  std::vector<double> heights(lattice.pointCount(), 0.0);
  for (std::size_t i : lattice.freeIndices()) {
    const double r = glm::length(lattice.point(i));
    heights[i] = 40.0 - r * r / 400.0 + 3.0 * std::sin(r);
  }
  const ProfileTable profile = profileOfDesign(map, lattice, heights);
  CHECK(profile.radiusMm.size() > map.knotRadii().size() + 2);
  CHECK_FALSE(profile.rim);
  const std::string text = profileCsvText(profile);
  CHECK(text.find("No rim row") != std::string::npos);
  const std::vector<double> back = heightsOnLattice(parseProfileCsv(text, "p.csv"), lattice);
  double worst = 0.0;
  for (std::size_t i = 0; i < lattice.pointCount(); ++i) worst = std::max(worst, std::abs(back[i] - heights[i]));
  CHECK(worst < 5e-6);  // (radii and heights to the nanometre, slopes up to 3)
  // The same border's heights on the knots stay knots, and still no rim row.
  const ProfileTable knots = profileOfDesign(map, lattice, map.heightsFromParameters(std::vector<double>(map.knotRadii().size(), 20.0)));
  CHECK(knots.radiusMm.size() == map.knotRadii().size() + 1);
  CHECK(knots.radiusMm.back() == doctest::Approx(map.knotRadii().back()));
}

TEST_CASE("a profile or heights CSV from a spreadsheet's UTF-8 export (a byte-order mark) is read") {
  const std::string bom = "\xEF\xBB\xBF";
  ProfileTable profile = parseProfileCsv(bom + "# reflector profile axis_x=0 axis_y=0 nx=4 ny=4\r\n0,10\r\n5,0\r\n", "p.csv");
  CHECK(profile.heightMm == std::vector<double>{10.0, 0.0});
  CHECK(isProfileCsvText(bom + "# reflector profile axis_x=0"));
}

TEST_CASE("profileHeight: linear between rows, the end rows' heights beyond them") {
  ProfileTable profile;
  profile.radiusMm = {0.0, 10.0, 30.0};
  profile.heightMm = {40.0, 30.0, 0.0};
  CHECK(profileHeight(profile, 5.0) == doctest::Approx(35.0));
  CHECK(profileHeight(profile, 20.0) == doctest::Approx(15.0));
  CHECK(profileHeight(profile, 31.0) == 0.0);
  CHECK(profileHeight(profile, 10.0) == doctest::Approx(30.0));
}

TEST_CASE("only a rotational map has a profile") {
  Lattice lattice(Border::rectangle(200, 100), 4, 4);
  ParameterMap map(lattice, SymmetryKind::Biaxial);
  CHECK_THROWS_AS(profileOfDesign(map, lattice, std::vector<double>(lattice.pointCount(), 1.0)), std::invalid_argument);
}

TEST_CASE("a malformed profile CSV is refused with its file and line") {
  const std::string header = "# reflector profile axis_x=0 axis_y=0 nx=16 ny=16\n";
  auto message = [](const std::string& text) {
    try {
      parseProfileCsv(text, "p.csv");
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("(accepted)");
  };
  CHECK(message("radius_mm,height_mm\n0,1\n").find("p.csv:1: expected '# reflector profile") == 0);
  CHECK(message("# reflector profile axis_x=0 nx=16 ny=16\n0,1\n") == "p.csv:1: header misses axis_y=");
  CHECK(message("# reflector profile axis_x=0 axis_y=0 nx=16 ny=1.5\n0,1\n").find("p.csv:1: nx and ny") == 0);
  CHECK(message("# reflector profile axis_x=0 axis_y=0 nx=16 ny=16 rim=3\n0,1\n").find("p.csv:1: unknown header field") == 0);
  CHECK(message(header + "radius_mm,height_mm\n0,40\n10,30\n10,20\n").find("p.csv:5: radius 10 mm does not ascend") == 0);
  CHECK(message(header + "-1,40\n").find("p.csv:2: radius -1 mm is negative") == 0);
  CHECK(message(header + "0,40,3\n").find("p.csv:2: expected two values") == 0);
  CHECK(message(header + "0,forty\n").find("p.csv:2: radius and height must be finite") == 0);
  CHECK(message(header + "0,1e300\n").find("p.csv:2: height 1") == 0);
  CHECK(message(header + "0,1e300\n").find("mm lies beyond 10000 mm") != std::string::npos);
  CHECK(message(header + "0,1\n1e300,0\n") == "p.csv:3: radius 1e+300 mm lies beyond 10000 mm");
  CHECK(message("# reflector profile axis_x=1e300 axis_y=0 nx=16 ny=16\n0,1\n") == "p.csv:1: axis_x lies beyond 10000 mm of 0");
  CHECK(message("# reflector profileaxis_x=0 axis_y=0 nx=16 ny=16\n0,1\n").find("p.csv:1: expected '# reflector profile") == 0);
  CHECK(message(header + "0,40\n10.1,30\n10.1,20\n") == "p.csv:4: radius 10.1 mm does not ascend (the row before: 10.1 mm)");
  CHECK(message("# reflector profile axis_x=0 axis_y=0 nx=16 ny=16 axis_x=5\n0,1\n") == "p.csv:1: header field axis_x is given twice");
  CHECK(message(header + "# nothing\n") == "p.csv: has no radius,height rows");
  CHECK(message(std::string("# reflector profile\0\0\0", 22)).find("is binary") != std::string::npos);
  // Comments and blank lines anywhere; the column line is optional.
  ProfileTable ok = parseProfileCsv(header + "\n# a note\n0, 40\n  20 ,10\n", "p.csv");
  CHECK(ok.radiusMm == std::vector<double>{0.0, 20.0});
  CHECK(ok.lines == std::vector<int>{4, 5});
}
