#include "trace/scene.h"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/error.h"
#include "trace/test_meshes.h"

using namespace reflector;

namespace {
constexpr double kInfinity = std::numeric_limits<double>::infinity();
}

TEST_CASE("Scene: a ray hits a downward-facing plane at the right distance with the front normal") {
  Scene scene(test::horizontalPlane(50.0, 30.0, 5));
  SurfaceHit hit;
  Vec3 direction = glm::normalize(Vec3(0.3, -0.2, 1.0));
  REQUIRE(scene.intersect(Vec3(1, 2, 0), direction, 0.0, kInfinity, hit));
  CHECK(hit.distanceMm == doctest::Approx(30.0 / direction.z).epsilon(1e-5));
  CHECK(hit.geometricNormal.z == doctest::Approx(-1.0));
  CHECK(scene.extentMm() == doctest::Approx(50.0 * std::sqrt(2.0)));
  // Away from the plane, beyond its edge, or with a too-short tFar: no hit.
  CHECK_FALSE(scene.intersect(Vec3(0, 0, 0), Vec3(0, 0, -1), 0.0, kInfinity, hit));
  CHECK_FALSE(scene.intersect(Vec3(60, 0, 0), Vec3(0, 0, 1), 0.0, kInfinity, hit));
  CHECK_FALSE(scene.intersect(Vec3(0, 0, 0), Vec3(0, 0, 1), 0.0, 29.0, hit));
  // The occlusion query agrees: blocked only when the plane lies within (tNear, tFar).
  CHECK(scene.occluded(Vec3(1, 2, 0), direction, 0.0, kInfinity));
  CHECK(scene.occluded(Vec3(0, 0, 0), Vec3(0, 0, 1), 0.0, 31.0));
  CHECK_FALSE(scene.occluded(Vec3(0, 0, 0), Vec3(0, 0, 1), 0.0, 29.0));
  CHECK_FALSE(scene.occluded(Vec3(0, 0, 0), Vec3(0, 0, 1), 31.0, kInfinity));
  CHECK_FALSE(scene.occluded(Vec3(0, 0, 0), Vec3(0, 0, -1), 0.0, kInfinity));
  CHECK_FALSE(scene.occluded(Vec3(60, 0, 0), Vec3(0, 0, 1), 0.0, kInfinity));
}

TEST_CASE("Scene: updatePositions refits so rays see the moved surface") {
  TriangleMeshView mesh = test::horizontalPlane(50.0, 30.0, 9);
  Scene scene(mesh, SceneOptions{.dynamic = true});
  std::vector<float> moved = mesh.positions;
  for (std::size_t k = 2; k < moved.size(); k += 3) moved[k] = 12.5f;
  scene.updatePositions(moved);
  SurfaceHit hit;
  REQUIRE(scene.intersect(Vec3(3, -4, 0), Vec3(0, 0, 1), 0.0, kInfinity, hit));
  CHECK(hit.distanceMm == doctest::Approx(12.5));
  // Moving a single interior vertex down makes a dent a vertical ray through it sees.
  std::vector<float> dented = moved;
  const std::size_t centre = 4 * 9 + 4;  // vertex (4, 4) of the 9 × 9 lattice is at (0, 0)
  dented[3 * centre + 2] = 5.0f;
  scene.updatePositions(dented);
  REQUIRE(scene.intersect(Vec3(0, 0, 0), Vec3(0, 0, 1), 0.0, kInfinity, hit));
  CHECK(hit.distanceMm == doctest::Approx(5.0));
  CHECK_THROWS_AS(scene.updatePositions(std::vector<float>(6, 0.0f)), std::invalid_argument);
}

TEST_CASE("Scene: an empty mesh is never hit; a bad mesh is refused") {
  Scene empty(TriangleMeshView{});
  SurfaceHit hit;
  CHECK_FALSE(empty.intersect(Vec3(0), Vec3(0, 0, 1), 0.0, kInfinity, hit));
  TriangleMeshView bad = test::horizontalPlane(1.0, 1.0);
  bad.indices.back() = 99;
  CHECK_THROWS_AS(Scene{bad}, InputError);
  bad = test::horizontalPlane(1.0, 1.0);
  bad.positions[0] = std::nanf("");
  CHECK_THROWS_AS(Scene{bad}, InputError);
}
