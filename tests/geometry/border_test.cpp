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

TEST_CASE("clockwise polygons are reversed, duplicates and a closing point dropped") {
  Border border = Border::polygon({{0, 0}, {0, 10}, {0, 10}, {10, 10}, {10, 0}, {0, 0}});
  CHECK(border.size() == 4);
  CHECK(border.area() == doctest::Approx(100.0));
  CHECK(signedArea(border.points()) > 0.0);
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
}
