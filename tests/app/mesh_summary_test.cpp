#include "app/mesh_summary.h"

#include <doctest/doctest.h>

#include <cmath>

#include "core/file_io.h"
#include "core/math.h"
#include "geometry/mesh_io.h"
#include "test_support.h"

using namespace reflector;

namespace {

// A cone of n fan triangles about the apex (0, 0, height) over the circle of radius r at z = 0.
TriangleMesh cone(int n, double r, double height) {
  std::vector<Vec3> positions{Vec3(0.0, 0.0, height)};
  std::vector<std::array<unsigned, 3>> triangles;
  for (int k = 0; k < n; ++k) {
    const double angle = 2.0 * kPi * k / n;
    positions.emplace_back(r * std::cos(angle), r * std::sin(angle), 0.0);
    triangles.push_back({0u, static_cast<unsigned>(1 + k), static_cast<unsigned>(1 + (k + 1) % n)});
  }
  return TriangleMesh::fromArrays(positions, triangles);
}

}  // namespace

TEST_CASE("the mesh summary's slopes are a cone's facets' and a flat plate's 0") {
  // Each fan face is a plane through the apex and a chord at distance r cos(π / n) from the axis.
  const int n = 12;
  const double r = 80.0, height = 40.0;
  const double facet = degrees(std::atan(height / (r * std::cos(kPi / n))));
  const auto summary = meshSummaryJson("cone", cone(n, r, height));
  CHECK(summary["slope_deg"]["max"].get<double>() == doctest::Approx(facet).epsilon(1e-12));
  CHECK(summary["slope_deg"]["area_mean"].get<double>() == doctest::Approx(facet).epsilon(1e-12));
  CHECK(summary["steep_area_share"]["over_60_deg"].get<double>() == 0.0);

  const auto flat = meshSummaryJson("plate", cone(n, r, 0.0));
  CHECK(flat["slope_deg"]["max"].get<double>() == 0.0);
  CHECK(flat["slope_deg"]["area_mean"].get<double>() == 0.0);

  // Steeper than 80° (atan(12) = 85.2° at the chord): every face counts in both shares.
  const auto steep = meshSummaryJson("spike", cone(n, 10.0, 120.0));
  CHECK(steep["slope_deg"]["max"].get<double>() > 80.0);
  CHECK(steep["steep_area_share"]["over_60_deg"].get<double>() == doctest::Approx(1.0));
  CHECK(steep["steep_area_share"]["over_80_deg"].get<double>() == doctest::Approx(1.0));
  CHECK(meshSummaryText(steep).find("100 % of the area steeper than 60°") != std::string::npos);

  // A face at a 60° limit written as floats reads a hair above it and is not counted; 0.1° above is.
  auto coneAt = [&](double deg) { return cone(n, r, r * std::cos(kPi / n) * std::tan(radians(deg))); };
  CHECK(meshSummaryJson("at", coneAt(60.005))["steep_area_share"]["over_60_deg"].get<double>() == 0.0);
  CHECK(meshSummaryJson("above", coneAt(60.1))["steep_area_share"]["over_60_deg"].get<double>() == doctest::Approx(1.0));
}

TEST_CASE("the area-weighted slope and the steep shares weigh each face by its area") {
  // Two faces of 50 mm² each: one flat, one a wall tilted 75° from the horizontal.
  const double tilt = radians(75.0), depth = 10.0, width = 10.0;
  std::vector<Vec3> positions{Vec3(0, 0, 0), Vec3(10, 0, 0), Vec3(0, 10, 0),
                              Vec3(20, 0, 0), Vec3(20, width, 0),
                              Vec3(20 + depth * std::cos(tilt), 0, depth * std::sin(tilt))};
  std::vector<std::array<unsigned, 3>> triangles{{0, 1, 2}, {3, 4, 5}};
  const TriangleMesh mesh = TriangleMesh::fromArrays(positions, triangles);
  const auto summary = meshSummaryJson("two faces", mesh);
  const double flatArea = 50.0, wallArea = 0.5 * width * depth;
  CHECK(summary["slope_deg"]["max"].get<double>() == doctest::Approx(75.0).epsilon(1e-12));
  CHECK(summary["slope_deg"]["area_mean"].get<double>() ==
        doctest::Approx(75.0 * wallArea / (flatArea + wallArea)).epsilon(1e-12));
  CHECK(summary["steep_area_share"]["over_60_deg"].get<double>() ==
        doctest::Approx(wallArea / (flatArea + wallArea)).epsilon(1e-12));
  CHECK(summary["steep_area_share"]["over_80_deg"].get<double>() == 0.0);
}

TEST_CASE("the mesh summary of a file with a flipped face is the file's: its vertices, one boundary loop, not oriented") {
  auto dir = test::freshTempDir("mesh-summary-flipped");
  // A 2 × 2 grid of quads on [0, 2]², its centre raised, the first face flipped (OpenMesh splits
  // its vertices: the summary read 12 vertices, 3 boundary loops and "NOT manifold").
  writeFileAtomic(dir / "flipped.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 1\nv 2 1 0\nv 0 2 0\nv 1 2 0\nv 2 2 0\n"
                                       "f 1 5 2\nf 1 5 4\nf 2 3 6\nf 2 6 5\nf 4 5 8\nf 4 8 7\nf 5 6 9\nf 5 9 8\n");
  std::size_t fileVertices = 0;
  const TriangleMesh mesh = readMesh(dir / "flipped.obj", nullptr, &fileVertices);
  const auto summary = meshSummaryJson("flipped.obj", mesh, 0.5, fileVertices);
  CHECK(summary["vertices"].get<std::size_t>() == 9);
  CHECK(summary["free_vertices"].get<std::size_t>() == 1);
  CHECK(summary["boundary"]["loops"].get<std::size_t>() == 1);
  CHECK(summary["boundary"]["open_chains"].get<std::size_t>() == 0);
  CHECK(summary["boundary"]["length_mm"].get<double>() == doctest::Approx(8.0));
  CHECK(summary["manifold"].get<bool>());
  CHECK_FALSE(summary["oriented"].get<bool>());
  CHECK(summary["constraints"]["above_case"].get<std::size_t>() == 1);  // the centre, once (not its copy too)
  CHECK(meshSummaryText(summary).find("manifold, NOT consistently oriented") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("the mesh summary's worst excess follows the heights outside the case, not the border") {
  // A cone 40 mm high in a 30 mm case: its apex 10 mm above, its border on z = 0.
  const auto summary = meshSummaryJson("cone", cone(12, 80.0, 40.0), 30.0);
  CHECK(summary["constraints"]["above_case"] == 1);
  CHECK(summary["constraints"]["boundary_off_plane"] == 0);
  CHECK(summary["constraints"]["worst_excess_mm"].get<double>() == doctest::Approx(10.0));
  const std::string text = meshSummaryText(summary);
  CAPTURE(text);
  CHECK(text.find("1 above the case height 30 mm (worst by 10 mm), 0 boundary vertices off z = 0\n") != std::string::npos);
}
