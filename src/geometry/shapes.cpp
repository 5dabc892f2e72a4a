#include "geometry/shapes.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "geometry/heights_csv.h"
#include "geometry/mesh_io.h"

namespace reflector {

const char* shapeKindName(ShapeKind kind) {
  switch (kind) {
    case ShapeKind::Plane: return "plane";
    case ShapeKind::Paraboloid: return "paraboloid";
    case ShapeKind::Ellipsoid: return "ellipsoid";
    case ShapeKind::Sphere: return "sphere";
    case ShapeKind::Trough: return "trough";
    case ShapeKind::Heights: return "heights";
    case ShapeKind::Mesh: return "mesh";
  }
  return "plane";
}

std::string ShapeSpec::toString() const {
  char buffer[256];
  switch (kind) {
    case ShapeKind::Plane: std::snprintf(buffer, sizeof buffer, "plane at %.6g mm", heightMm); break;
    case ShapeKind::Paraboloid:
      std::snprintf(buffer, sizeof buffer, "paraboloid, focus (%.6g, %.6g, %.6g) mm, f = %.6g mm", focusMm.x, focusMm.y, focusMm.z,
                    focalLengthMm);
      break;
    case ShapeKind::Sphere:
      std::snprintf(buffer, sizeof buffer, "sphere, centre (%.6g, %.6g, %.6g) mm, R = %.6g mm", centreMm.x, centreMm.y, centreMm.z,
                    radiusMm);
      break;
    case ShapeKind::Ellipsoid:
      std::snprintf(buffer, sizeof buffer, "ellipsoid, centre (%.6g, %.6g, %.6g) mm, semi-axes (%.6g, %.6g, %.6g) mm", centreMm.x,
                    centreMm.y, centreMm.z, semiAxesMm.x, semiAxesMm.y, semiAxesMm.z);
      break;
    case ShapeKind::Trough:
      std::snprintf(buffer, sizeof buffer, "trough along %c, offset %.6g mm, axis at z = %.6g mm, R = %.6g mm", axis, offsetMm,
                    axisHeightMm, radiusMm);
      break;
    case ShapeKind::Heights:
    case ShapeKind::Mesh: std::snprintf(buffer, sizeof buffer, "%s from %s", shapeKindName(kind), file.string().c_str()); break;
  }
  return buffer;
}

double shapeHeight(const ShapeSpec& shape, Vec2 p) {
  switch (shape.kind) {
    case ShapeKind::Plane: return shape.heightMm;
    case ShapeKind::Paraboloid: {
      Vec2 d = p - Vec2(shape.focusMm);
      double f = shape.focalLengthMm;
      return shape.focusMm.z + f - glm::dot(d, d) / (4.0 * f);
    }
    case ShapeKind::Sphere: {
      Vec2 d = p - Vec2(shape.centreMm);
      double inside = shape.radiusMm * shape.radiusMm - glm::dot(d, d);
      return shape.centreMm.z + (inside > 0.0 ? std::sqrt(inside) : 0.0);
    }
    case ShapeKind::Ellipsoid: {
      Vec2 d = p - Vec2(shape.centreMm);
      double u = d.x / shape.semiAxesMm.x, v = d.y / shape.semiAxesMm.y;
      double inside = 1.0 - u * u - v * v;
      return shape.centreMm.z + (inside > 0.0 ? shape.semiAxesMm.z * std::sqrt(inside) : 0.0);
    }
    case ShapeKind::Trough: {
      double d = shape.axis == 'y' ? p.x - shape.offsetMm : p.y - shape.offsetMm;
      double inside = shape.radiusMm * shape.radiusMm - d * d;
      return shape.axisHeightMm + (inside > 0.0 ? std::sqrt(inside) : 0.0);
    }
    case ShapeKind::Heights:
    case ShapeKind::Mesh: break;
  }
  throw std::logic_error(std::string("shapeHeight: ") + shapeKindName(shape.kind) + " shapes are sampled, not evaluated");
}

std::vector<double> meshHeightsAt(const TriangleMesh& mesh, const std::vector<Vec2>& points) {
  std::vector<double> heights(points.size(), std::numeric_limits<double>::quiet_NaN());
  if (mesh.faceCount() == 0 || points.empty()) return heights;
  // Bucket the triangles into a uniform grid over the mesh's plan.
  Bounds3 bounds = mesh.bounds();
  const auto cells = static_cast<int>(std::clamp(std::sqrt(static_cast<double>(mesh.faceCount())), 1.0, 1024.0));
  const double width = std::max(bounds.max.x - bounds.min.x, 1e-12), depth = std::max(bounds.max.y - bounds.min.y, 1e-12);
  auto cellX = [&](double x) { return std::clamp(static_cast<int>((x - bounds.min.x) / width * cells), 0, cells - 1); };
  auto cellY = [&](double y) { return std::clamp(static_cast<int>((y - bounds.min.y) / depth * cells), 0, cells - 1); };
  std::vector<std::vector<unsigned>> buckets(static_cast<std::size_t>(cells * cells));
  std::vector<Vec3> positions = mesh.positions();
  std::vector<std::array<unsigned, 3>> triangles = mesh.triangles();
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    const auto& t = triangles[f];
    double x0 = std::min({positions[t[0]].x, positions[t[1]].x, positions[t[2]].x});
    double x1 = std::max({positions[t[0]].x, positions[t[1]].x, positions[t[2]].x});
    double y0 = std::min({positions[t[0]].y, positions[t[1]].y, positions[t[2]].y});
    double y1 = std::max({positions[t[0]].y, positions[t[1]].y, positions[t[2]].y});
    for (int j = cellY(y0); j <= cellY(y1); ++j) {
      for (int i = cellX(x0); i <= cellX(x1); ++i) buckets[static_cast<std::size_t>(j * cells + i)].push_back(static_cast<unsigned>(f));
    }
  }
  // Vertical ray: barycentric coordinates of p in each candidate's plan, top-most hit wins.
  for (std::size_t n = 0; n < points.size(); ++n) {
    Vec2 p = points[n];
    if (p.x < bounds.min.x - 1e-9 || p.x > bounds.max.x + 1e-9 || p.y < bounds.min.y - 1e-9 || p.y > bounds.max.y + 1e-9) continue;
    for (unsigned f : buckets[static_cast<std::size_t>(cellY(p.y) * cells + cellX(p.x))]) {
      const auto& t = triangles[f];
      Vec3 a = positions[t[0]], b = positions[t[1]], c = positions[t[2]];
      double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
      if (std::abs(area) <= 1e-300) continue;
      double wa = ((b.x - p.x) * (c.y - p.y) - (b.y - p.y) * (c.x - p.x)) / area;
      double wb = ((c.x - p.x) * (a.y - p.y) - (c.y - p.y) * (a.x - p.x)) / area;
      double wc = 1.0 - wa - wb;
      const double slack = -1e-12;
      if (wa < slack || wb < slack || wc < slack) continue;
      double z = wa * a.z + wb * b.z + wc * c.z;
      if (std::isnan(heights[n]) || z > heights[n]) heights[n] = z;
    }
  }
  return heights;
}

