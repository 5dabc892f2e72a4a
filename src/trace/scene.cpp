#include "trace/scene.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <stdexcept>

#include "core/error.h"

namespace reflector {

namespace {

const char* embreeErrorName(RTCError error) {
  switch (error) {
    case RTC_ERROR_NONE: return "none";
    case RTC_ERROR_UNKNOWN: return "unknown";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
  }
  return "unrecognized";
}

// Owns the device for the process lifetime; scenes keep their own references.
struct DeviceHolder {
  RTCDevice device = nullptr;
  DeviceHolder() {
    device = rtcNewDevice(nullptr);
    if (!device) throw std::runtime_error(std::string("Embree: cannot create a device: ") +
                                          embreeErrorName(rtcGetDeviceError(nullptr)));
  }
  ~DeviceHolder() { rtcReleaseDevice(device); }
};

}  // namespace

RTCDeviceTy* embreeDevice() {
  static DeviceHolder holder;
  return holder.device;
}

void throwOnEmbreeError(const char* what) {
  RTCError error = rtcGetDeviceError(embreeDevice());
  if (error != RTC_ERROR_NONE) throw std::runtime_error(std::string("Embree: ") + what + ": " + embreeErrorName(error));
}

void validateMesh(const TriangleMeshView& mesh, const std::string& source) {
  if (mesh.positions.size() % 3 != 0) throw errorInFile(source, "mesh positions are not xyz triples");
  if (mesh.indices.size() % 3 != 0) throw errorInFile(source, "mesh indices are not triangles");
  for (float value : mesh.positions) {
    if (!std::isfinite(value)) throw errorInFile(source, "mesh has a non-finite vertex coordinate");
  }
  for (unsigned index : mesh.indices) {
    if (index >= mesh.vertexCount()) {
      throw errorInFile(source, "triangle index " + std::to_string(index) + " is beyond the " +
                                    std::to_string(mesh.vertexCount()) + " vertices");
    }
  }
}

Scene::Scene(const TriangleMeshView& mesh, const SceneOptions& options) : mesh_(mesh) {
  validateMesh(mesh_, "scene");
  RTCDevice device = embreeDevice();
  scene_ = rtcNewScene(device);
  rtcSetSceneFlags(scene_, options.dynamic ? RTC_SCENE_FLAG_DYNAMIC : RTC_SCENE_FLAG_NONE);
  rtcSetSceneBuildQuality(scene_, options.dynamic ? RTC_BUILD_QUALITY_MEDIUM : RTC_BUILD_QUALITY_HIGH);

  geometry_ = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  // REFIT keeps the topology of the first build and only refits bounds on updates.
  rtcSetGeometryBuildQuality(geometry_, options.dynamic ? RTC_BUILD_QUALITY_REFIT : RTC_BUILD_QUALITY_HIGH);
  // Embree pads new buffers as its SIMD loads require.
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry_, RTC_BUFFER_TYPE_VERTEX, 0,
                                                               RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                               std::max<std::size_t>(mesh_.vertexCount(), 1)));
  auto* triangles = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry_, RTC_BUFFER_TYPE_INDEX, 0,
                                                                   RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                                   std::max<std::size_t>(mesh_.triangleCount(), 1)));
  throwOnEmbreeError("allocating the mesh buffers");
  // (memcpy from an empty vector's null data() is undefined even for zero bytes.)
  if (!mesh_.positions.empty()) std::memcpy(vertices, mesh_.positions.data(), mesh_.positions.size() * sizeof(float));
  if (!mesh_.indices.empty()) std::memcpy(triangles, mesh_.indices.data(), mesh_.indices.size() * sizeof(unsigned));
  if (mesh_.triangleCount() == 0) {
    // Embree wants at least one primitive in a buffer; a degenerate triangle is never hit.
    std::fill(vertices, vertices + 3, 0.0f);
    std::fill(triangles, triangles + 3, 0u);
  }
  rtcCommitGeometry(geometry_);
  // The scene takes a reference to the geometry; we keep the handle for updates only.
  rtcAttachGeometry(scene_, geometry_);
  rtcReleaseGeometry(geometry_);
  rtcCommitScene(scene_);
  throwOnEmbreeError("building the scene");
  computeDerived();
}

