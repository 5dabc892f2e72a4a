#pragma once
// A triangle mesh in mm (an OpenMesh TriMesh with double-precision points underneath; OpenMesh
// types never leave src/geometry/). Used for the lattice reflector (ReflectorSurface) and for
// users' own meshes read from OBJ / PLY / STL.
//
// Face normals are kept up to date by setPositions / setZ; they follow the triangles' vertex
// order (right-hand rule).

#include <array>
#include <stdexcept>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/math.h"

namespace reflector {

struct Bounds3 {
  Vec3 min{0.0};
  Vec3 max{0.0};
};

// The topology facts the checks and `reflector info` need, computed from the triangle list.
struct MeshTopology {
  std::size_t vertexCount = 0, faceCount = 0, edgeCount = 0;
  std::size_t boundaryEdgeCount = 0;
  std::size_t nonManifoldEdgeCount = 0;     // edges used by more than two faces
  std::size_t misorientedEdgeCount = 0;     // interior edges whose two faces run it the same way
  std::size_t nonManifoldVertexCount = 0;   // vertices whose faces form more than one fan (edge-connected about it)
  std::size_t degenerateFaceCount = 0;      // faces with area <= 1e-12 of the mean face area
  std::size_t isolatedVertexCount = 0;      // vertices in no face
  std::vector<std::vector<unsigned>> boundaryLoops;  // vertex indices, in the faces' orientation
  // Boundary paths that end where an edge has three or more faces: vertex indices, both ends.
  std::vector<std::vector<unsigned>> boundaryChains;
  bool manifold() const { return nonManifoldEdgeCount == 0 && nonManifoldVertexCount == 0; }
  bool oriented() const { return misorientedEdgeCount == 0; }
  std::string toString() const;
};

struct TriangleMeshImpl;

// A face TriangleMesh::fromArrays could not add: it would make the mesh non-manifold or is
// oriented against its neighbours.
class FaceRefused : public std::invalid_argument {
 public:
  FaceRefused(const std::string& message, std::size_t faceIndex) : std::invalid_argument(message), face(faceIndex) {}
  std::size_t face;
};

class TriangleMesh {
 public:
  TriangleMesh();
  ~TriangleMesh();
  TriangleMesh(const TriangleMesh& other);
  TriangleMesh& operator=(const TriangleMesh& other);
  TriangleMesh(TriangleMesh&&) noexcept;
  TriangleMesh& operator=(TriangleMesh&&) noexcept;

  // Builds the mesh. latticeIndices (optional, one per vertex, −1 for none) become the per-vertex
  // lattice-index property. Throws std::invalid_argument when an index is out of range, and
  // FaceRefused when a face cannot be added (non-manifold or inconsistently oriented).
  static TriangleMesh fromArrays(const std::vector<Vec3>& positions, const std::vector<std::array<unsigned, 3>>& triangles,
                                 const std::vector<long>& latticeIndices = {});

  std::size_t vertexCount() const;
  std::size_t faceCount() const;
  Vec3 position(std::size_t vertex) const;
  std::array<unsigned, 3> triangle(std::size_t face) const;
  Vec3 faceNormal(std::size_t face) const;  // unit
  long latticeIndex(std::size_t vertex) const;  // −1 when the vertex carries no free lattice point

  // Moves vertices without touching the topology; face normals are recomputed.
  void setZ(const std::vector<double>& zPerVertex);
  void setPositions(const std::vector<Vec3>& positions);

  // Flat arrays for the tracer: x, y, z per vertex (mm, float) and three indices per face.
  std::vector<float> vertexPositions() const;
  std::vector<unsigned> triangleIndices() const;
  std::vector<Vec3> positions() const;
  std::vector<std::array<unsigned, 3>> triangles() const;

  double area() const;  // mm²
  // Area of the faces projected on z = 0 (mm², positive for counter-clockwise seen from +z).
  double signedProjectedArea() const;
  // The faces' projections on z = 0, each counted positive (mm²): a height field's projected area
  // whatever its faces' orientation (a flipped face cancelled its neighbour in the signed sum).
  double projectedArea() const;
  Bounds3 bounds() const;
  MeshTopology topology() const;

  // For the geometry module's IO only.
  TriangleMeshImpl& impl() { return *impl_; }
  const TriangleMeshImpl& impl() const { return *impl_; }

 private:
  std::unique_ptr<TriangleMeshImpl> impl_;
};

// Topology of any triangle list (for checks independent of OpenMesh).
MeshTopology meshTopology(std::size_t vertexCount, const std::vector<std::array<unsigned, 3>>& triangles,
                          const std::vector<Vec3>& positions);

}  // namespace reflector
