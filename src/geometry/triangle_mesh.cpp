#include "geometry/triangle_mesh.h"

#include <algorithm>
#include <cstdio>
#include <cstdint>
#include <map>
#include <numeric>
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
    std::array<std::size_t, 2> faces{0, 0};  // the first two faces on it
  };
  std::map<std::pair<unsigned, unsigned>, EdgeUse> edges;
  std::vector<bool> used(vertexCount, false);
  double totalArea = 0.0;
  std::vector<double> areas;
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    const auto& t = triangles[f];
    for (int c = 0; c < 3; ++c) {
      unsigned a = t[c], b = t[(c + 1) % 3];
      used[a] = true;
      EdgeUse& use = edges[{std::min(a, b), std::max(a, b)}];
      const int count = use.forward + use.backward;
      if (count < 2) use.faces[static_cast<std::size_t>(count)] = f;
      if (a < b) ++use.forward;
      else ++use.backward;
    }
    double area = 0.5 * glm::length(glm::cross(positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]]));
    areas.push_back(area);
    totalArea += area;
  }
  double meanArea = triangles.empty() ? 0.0 : totalArea / static_cast<double>(triangles.size());
  for (double area : areas) topology.degenerateFaceCount += area <= 1e-12 * meanArea ? 1 : 0;
  for (bool u : used) topology.isolatedVertexCount += u ? 0 : 1;
  topology.edgeCount = edges.size();

  // Step 2: boundary edges, each in the direction of its face.
  std::vector<std::pair<unsigned, unsigned>> boundary;
  for (const auto& [edge, use] : edges) {
    int total = use.forward + use.backward;
    if (total > 2) ++topology.nonManifoldEdgeCount;
    if (total == 2 && (use.forward == 2 || use.backward == 2)) ++topology.misorientedEdgeCount;
    if (total == 1) boundary.push_back(use.forward == 1 ? edge : std::pair{edge.second, edge.first});
  }
  topology.boundaryEdgeCount = boundary.size();
  std::unordered_map<unsigned, std::vector<std::size_t>> incident;
  for (std::size_t e = 0; e < boundary.size(); ++e) {
    incident[boundary[e].first].push_back(e);
    incident[boundary[e].second].push_back(e);
  }
  // Fans: each face's corners, joined across every edge two faces share (whichever way they run
  // it: a flipped face stays in its fan); a vertex whose corners fall into more than one fan is
  // not manifold — two loops or two sheets touch there, or two cones meet tip to tip (counted on
  // boundary edges alone, that read as manifold).
  std::vector<std::size_t> parent(3 * triangles.size());
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  auto root = [&](std::size_t k) {
    while (parent[k] != k) k = parent[k] = parent[parent[k]];
    return k;
  };
  auto corner = [&](std::size_t f, unsigned v) {
    for (std::size_t c = 0; c < 3; ++c)
      if (triangles[f][c] == v) return 3 * f + c;
    return 3 * f;
  };
  for (const auto& [edge, use] : edges) {
    if (use.forward + use.backward != 2) continue;
    for (unsigned v : {edge.first, edge.second}) parent[root(corner(use.faces[0], v))] = root(corner(use.faces[1], v));
  }
  std::vector<std::size_t> fanOf(vertexCount, SIZE_MAX);
  std::vector<bool> counted(vertexCount, false);
  for (std::size_t k = 0; k < parent.size(); ++k) {
    const unsigned v = triangles[k / 3][k % 3];
    const std::size_t fan = root(k);
    if (fanOf[v] == SIZE_MAX) fanOf[v] = fan;
    else if (fanOf[v] != fan && !counted[v]) {
      counted[v] = true;
      ++topology.nonManifoldVertexCount;
    }
  }

  // Step 3: follow the boundary edges into loops, in the faces' direction where they agree
  // (at each vertex the edge leaving it first, else any edge not yet followed). Paths that end
  // (at an edge of three or more faces) are chains; they are followed from their ends first.
  std::vector<bool> followed(boundary.size(), false);
  std::vector<std::pair<std::size_t, unsigned>> starts;  // (edge, the vertex it is followed from)
  for (std::size_t e = 0; e < boundary.size(); ++e) {
    for (unsigned end : {boundary[e].first, boundary[e].second}) {
      if (incident[end].size() % 2 == 1) starts.emplace_back(e, end);
    }
  }
  for (std::size_t e = 0; e < boundary.size(); ++e) starts.emplace_back(e, boundary[e].first);
  for (const auto& [first, start] : starts) {
    if (followed[first]) continue;
    std::vector<unsigned> loop;
    unsigned v = start;
    std::size_t e = first;
    bool closed = false;
    while (true) {
      followed[e] = true;
      loop.push_back(v);
      v = boundary[e].first == v ? boundary[e].second : boundary[e].first;
      if (v == start) {
        closed = true;
        break;
      }
      std::size_t nextEdge = boundary.size();
      for (std::size_t candidate : incident[v]) {
        if (followed[candidate]) continue;
        if (boundary[candidate].first == v) {
          nextEdge = candidate;
          break;
        }
        if (nextEdge == boundary.size()) nextEdge = candidate;
      }
      if (nextEdge == boundary.size()) break;
      e = nextEdge;
    }
    if (closed) {
      topology.boundaryLoops.push_back(std::move(loop));
    } else {
      loop.push_back(v);
      topology.boundaryChains.push_back(std::move(loop));
    }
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
      throw FaceRefused("triangle " + std::to_string(f) + " (" + std::to_string(t[0]) + ", " + std::to_string(t[1]) + ", " +
                            std::to_string(t[2]) + ") is non-manifold or inconsistently oriented",
                        f);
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
