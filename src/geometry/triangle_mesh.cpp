#include "geometry/triangle_mesh.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <unordered_map>

#include "geometry/open_mesh_type.h"

namespace reflector {

void silenceOpenMeshErrors() {
  static const bool silenced = [] {
    ::omerr().disable();
    ::omlog().disable();
    return true;
  }();
  (void)silenced;
}

namespace {
Vec3 toVec3(const OpenMeshType::Point& p) { return {p[0], p[1], p[2]}; }
OpenMeshType::VertexHandle vertexHandle(std::size_t v) { return OpenMeshType::VertexHandle(static_cast<int>(v)); }
OpenMeshType::FaceHandle faceHandle(std::size_t f) { return OpenMeshType::FaceHandle(static_cast<int>(f)); }
}  // namespace

std::string MeshTopology::toString() const {
  char buffer[320];
  std::snprintf(buffer, sizeof buffer,
                "MeshTopology[%zu vertices, %zu faces, %zu edges, %zu boundary edges in %zu loops, %zu non-manifold "
                "edges, %zu misoriented edges, %zu non-manifold vertices, %zu degenerate faces, %zu isolated vertices]",
                vertexCount, faceCount, edgeCount, boundaryEdgeCount, boundaryLoops.size(), nonManifoldEdgeCount,
                misorientedEdgeCount, nonManifoldVertexCount, degenerateFaceCount, isolatedVertexCount);
  return buffer;
}

MeshTopology meshTopology(std::size_t vertexCount, const std::vector<std::array<unsigned, 3>>& triangles,
                          const std::vector<Vec3>& positions) {
  MeshTopology topology;
  topology.vertexCount = vertexCount;
  topology.faceCount = triangles.size();
  // Step 1: every undirected edge with the directions its faces run it.
  struct EdgeUse {
    int forward = 0, backward = 0;
  };
  std::map<std::pair<unsigned, unsigned>, EdgeUse> edges;
  std::vector<bool> used(vertexCount, false);
  double totalArea = 0.0;
  std::vector<double> areas;
  for (const auto& t : triangles) {
    for (int c = 0; c < 3; ++c) {
      unsigned a = t[c], b = t[(c + 1) % 3];
      used[a] = true;
      if (a < b) ++edges[{a, b}].forward;
      else ++edges[{b, a}].backward;
    }
    double area = 0.5 * glm::length(glm::cross(positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]]));
    areas.push_back(area);
    totalArea += area;
  }
  double meanArea = triangles.empty() ? 0.0 : totalArea / static_cast<double>(triangles.size());
  for (double area : areas) topology.degenerateFaceCount += area <= 1e-12 * meanArea ? 1 : 0;
  for (bool u : used) topology.isolatedVertexCount += u ? 0 : 1;
  topology.edgeCount = edges.size();

  // Step 2: boundary half-edges, in the direction of their face.
  std::unordered_multimap<unsigned, unsigned> boundaryNext;
  for (const auto& [edge, use] : edges) {
    int total = use.forward + use.backward;
    if (total > 2) ++topology.nonManifoldEdgeCount;
    if (total == 2 && (use.forward == 2 || use.backward == 2)) ++topology.misorientedEdgeCount;
    if (total == 1) {
      ++topology.boundaryEdgeCount;
      if (use.forward == 1) boundaryNext.emplace(edge.first, edge.second);
      else boundaryNext.emplace(edge.second, edge.first);
    }
  }
  std::unordered_map<unsigned, unsigned> next;
  for (const auto& [from, to] : boundaryNext) {
    if (boundaryNext.count(from) > 1) continue;
    next[from] = to;
  }
  std::vector<unsigned> countedVertices;
  for (const auto& entry : boundaryNext) {
    if (boundaryNext.count(entry.first) > 1) countedVertices.push_back(entry.first);
  }
  std::sort(countedVertices.begin(), countedVertices.end());
  topology.nonManifoldVertexCount =
      static_cast<std::size_t>(std::unique(countedVertices.begin(), countedVertices.end()) - countedVertices.begin());

  // Step 3: follow the boundary into loops.
  std::vector<unsigned> starts;
  for (const auto& entry : next) starts.push_back(entry.first);
  std::sort(starts.begin(), starts.end());
  std::unordered_map<unsigned, bool> visited;
  for (unsigned start : starts) {
    if (visited[start]) continue;
    std::vector<unsigned> loop;
    unsigned v = start;
    while (!visited[v]) {
      visited[v] = true;
      loop.push_back(v);
      auto it = next.find(v);
      if (it == next.end()) break;
      v = it->second;
    }
    topology.boundaryLoops.push_back(std::move(loop));
  }
  return topology;
}

