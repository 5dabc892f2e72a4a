#include "geometry/border.h"

#include <doctest/doctest.h>

#include <string>

#include "core/error.h"

using namespace reflector;

namespace {
std::string refusal(std::vector<Vec2> points) {
  try {
    Border::polygon(std::move(points));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("rectangle, circle and ellipse borders have their closed-form areas") {
  Border rectangle = Border::rectangle(200, 100);
  CHECK(rectangle.area() == doctest::Approx(20000.0));
  CHECK(rectangle.perimeter() == doctest::Approx(600.0));
  CHECK(rectangle.bounds().min.x == -100.0);
  CHECK(rectangle.bounds().max.y == 50.0);
  // A regular n-gon inscribed in radius r has area n r² sin(2π/n) / 2.
  Border circle = Border::circle(100, 64);
  CHECK(circle.area() == doctest::Approx(0.5 * 64 * 1e4 * std::sin(2 * kPi / 64)).epsilon(1e-12));
  CHECK(circle.kind() == BorderKind::Circle);
  Border ellipse = Border::ellipse(120, 60, 72);
  CHECK(ellipse.area() == doctest::Approx(0.5 * 72 * 120 * 60 * std::sin(2 * kPi / 72)).epsilon(1e-12));
}

TEST_CASE("circle and ellipse points mirror exactly, and those on the axes lie on them exactly") {
  // (cos and sin alone put the point at 180 deg at y = 1.2e-14 and made mirror images differ
  // in their last digits; helper-83.)
  for (int segments : {96, 72, 30, 7, 3}) {
    CAPTURE(segments);
    const Border ellipse = Border::ellipse(150, 80, segments);
    const std::vector<Vec2>& p = ellipse.points();
    REQUIRE(p.size() == static_cast<std::size_t>(segments));
    const std::size_t n = p.size();
    CHECK(p[0].x == 150.0);
    CHECK(p[0].y == 0.0);
    for (std::size_t k = 1; k < n; ++k) {
      CHECK(p[n - k].x == p[k].x);  // about the x axis
      CHECK(p[n - k].y == -p[k].y);
      if (n % 2 == 0) {
        CHECK(p[(n / 2 + n - k) % n].x == -p[k].x);  // about the y axis
        CHECK(p[(n / 2 + n - k) % n].y == p[k].y);
      }
      // Still on the ellipse, at its angle.
      const double angle = 2.0 * kPi * static_cast<double>(k) / static_cast<double>(n);
      CHECK(p[k].x == doctest::Approx(150.0 * std::cos(angle)).epsilon(1e-14).scale(150.0));
      CHECK(p[k].y == doctest::Approx(80.0 * std::sin(angle)).epsilon(1e-14).scale(80.0));
    }
    if (n % 2 == 0) CHECK(p[n / 2].y == 0.0);
    if (n % 4 == 0) {
      CHECK(p[n / 4].x == 0.0);
      CHECK(p[n / 4].y == 80.0);
    }
  }
  // About the diagonal, on a circle with a multiple of 4 segments.
  const Border circle = Border::circle(80, 96);
  for (std::size_t k = 0; k <= 24; ++k) {
    CHECK(circle.points()[24 - k].x == circle.points()[k].y);
    CHECK(circle.points()[24 - k].y == circle.points()[k].x);
  }
}

TEST_CASE("clockwise polygons are reversed, duplicates and a closing point dropped") {
  Border border = Border::polygon({{0, 0}, {0, 10}, {0, 10}, {10, 10}, {10, 0}, {0, 0}});
  CHECK(border.size() == 4);
  CHECK(border.area() == doctest::Approx(100.0));
  CHECK(signedArea(border.points()) > 0.0);
}

TEST_CASE("signedArea keeps a small polygon's area far from the origin") {
  // (Summed over absolute coordinates a 0.001 mm square at (5000, 5000) read 1.0021e-6 mm².)
  const std::vector<Vec2> square = {{5000, 5000}, {5000.001, 5000}, {5000.001, 5000.001}, {5000, 5000.001}};
  CHECK(signedArea(square) == doctest::Approx(1e-6).epsilon(1e-9));
  CHECK(signedArea({square.rbegin(), square.rend()}) == doctest::Approx(-1e-6).epsilon(1e-9));
  CHECK(signedArea({{0, 0}, {1, 1}}) == 0.0);
  CHECK(signedArea({{0, 0}, {4, 0}, {4, 3}}) == 6.0);
}

TEST_CASE("contains and distance") {
  Border l = Border::polygon({{-100, -50}, {100, -50}, {100, 0}, {0, 0}, {0, 50}, {-100, 50}});
  CHECK(l.contains({-50, 25}));
  CHECK(l.contains({50, -25}));
  CHECK_FALSE(l.contains({50, 25}));  // the notch
  CHECK(l.distance({50, 25}) == doctest::Approx(25.0));
  CHECK(l.distance({-50, 0}) == doctest::Approx(50.0));
}

TEST_CASE("bad borders are refused with a message saying why") {
  CHECK(refusal({{0, 0}, {1, 1}}).find("at least 3 distinct points, got 2") != std::string::npos);
  CHECK(refusal({{0, 0}, {1, 1}, {1, 1}, {0, 0}}).find("at least 3 distinct points") != std::string::npos);
  CHECK(refusal({{0, 0}, {1, 1}, {2, 2}}).find("zero area") != std::string::npos);
  // A bow tie crosses itself; a symmetric one (its halves' areas cancel) too, not "collinear".
  CHECK(refusal({{0, 0}, {10, 10}, {10, 0}, {0, 5}}).find("self-intersecting") != std::string::npos);
  CHECK(refusal({{-100, -50}, {100, 50}, {100, -50}, {-100, 50}}).find("self-intersecting: edge 0") != std::string::npos);
  // A vertex touching another edge.
  CHECK(refusal({{0, 0}, {10, 0}, {10, 10}, {5, 0}, {0, 10}}).find("self-intersecting") != std::string::npos);
  // An edge folding back over its predecessor.
  CHECK(refusal({{0, 0}, {10, 0}, {5, 0}, {5, 5}}).find("self-intersecting") != std::string::npos);
  CHECK(refusal({{0, 0}, {10, 0}, {std::nan(""), 5}}).find("non-finite") != std::string::npos);
  CHECK_THROWS_AS(Border::rectangle(0, 10), InputError);
  CHECK_THROWS_AS(Border::circle(10, 2), InputError);
  CHECK(refusal({{0, 0}, {10, 0}, {10, 10}, {0, 10}}).empty());
  // A point passed twice is named as such (four corners listed twice over were "edge 0 ... meets
  // edge 3", two edges meeting at their shared corner; helper-72), the first repeat in order.
  CHECK(refusal({{0, 0}, {10, 0}, {10, 10}, {0, 10}, {0, 0}, {10, 0}, {10, 10}, {0, 10}, {5, -1}}) ==
        "is self-intersecting: point 4 (0, 0) repeats point 0 (a simple polygon passes each point once)");
  // A closing point a rounding off the first, and a point repeated to within a nanometre in a
  // metre, are duplicates (9e-14 mm off: "edge 0 ... meets edge 3"; helper-74).
  CHECK(refusal({{-50, -50}, {50, -50}, {50, 50}, {-50, 50}, {-50.000000000000036, -49.99999999999991}}).empty());
  CHECK(Border::polygon({{-50, -50}, {50, -50}, {50, 50}, {50, 50 + 1e-8}, {-50, 50}, {-50, -50 + 1e-13}}).size() == 4);
  // Points 1e-7 apart are told apart in a message (both were "(-50, -50)").
  CHECK(refusal({{-50, -50}, {50, -50}, {-50, -50.0000001}, {50, 50}}).find("-50.0000001") != std::string::npos);
}

TEST_CASE("a dense simple border is simple: short edges along one line do not cross") {
  // helper-72: a 50 000-point ellipse was refused, "edge 0 (90, 0)-(90, 0.00565487) meets edge 3
  // (90, 0.0169646)-(90, 0.0226195)", its ends within the tolerance of each other's line.
  for (int count : {50000, 100000}) {
    CAPTURE(count);
    std::vector<Vec2> points;
    for (int k = 0; k < count; ++k) {
      const double t = 2.0 * kPi * k / count;
      points.push_back({90.0 * std::cos(t), 45.0 * std::sin(t)});
    }
    CHECK(refusal(points).empty());
    // A crossing among them is still found: the first point moved over the far side.
    std::vector<Vec2> crossed = points;
    crossed[0] = {-95.0, 0.0};
    CHECK(refusal(crossed).find("self-intersecting") != std::string::npos);
  }
  // Crossings the cross product's tolerance hid (helper-73; the test before this one refused them
  // and the exact end-on-segment test let them pass): a long edge through a 4e-5 mm edge, and a
  // vertex 1e-13 mm past a vertical edge; 1e-13 mm short of it is a touch (within a nanometre).
  CHECK(refusal({{-50, -50}, {50, -50}, {50, 0}, {-0.0002, 0}, {-20, 50}, {50, 1}, {0, 2e-5}, {0, -2e-5}, {-30, -40}})
            .find("self-intersecting") != std::string::npos);
  CHECK(refusal({{0, 0}, {100, 0}, {100, 40}, {-1e-13, 50}, {100, 60}, {100, 100}, {0, 100}}).find("self-intersecting") !=
        std::string::npos);
  CHECK(refusal({{0, 0}, {100, 0}, {100, 40}, {1e-13, 50}, {100, 60}, {100, 100}, {0, 100}}).find("self-intersecting") !=
        std::string::npos);
  // A 45 degree comb (long diagonal edges crowd every grid cell): every pair tested instead, as
  // fast as before (124 s and 1.6 GB with the grid alone; the test is its outcome, not its time).
  std::vector<Vec2> comb;
  const int teeth = 2000;
  for (int k = 0; k < teeth; ++k) {
    comb.push_back({2.0 * k, 0.0});
    comb.push_back({2.0 * k + 100.0, 100.0});
  }
  comb.push_back({2.0 * teeth + 100.0, -10.0});
  comb.push_back({-10.0, -10.0});
  CHECK(refusal(comb).empty());  // (a saw-tooth: simple)
  comb[2001] = {-1.0, 50.0};     // a tooth's tip pulled back across the others
  CHECK(refusal(comb).find("self-intersecting") != std::string::npos);
  // Segments along one line that do not meet, and ones that do (an end on the other).
  CHECK(refusal({{0, 0}, {1, 0}, {3, 0}, {3, 1}, {2, 0.5}, {0, 1}}).empty());
  CHECK(refusal({{0, 0}, {2, 0}, {3, 1}, {1, 0}, {0, 2}}).find("self-intersecting") != std::string::npos);
}

TEST_CASE("points flat to the tolerance are dropped, every one within it of what is kept") {
  // A square with a midpoint on each side and one 1e-9 off a side: the corners stay, from the
  // leftmost-lowest one.
  const std::vector<Vec2> square{{10, 0}, {10, 5}, {10, 10}, {5, 10 + 1e-9}, {0, 10}, {0, 0}, {5, 0}};
  const std::vector<Vec2> kept = dropNearlyCollinear(square, 1e-6);
  REQUIRE(kept.size() == 4);
  CHECK(kept[0] == Vec2(0, 0));
  CHECK(kept[1] == Vec2(10, 0));
  CHECK(kept[2] == Vec2(10, 10));
  CHECK(kept[3] == Vec2(0, 10));
  // Below the offset, that point stays.
  CHECK(dropNearlyCollinear(square, 1e-10).size() == 5);
  // A dense ellipse: far fewer points, each dropped one within the tolerance of the polygon kept.
  std::vector<Vec2> ellipse;
  for (int k = 0; k < 100000; ++k) {
    const double t = 2.0 * kPi * k / 100000;
    ellipse.push_back({90.0 * std::cos(t), 45.0 * std::sin(t)});
  }
  const double tolerance = 1.8e-5;
  const std::vector<Vec2> fewer = dropNearlyCollinear(ellipse, tolerance);
  CHECK(fewer.size() < 10000);
  CHECK(fewer.size() > 1000);
  const Border border = Border::polygon(fewer);
  double worst = 0.0;
  for (std::size_t k = 0; k < ellipse.size(); k += 7) worst = std::max(worst, border.distance(ellipse[k]));
  CHECK(worst <= tolerance * (1.0 + 1e-9));
  CHECK(worst > 0.5 * tolerance);  // (the tolerance is used, not a tenth of it)
  // A triangle is left as it is.
  CHECK(dropNearlyCollinear({{0, 0}, {1, 0}, {0, 1}}, 10.0).size() == 3);
}
