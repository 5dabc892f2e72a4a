#include "geometry/reflector_surface.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/error.h"

namespace reflector {

ReflectorSurface::ReflectorSurface(Lattice lattice) : lattice_(std::move(lattice)) {
  Tessellation tessellation = tessellate(lattice_);
  mirrored_ = tessellation.mirrored;
  std::vector<Vec3> positions;
  positions.reserve(tessellation.vertices.size());
  vertexOfLattice_.assign(lattice_.pointCount(), -1);
  for (std::size_t v = 0; v < tessellation.vertices.size(); ++v) {
    const auto& vertex = tessellation.vertices[v];
    positions.push_back({vertex.position, 0.0});
    planPositions_.push_back(vertex.position);
    latticeOfVertex_.push_back(vertex.latticeIndex);
    if (vertex.latticeIndex >= 0) vertexOfLattice_[static_cast<std::size_t>(vertex.latticeIndex)] = static_cast<long>(v);
  }
  // Clockwise seen from +z: normals point down, towards the lamp.
  triangles_.reserve(tessellation.triangles.size());
  for (const auto& t : tessellation.triangles) triangles_.push_back({t[0], t[2], t[1]});
  try {
    mesh_ = TriangleMesh::fromArrays(positions, triangles_, latticeOfVertex_);
  } catch (const FaceRefused& refused) {
    // Parts of the border closer together than the lattice's cells resolve (a comb of 2 000
    // teeth 0.02 mm apart on 64 x 64: "internal error", exit 1): the user's border, said so.
    const auto& t = triangles_[refused.face];
    const Vec2 near = (planPositions_[t[0]] + planPositions_[t[1]] + planPositions_[t[2]]) / 3.0;
    const std::string& origin = lattice_.border().origin();
    char where[96];
    std::snprintf(where, sizeof where, "(%.6g, %.6g)", near.x, near.y);
    throw InputError((origin.empty() ? std::string("the border") : origin) + ": the " + std::to_string(lattice_.nx()) +
                     " x " + std::to_string(lattice_.ny()) + " lattice cannot be tessellated near " + where +
                     " mm: parts of the border lie closer together there than its cells resolve; give the border "
                     "fewer points, or its parts more room between them");
  }
  heights_.assign(lattice_.pointCount(), 0.0);

  // Each triangle lies inside one tessellation cell: bucket by centroid for heightAt.
  trianglesOfCell_.assign(static_cast<std::size_t>((lattice_.nx() + 1) * (lattice_.ny() + 1)), {});
  for (std::size_t f = 0; f < triangles_.size(); ++f) {
    const auto& t = triangles_[f];
    Vec2 centroid = (planPositions_[t[0]] + planPositions_[t[1]] + planPositions_[t[2]]) / 3.0;
    trianglesOfCell_[cellOf(centroid)].push_back(static_cast<unsigned>(f));
  }
}

std::size_t ReflectorSurface::cellOf(Vec2 p) const {
  auto i = static_cast<int>(std::floor((p.x - lattice_.bounds().min.x) / lattice_.cellWidth() + 0.5));
  auto j = static_cast<int>(std::floor((p.y - lattice_.bounds().min.y) / lattice_.cellDepth() + 0.5));
  i = std::clamp(i, 0, lattice_.nx());
  j = std::clamp(j, 0, lattice_.ny());
  return static_cast<std::size_t>(j * (lattice_.nx() + 1) + i);
}

void ReflectorSurface::setHeights(const std::vector<double>& heights) {
  if (heights.size() != lattice_.pointCount()) {
    throw std::invalid_argument("setHeights: " + std::to_string(heights.size()) + " heights for a lattice of " +
                                std::to_string(lattice_.pointCount()) + " points");
  }
  std::vector<double> z(latticeOfVertex_.size(), 0.0);
  for (std::size_t i = 0; i < heights.size(); ++i) heights_[i] = lattice_.isFree(i) ? heights[i] : 0.0;
  for (std::size_t v = 0; v < z.size(); ++v) {
    if (latticeOfVertex_[v] >= 0) z[v] = heights_[static_cast<std::size_t>(latticeOfVertex_[v])];
  }
  mesh_.setZ(z);
  ++version_;
}

double ReflectorSurface::heightAt(Vec2 p) const {
  // Search the cell of p and its neighbours (a point on a cell side may be in either).
  std::size_t cell = cellOf(p);
  const int cellsX = lattice_.nx() + 1, cellsY = lattice_.ny() + 1;
  const int ci = static_cast<int>(cell % static_cast<std::size_t>(cellsX)), cj = static_cast<int>(cell / static_cast<std::size_t>(cellsX));
  auto heightOfVertex = [&](unsigned v) {
    long index = latticeOfVertex_[v];
    return index >= 0 ? heights_[static_cast<std::size_t>(index)] : 0.0;
  };
  double bestOutside = std::numeric_limits<double>::infinity();
  double bestHeight = 0.0;
  for (int dj = 0; dj <= 2; ++dj) {
    for (int di = 0; di <= 2; ++di) {
      int i = ci + (di == 2 ? -1 : di), j = cj + (dj == 2 ? -1 : dj);
      if (i < 0 || j < 0 || i >= cellsX || j >= cellsY) continue;
      for (unsigned f : trianglesOfCell_[static_cast<std::size_t>(j * cellsX + i)]) {
        const auto& t = triangles_[f];
        Vec2 a = planPositions_[t[0]], b = planPositions_[t[1]], c = planPositions_[t[2]];
        double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
        if (area == 0.0) continue;
        double wa = ((b.x - p.x) * (c.y - p.y) - (b.y - p.y) * (c.x - p.x)) / area;
        double wb = ((c.x - p.x) * (a.y - p.y) - (c.y - p.y) * (a.x - p.x)) / area;
        double wc = 1.0 - wa - wb;
        double outside = std::max({-wa, -wb, -wc, 0.0});
        double height = wa * heightOfVertex(t[0]) + wb * heightOfVertex(t[1]) + wc * heightOfVertex(t[2]);
        if (outside == 0.0) return height;
        if (outside < bestOutside) {
          bestOutside = outside;
          bestHeight = height;
        }
      }
    }
  }
  // Within rounding of a triangle (on the tessellated region's edge): use the nearest one.
  return bestOutside < 1e-9 ? bestHeight : 0.0;
}

}  // namespace reflector