Scene::~Scene() { rtcReleaseScene(scene_); }

void Scene::updatePositions(const std::vector<float>& positions) {
  if (positions.size() != mesh_.positions.size()) {
    throw std::invalid_argument("Scene::updatePositions: " + std::to_string(positions.size()) +
                                " coordinates for a mesh of " + std::to_string(mesh_.positions.size()));
  }
  mesh_.positions = positions;
  if (mesh_.triangleCount() == 0) return;
  auto* vertices = static_cast<float*>(rtcGetGeometryBufferData(geometry_, RTC_BUFFER_TYPE_VERTEX, 0));
  std::memcpy(vertices, positions.data(), positions.size() * sizeof(float));
  rtcUpdateGeometryBuffer(geometry_, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(geometry_);
  rtcCommitScene(scene_);
  throwOnEmbreeError("refitting the scene");
  computeDerived();
}

void Scene::computeDerived() {
  frontNormals_.resize(mesh_.triangleCount());
  for (std::size_t t = 0; t < mesh_.triangleCount(); ++t) {
    Vec3 v0 = mesh_.vertex(mesh_.indices[3 * t]), v1 = mesh_.vertex(mesh_.indices[3 * t + 1]);
    Vec3 v2 = mesh_.vertex(mesh_.indices[3 * t + 2]);
    Vec3 normal = glm::cross(v1 - v0, v2 - v0);
    double length = glm::length(normal);
    frontNormals_[t] = length > 0.0 ? normal / length : Vec3(0, 0, 1);
  }
  if (mesh_.vertexCount() == 0) {
    extentMm_ = 0;
    return;
  }
  Vec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  for (std::size_t v = 0; v < mesh_.vertexCount(); ++v) {
    lo = glm::min(lo, mesh_.vertex(v));
    hi = glm::max(hi, mesh_.vertex(v));
  }
  extentMm_ = 0.5 * glm::length(hi - lo);
}

bool Scene::occluded(const Vec3& origin, const Vec3& direction, double tNear, double tFar) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray;
  ray.org_x = static_cast<float>(origin.x);
  ray.org_y = static_cast<float>(origin.y);
  ray.org_z = static_cast<float>(origin.z);
  ray.dir_x = static_cast<float>(direction.x);
  ray.dir_y = static_cast<float>(direction.y);
  ray.dir_z = static_cast<float>(direction.z);
  ray.tnear = static_cast<float>(tNear);
  ray.tfar = tFar >= static_cast<double>(std::numeric_limits<float>::max()) ? std::numeric_limits<float>::infinity()
                                                                           : static_cast<float>(tFar);
  ray.time = 0.0f;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
  rtcOccluded1(scene_, &context, &ray);
  // Embree sets tfar to −inf when the ray is occluded.
  return ray.tfar < 0.0f;
}

bool Scene::intersect(const Vec3& origin, const Vec3& direction, double tNear, double tFar, SurfaceHit& hit) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rayHit;
  rayHit.ray.org_x = static_cast<float>(origin.x);
  rayHit.ray.org_y = static_cast<float>(origin.y);
  rayHit.ray.org_z = static_cast<float>(origin.z);
  rayHit.ray.dir_x = static_cast<float>(direction.x);
  rayHit.ray.dir_y = static_cast<float>(direction.y);
  rayHit.ray.dir_z = static_cast<float>(direction.z);
  rayHit.ray.tnear = static_cast<float>(tNear);
  rayHit.ray.tfar = tFar >= static_cast<double>(std::numeric_limits<float>::max()) ? std::numeric_limits<float>::infinity()
                                                                                : static_cast<float>(tFar);
  rayHit.ray.time = 0.0f;
  rayHit.ray.mask = 0xFFFFFFFFu;
  rayHit.ray.id = 0;
  rayHit.ray.flags = 0;
  rayHit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rayHit.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_, &context, &rayHit);
  if (rayHit.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  hit.distanceMm = rayHit.ray.tfar;
  hit.triangle = rayHit.hit.primID;
  hit.geometricNormal = frontNormals_[rayHit.hit.primID];
  return true;
}

}  // namespace reflector