TriangleMesh::TriangleMesh() : impl_(std::make_unique<TriangleMeshImpl>()) {
  silenceOpenMeshErrors();
  impl_->mesh.add_property(impl_->latticeIndex, "lattice_index");
  impl_->mesh.request_face_normals();
}
TriangleMesh::~TriangleMesh() = default;
TriangleMesh::TriangleMesh(const TriangleMesh& other) : impl_(std::make_unique<TriangleMeshImpl>(*other.impl_)) {}
TriangleMesh& TriangleMesh::operator=(const TriangleMesh& other) {
  if (this != &other) impl_ = std::make_unique<TriangleMeshImpl>(*other.impl_);
  return *this;
}
TriangleMesh::TriangleMesh(TriangleMesh&&) noexcept = default;
TriangleMesh& TriangleMesh::operator=(TriangleMesh&&) noexcept = default;

TriangleMesh TriangleMesh::fromArrays(const std::vector<Vec3>& positions, const std::vector<std::array<unsigned, 3>>& triangles,
                                      const std::vector<long>& latticeIndices) {
  TriangleMesh result;
  OpenMeshType& mesh = result.impl_->mesh;
  mesh.reserve(positions.size(), positions.size() * 3, triangles.size());
  for (std::size_t v = 0; v < positions.size(); ++v) {
    auto handle = mesh.add_vertex(OpenMeshType::Point(positions[v].x, positions[v].y, positions[v].z));
    long index = v < latticeIndices.size() ? latticeIndices[v] : -1;
    mesh.property(result.impl_->latticeIndex, handle) = static_cast<int>(index);
  }
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    const auto& t = triangles[f];
    for (unsigned v : t) {
      if (v >= positions.size()) throw std::invalid_argument("triangle " + std::to_string(f) + " uses vertex " + std::to_string(v) + " out of range");
    }
    auto face = mesh.add_face(vertexHandle(t[0]), vertexHandle(t[1]), vertexHandle(t[2]));
    if (!face.is_valid()) {
      throw std::invalid_argument("triangle " + std::to_string(f) + " (" + std::to_string(t[0]) + ", " + std::to_string(t[1]) + ", " +
                                  std::to_string(t[2]) + ") is non-manifold or inconsistently oriented");
    }
  }
  mesh.update_face_normals();
  return result;
}

std::size_t TriangleMesh::vertexCount() const { return impl_->mesh.n_vertices(); }
std::size_t TriangleMesh::faceCount() const { return impl_->mesh.n_faces(); }
Vec3 TriangleMesh::position(std::size_t vertex) const { return toVec3(impl_->mesh.point(vertexHandle(vertex))); }

std::array<unsigned, 3> TriangleMesh::triangle(std::size_t face) const {
  std::array<unsigned, 3> result{};
  int c = 0;
  for (auto v : impl_->mesh.fv_range(faceHandle(face))) {
    if (c < 3) result[static_cast<std::size_t>(c)] = static_cast<unsigned>(v.idx());
    ++c;
  }
  return result;
}

Vec3 TriangleMesh::faceNormal(std::size_t face) const { return toVec3(impl_->mesh.normal(faceHandle(face))); }

