#pragma once
// The reflector as the paper builds it (sections 3 and 6): the graph z = h(x, y) of the lattice
// heights over the tessellated border region, a TriangleMesh in mm.
//
// Orientation: the reflector lies ABOVE the border plane (z in [0, case height]) and the lamp
// sits below it, inside the dome (e.g. at z = 10). The triangles are ordered clockwise seen from
// +z, so every face normal has a negative z component: the normals point down, towards the lamp
// side. (For a lamp above the surface, which the problem file refuses, they would point away.)
//
// Changing heights (setHeights) moves the free vertices' z only; the topology never changes and
// version() increments, so a tracer can refit its acceleration structure instead of rebuilding.

#include <cstdint>
#include <vector>

#include "geometry/lattice.h"
#include "geometry/tessellation.h"
#include "geometry/triangle_mesh.h"

namespace reflector {

class ReflectorSurface {
 public:
  // Tessellates the lattice; every height starts at 0.
  explicit ReflectorSurface(Lattice lattice);

  const Lattice& lattice() const { return lattice_; }
  const TriangleMesh& mesh() const { return mesh_; }

  // Sets the lattice heights (mm, pointCount() values; fixed points are ignored and kept at 0).
  // Throws std::invalid_argument on a size mismatch.
  void setHeights(const std::vector<double>& heights);
  const std::vector<double>& heights() const { return heights_; }
  // Incremented by every setHeights.
  std::uint64_t version() const { return version_; }

  // The free lattice point a mesh vertex carries, or −1 for a fixed border vertex (z = 0).
  long latticeIndexOfVertex(std::size_t vertex) const { return latticeOfVertex_[vertex]; }
  bool isFreeVertex(std::size_t vertex) const { return latticeOfVertex_[vertex] >= 0; }
  // The mesh vertex carrying a free lattice point, or −1.
  long vertexOfLatticeIndex(std::size_t index) const { return vertexOfLattice_[index]; }

  // Flat arrays for the tracer (see TriangleMesh).
  std::vector<float> vertexPositions() const { return mesh_.vertexPositions(); }
  std::vector<unsigned> triangleIndices() const { return mesh_.triangleIndices(); }

  // Whether the cells are split mirrored (the lattice asked for it and the border is symmetric;
  // Tessellation::mirrored).
  bool mirrored() const { return mirrored_; }

  // Height of the piecewise-linear surface above p (mm); 0 outside the tessellated region.
  double heightAt(Vec2 p) const;

 private:
  std::size_t cellOf(Vec2 p) const;

  Lattice lattice_;
  TriangleMesh mesh_;
  std::vector<double> heights_;
  std::uint64_t version_ = 0;
  bool mirrored_ = false;
  std::vector<long> latticeOfVertex_;
  std::vector<long> vertexOfLattice_;
  std::vector<Vec2> planPositions_;
  std::vector<std::array<unsigned, 3>> triangles_;
  std::vector<std::vector<unsigned>> trianglesOfCell_;  // (nx + 1) × (ny + 1) tessellation cells
};

}  // namespace reflector