ShapeSample sampleShape(const ShapeSpec& shape, const Lattice& lattice, double caseHeightMm) {
  ShapeSample sample;
  sample.heights.assign(lattice.pointCount(), 0.0);
  // Step 1: raw heights at the free points.
  if (shape.kind == ShapeKind::Heights) {
    const HeightsGrid grid = readHeightsCsv(shape.file);
    // (Said for `simulate --reflector` only: a start or target file on other bounds was resampled silently.)
    if (auto warning = boundsMismatchWarning(grid, lattice, shape.file.string())) sample.warnings.push_back(*warning);
    if (auto warning = dashAtFreePointWarning(grid, lattice, shape.file.string())) sample.warnings.push_back(*warning);
    if (auto warning = finerLatticeWarning(grid, lattice, shape.file.string())) sample.warnings.push_back(*warning);
    std::vector<double> heights = heightsOnLattice(grid, lattice);
    for (std::size_t i : lattice.freeIndices()) sample.heights[i] = heights[i];
  } else if (shape.kind == ShapeKind::Mesh) {
    TriangleMesh mesh = readMesh(shape.file, &sample.warnings);
    std::vector<Vec2> points;
    for (std::size_t i : lattice.freeIndices()) points.push_back(lattice.point(i));
    std::vector<double> heights = meshHeightsAt(mesh, points);
    for (std::size_t n = 0; n < points.size(); ++n) {
      std::size_t i = lattice.freeIndices()[n];
      if (std::isnan(heights[n])) {
        ++sample.uncoveredCount;
        sample.heights[i] = 0.0;
      } else {
        sample.heights[i] = heights[n];
      }
    }
    if (sample.uncoveredCount > 0) {
      sample.warnings.push_back(shape.file.string() + ": " + std::to_string(sample.uncoveredCount) + " of " +
                                std::to_string(points.size()) + " free lattice points lie outside the mesh; set to 0 mm");
    }
  } else {
    for (std::size_t i : lattice.freeIndices()) sample.heights[i] = shapeHeight(shape, lattice.point(i));
  }
  // Step 2: clamp into the case (constraint 3).
  for (std::size_t i : lattice.freeIndices()) {
    double clamped = std::clamp(sample.heights[i], 0.0, caseHeightMm);
    if (clamped != sample.heights[i]) {
      ++sample.clampedCount;
      sample.worstExcessMm = std::max(sample.worstExcessMm, std::abs(clamped - sample.heights[i]));
      sample.heights[i] = clamped;
    }
  }
  if (sample.clampedCount > 0) {
    char buffer[200];
    std::snprintf(buffer, sizeof buffer, "%s: %zu of %zu free lattice points lie outside [0, %.6g] mm (by up to %.6g mm); clamped",
                  shape.toString().c_str(), sample.clampedCount, lattice.freeCount(), caseHeightMm, sample.worstExcessMm);
    sample.warnings.push_back(buffer);
  }
  return sample;
}

}  // namespace reflector