long TriangleMesh::latticeIndex(std::size_t vertex) const {
  return impl_->mesh.property(impl_->latticeIndex, vertexHandle(vertex));
}

void TriangleMesh::setZ(const std::vector<double>& zPerVertex) {
  OpenMeshType& mesh = impl_->mesh;
  for (std::size_t v = 0; v < mesh.n_vertices() && v < zPerVertex.size(); ++v) mesh.point(vertexHandle(v))[2] = zPerVertex[v];
  mesh.update_face_normals();
}

void TriangleMesh::setPositions(const std::vector<Vec3>& positions) {
  OpenMeshType& mesh = impl_->mesh;
  for (std::size_t v = 0; v < mesh.n_vertices() && v < positions.size(); ++v) {
    mesh.point(vertexHandle(v)) = OpenMeshType::Point(positions[v].x, positions[v].y, positions[v].z);
  }
  mesh.update_face_normals();
}

std::vector<float> TriangleMesh::vertexPositions() const {
  std::vector<float> flat;
  flat.reserve(vertexCount() * 3);
  for (auto v : impl_->mesh.vertices()) {
    const auto& p = impl_->mesh.point(v);
    for (int c = 0; c < 3; ++c) flat.push_back(static_cast<float>(p[c]));
  }
  return flat;
}

std::vector<unsigned> TriangleMesh::triangleIndices() const {
  std::vector<unsigned> flat;
  flat.reserve(faceCount() * 3);
  for (std::size_t f = 0; f < faceCount(); ++f) {
    auto t = triangle(f);
    flat.insert(flat.end(), t.begin(), t.end());
  }
  return flat;
}

std::vector<Vec3> TriangleMesh::positions() const {
  std::vector<Vec3> result;
  result.reserve(vertexCount());
  for (auto v : impl_->mesh.vertices()) result.push_back(toVec3(impl_->mesh.point(v)));
  return result;
}

std::vector<std::array<unsigned, 3>> TriangleMesh::triangles() const {
  std::vector<std::array<unsigned, 3>> result;
  result.reserve(faceCount());
  for (std::size_t f = 0; f < faceCount(); ++f) result.push_back(triangle(f));
  return result;
}

double TriangleMesh::area() const {
  double total = 0.0;
  for (std::size_t f = 0; f < faceCount(); ++f) {
    auto t = triangle(f);
    Vec3 a = position(t[0]), b = position(t[1]), c = position(t[2]);
    total += 0.5 * glm::length(glm::cross(b - a, c - a));
  }
  return total;
}

namespace {
double faceProjectedArea(const Vec3& a, const Vec3& b, const Vec3& c) {
  return 0.5 * ((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x));
}
}  // namespace

double TriangleMesh::signedProjectedArea() const {
  double total = 0.0;
  for (std::size_t f = 0; f < faceCount(); ++f) {
    auto t = triangle(f);
    total += faceProjectedArea(position(t[0]), position(t[1]), position(t[2]));
  }
  return total;
}

double TriangleMesh::projectedArea() const {
  double total = 0.0;
  for (std::size_t f = 0; f < faceCount(); ++f) {
    auto t = triangle(f);
    total += std::abs(faceProjectedArea(position(t[0]), position(t[1]), position(t[2])));
  }
  return total;
}

Bounds3 TriangleMesh::bounds() const {
  Bounds3 bounds;
  bool first = true;
  for (auto v : impl_->mesh.vertices()) {
    Vec3 p = toVec3(impl_->mesh.point(v));
    if (first) {
      bounds.min = bounds.max = p;
      first = false;
    }
    bounds.min = glm::min(bounds.min, p);
    bounds.max = glm::max(bounds.max, p);
  }
  return bounds;
}

MeshTopology TriangleMesh::topology() const { return meshTopology(vertexCount(), triangles(), positions()); }

}  // namespace reflector
