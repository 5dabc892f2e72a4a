#pragma once
// The Embree scene the light tracer shoots rays into.
//
// Embree calls stay in trace/. The geometry module hands over a plain triangle mesh
// (TriangleMeshView: flat xyz positions in mm, three vertex indices per triangle); Scene
// copies it into Embree-owned buffers. When only the positions change (the optimizer
// moving heights), updatePositions() rewrites the vertex buffer and Embree refits the BVH
// instead of rebuilding it.
//
// One Embree device serves the whole process (embreeDevice()); every Scene holds a
// reference to it, so the device outlives its scenes.

#include <cstdint>
#include <string>
#include <vector>

#include "core/math.h"

struct RTCDeviceTy;
struct RTCSceneTy;
struct RTCGeometryTy;

namespace reflector {

struct TriangleMeshView {
  std::vector<float> positions;   // x, y, z per vertex, mm
  std::vector<unsigned> indices;  // three vertex indices per triangle, counter-clockwise seen from the front
  std::size_t vertexCount() const { return positions.size() / 3; }
  std::size_t triangleCount() const { return indices.size() / 3; }
  Vec3 vertex(std::size_t index) const {
    return {positions[3 * index], positions[3 * index + 1], positions[3 * index + 2]};
  }
};

// Throws InputError (prefixed by source) unless positions come in triples, indices in
// triples within range, and every coordinate is finite.
void validateMesh(const TriangleMeshView& mesh, const std::string& source);

// The process-wide Embree device, created on first use. Throws std::runtime_error when
// Embree cannot start.
RTCDeviceTy* embreeDevice();

// Throws std::runtime_error naming the Embree error if the device has one pending.
void throwOnEmbreeError(const char* what);

struct SceneOptions {
  // True when positions will be updated (refit); false builds a static, higher-quality BVH.
  bool dynamic = true;
};

struct SurfaceHit {
  double distanceMm = 0;  // along the ray's (unit) direction
  Vec3 geometricNormal;   // unit, towards the triangle's front: (v1 − v0) × (v2 − v0)
  unsigned triangle = 0;
};

class Scene {
 public:
  explicit Scene(const TriangleMeshView& mesh, const SceneOptions& options = {});
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  // Replaces every vertex position (same count and order as the constructor's mesh) and
  // refits the BVH. Throws std::invalid_argument when the count differs.
  void updatePositions(const std::vector<float>& positions);

  // Nearest hit of the ray origin + t·direction for t in (tNearMm, tFarMm); direction unit.
  bool intersect(const Vec3& originMm, const Vec3& direction, double tNearMm, double tFarMm,
                 SurfaceHit& hit) const;

  // Whether anything lies on the ray origin + t·direction for t in (tNearMm, tFarMm): an
  // occlusion query (cheaper than intersect, no hit record); direction unit.
  bool occluded(const Vec3& originMm, const Vec3& direction, double tNearMm, double tFarMm) const;

  RTCSceneTy* handle() const { return scene_; }
  // Unit front normal of a triangle, (v1 − v0) × (v2 − v0) normalized.
  const Vec3& frontNormal(unsigned triangle) const { return frontNormals_[triangle]; }
  const TriangleMeshView& mesh() const { return mesh_; }
  // Half-diagonal of the mesh's bounding box, mm (0 for an empty mesh): the scale for ray offsets.
  double extentMm() const { return extentMm_; }

 private:
  // Recomputes the unit front normals and the extent from mesh_.
  void computeDerived();

  TriangleMeshView mesh_;
  std::vector<Vec3> frontNormals_;  // unit, (v1 − v0) × (v2 − v0) per triangle
  RTCSceneTy* scene_ = nullptr;
  RTCGeometryTy* geometry_ = nullptr;  // owned by scene_; kept for buffer updates
  double extentMm_ = 0;
};

}  // namespace reflector
