#include "trace/fast_method.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <utility>

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "trace/light_tracer.h"

namespace reflector {

namespace {

// Solid angle (sr) of the triangle a, b, c seen from the origin (Van Oosterom and Strackee 1983).
double triangleSolidAngle(const Vec3& a, const Vec3& b, const Vec3& c) {
  double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
  double numerator = std::abs(glm::dot(a, glm::cross(b, c)));
  double denominator = la * lb * lc + glm::dot(a, b) * lc + glm::dot(a, c) * lb + glm::dot(b, c) * la;
  double angle = 2.0 * std::atan2(numerator, denominator);
  return angle < 0.0 ? angle + 4.0 * kPi : angle;
}

// The widest angle (rad) between the directions from the origin to a, b and c.
double angleAcross(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ua = glm::normalize(a), ub = glm::normalize(b), uc = glm::normalize(c);
  return std::acos(std::clamp(std::min({glm::dot(ua, ub), glm::dot(ub, uc), glm::dot(uc, ua)}), -1.0, 1.0));
}

// The reflected light's split per side before a spherical lamp's blur: the fixed one, or the
// footprint-adaptive one, made finer for subtriangleRad > 0 (FastOptions::maxSubtriangleDeg).
int splitFor(double solidAngle, double across, int maxSubdivision, double footprintRad, double subtriangleRad, int splitLimit) {
  int m = maxSubdivision;
  if (footprintRad > 0.0) {
    m = std::clamp(static_cast<int>(std::ceil(std::sqrt(solidAngle) / footprintRad)), 1, maxSubdivision);
  }
  // Finer until the sub-triangles (the triangle shrunk m times) are at most subtriangleRad across.
  if (subtriangleRad > 0.0) m = std::clamp(static_cast<int>(std::ceil(across / subtriangleRad)), m, splitLimit);
  return m;
}

}  // namespace

SplitCoarseness splitCoarseness(const TriangleMeshView& mesh, const Lamp& lamp, const FastOptions& options, double limitDeg) {
  SplitCoarseness result;
  const double subtriangleRad = radians(options.maxSubtriangleDeg);
  const int splitLimit = subtriangleRad > 0.0 ? std::max(options.subdivision, FastOptions::kMaxSplit) : options.subdivision;
  double total = 0.0, wider = 0.0;
  for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const Vec3 a = mesh.vertex(mesh.indices[t]) - lamp.positionMm, b = mesh.vertex(mesh.indices[t + 1]) - lamp.positionMm,
               c = mesh.vertex(mesh.indices[t + 2]) - lamp.positionMm;
    const double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
    if (!(la > 0.0 && lb > 0.0 && lc > 0.0)) continue;
    const double solidAngle = triangleSolidAngle(a, b, c);
    if (!(solidAngle > 0.0)) continue;
    const double across = angleAcross(a, b, c);
    int m = splitFor(solidAngle, across, options.subdivision, 0.0, subtriangleRad, splitLimit);
    if (lamp.radiusMm > 0.0 && options.bounces == 0) {
      // (As depositReflected coarsens it to the lamp's blur, poleDisc's finer split aside.)
      const double blur = std::sqrt(3.0) * std::asin(std::min(1.0, lamp.radiusMm / std::max({la, lb, lc})));
      m = std::clamp(static_cast<int>(std::ceil(std::sqrt(solidAngle) / (0.5 * blur))), 1, m);
    }
    const double sub = degrees(across / m);
    result.samples += static_cast<double>(m) * m;
    result.widestDeg = std::max(result.widestDeg, sub);
    total += solidAngle;
    if (sub > limitDeg) wider += solidAngle;
  }
  result.shareWider = total > 0.0 ? wider / total : 0.0;
  return result;
}

FastSimulator::FastSimulator(const TriangleMeshView& mesh, const Lamp& lamp, double reflectance,
                             const CGammaMatrix& grid, const FastOptions& options)
    : mesh_(mesh), lamp_(lamp), reflectance_(reflectance), grid_(grid), options_(options), splatter_(grid, options.poleDisc) {
  validateMesh(mesh_, "fast method");
  validateMatrix(grid_, "fast method grid");
  if (!(reflectance >= 0.0 && reflectance <= 1.0)) throw errorAtKey("fast method", "reflectance", "must be in [0, 1]");
  if (options.subdivision < 1 || options.directSamples < 1) {
    throw errorAtKey("fast method", "subdivision", "must be >= 1");
  }
  if (!(options.footprintCells >= 0.0) || !std::isfinite(options.footprintCells)) {
    throw errorAtKey("fast method", "footprint_cells", "must be >= 0");
  }
  if (!(options.maxSubtriangleDeg >= 0.0) || !std::isfinite(options.maxSubtriangleDeg)) {
    throw errorAtKey("fast method", "max_subtriangle_deg", "must be >= 0");
  }
  if (!(options.visibilityLatticeDeg >= 0.0) || !std::isfinite(options.visibilityLatticeDeg)) {
    throw errorAtKey("fast method", "visibility_lattice_deg", "must be >= 0");
  }
  smallestGammaStepRad_ = kPi;
  for (std::size_t j = 0; j < grid_.gammaCount(); ++j) {
    CellBounds b = cellBounds(grid_, 0, j);
    smallestGammaStepRad_ = std::min(smallestGammaStepRad_, radians(b.gammaHiDeg - b.gammaLoDeg));
  }
  if (options.occlusionSamples < 1) throw errorAtKey("fast method", "occlusion_samples", "must be >= 1");
  if (options.visibilitySamples < 1) throw errorAtKey("fast method", "visibility_samples", "must be >= 1");
  if (options.bounces < 0) throw errorAtKey("fast method", "bounces", "must be >= 0");
  omega_ = cellSolidAngles(grid_);
  triangleCache_.resize(mesh_.triangleCount());
  chooseEmitters();
  if (options_.bounces > 0) {
    occlusionScene();  // the reflected rays' scene
    if (options_.visibilityLatticeDeg > 0.0) computeVertexLight();  // (only the coarser split reads it)
  }
  // Per cell: the unoccluded flux (fine midpoint grid) and the occlusion rays (coarse grid).
  const int n = options_.directSamples, m = options_.occlusionSamples;
  const std::size_t cells = omega_.size();
  unoccludedFlux_.assign(cells, 0.0);
  occlusionDirections_.reserve(cells * static_cast<std::size_t>(3 * m * m));
  // (Reserved at once: grown sample by sample, the copies and page faults were most of the
  // set-up on a fine grid, 360 × 181.)
  const std::size_t visibility = static_cast<std::size_t>(options_.visibilitySamples) * static_cast<std::size_t>(options_.visibilitySamples);
  visibilityDirections_.reserve(cells * 3 * visibility);
  visibilityWeights_.reserve(cells * visibility);
  for (std::size_t i = 0; i < grid_.cCount(); ++i) {
    for (std::size_t j = 0; j < grid_.gammaCount(); ++j) {
      const std::size_t k = i * grid_.gammaCount() + j;
      const CellBounds bounds = cellBounds(grid_, i, j);
      double sum = 0.0;
      forEachCellMidpointDirection(bounds, n, [&](const Vec3& d) { sum += lamp_.intensity(d); });
      unoccludedFlux_[k] = sum / (n * n) * omega_[k];
      forEachCellMidpointDirection(bounds, m, [&](const Vec3& d) {
        occlusionDirections_.insert(occlusionDirections_.end(),
                                    {static_cast<float>(d.x), static_cast<float>(d.y), static_cast<float>(d.z)});
      });
      forEachCellMidpointDirection(bounds, options_.visibilitySamples, [&](const Vec3& d) {
        visibilityDirections_.insert(visibilityDirections_.end(),
                                     {static_cast<float>(d.x), static_cast<float>(d.y), static_cast<float>(d.z)});
        visibilityWeights_.push_back(lamp_.intensity(d));
      });
    }
  }
  cosGammaLo_.resize(grid_.gammaCount());
  cosGammaHi_.resize(grid_.gammaCount());
  sinGammaLo_.resize(grid_.gammaCount());
  sinGammaHi_.resize(grid_.gammaCount());
  for (std::size_t j = 0; j < grid_.gammaCount(); ++j) {
    const CellBounds bounds = cellBounds(grid_, 0, j);
    cosGammaLo_[j] = std::cos(radians(bounds.gammaLoDeg));
    cosGammaHi_[j] = std::cos(radians(bounds.gammaHiDeg));
    sinGammaLo_[j] = std::sin(radians(bounds.gammaLoDeg));
    sinGammaHi_[j] = std::sin(radians(bounds.gammaHiDeg));
  }
  if (options_.exactVisibility) {
    // The horizon's azimuths: the C midpoints of the unoccluded flux's grid, n per C cell.
    std::vector<double> azimuths;
    azimuths.reserve(grid_.cCount() * static_cast<std::size_t>(n));
    for (std::size_t i = 0; i < grid_.cCount(); ++i) {
      const CellBounds bounds = cellBounds(grid_, i, 0);
      for (int a = 0; a < n; ++a) azimuths.push_back(radians(bounds.cLoDeg + (bounds.cHiDeg - bounds.cLoDeg) * (a + 0.5) / n));
    }
    horizon_ = std::make_unique<HeightFieldHorizon>(mesh_, lamp_.lamp().positionMm, std::move(azimuths), lamp_.lamp().radiusMm);
    if (!horizon_->valid()) {
      horizon_.reset();
    } else if (lamp_.lamp().distribution) {
      // A measured lamp's flux per column of the midpoint grid: a column wholly in view costs
      // no lookup.
      columnFlux_.assign(cells * static_cast<std::size_t>(n), 0.0);
      for (std::size_t i = 0; i < grid_.cCount(); ++i) {
        for (std::size_t j = 0; j < grid_.gammaCount(); ++j) {
          const std::size_t k = i * grid_.gammaCount() + j;
          const CellBounds bounds = cellBounds(grid_, i, j);
          int sample = 0;
          forEachCellMidpointDirection(bounds, n, [&](const Vec3& d) {
            columnFlux_[k * n + sample / n] += lamp_.intensity(d) * omega_[k] / (n * n);
            ++sample;
          });
        }
      }
      // Per column that straddles the horizon, the running flux of its midpoint samples from
      // cos γ_lo down, looked up once here instead of at every evaluation (measured: 60 % of a
      // measured lamp's fast evaluation went into these lookups), so that a straddling column
      // costs O(1): the samples wholly in view, plus the straddling one's leaving share.
      const std::size_t stride = static_cast<std::size_t>(n) + 1;
      samplePrefixFlux_.assign(cells * static_cast<std::size_t>(n) * stride, 0.0);
      for (std::size_t i = 0; i < grid_.cCount(); ++i) {
        const CellBounds cBounds = cellBounds(grid_, i, 0);
        for (std::size_t j = 0; j < grid_.gammaCount(); ++j) {
          const std::size_t k = i * grid_.gammaCount() + j;
          const double cosLo = cosGammaLo_[j], cosHi = cosGammaHi_[j];
          for (int a = 0; a < n; ++a) {
            const double cDeg = cBounds.cLoDeg + (cBounds.cHiDeg - cBounds.cLoDeg) * (a + 0.5) / n;
            double* prefix = &samplePrefixFlux_[(k * n + a) * stride];
            for (int b = 0; b < n; ++b) {
              const double cosGamma = cosLo + (cosHi - cosLo) * (b + 0.5) / n;
              prefix[b + 1] = prefix[b] + lamp_.intensity(directionFromCGamma(cDeg, degrees(std::acos(cosGamma)))) *
                                              omega_[k] / (n * n);
            }
          }
        }
      }
    }
  }
  computeDirect();
}

const Scene& FastSimulator::occlusionScene() {
  if (!scene_) {
    scene_ = std::make_unique<Scene>(mesh_, SceneOptions{.dynamic = true});
  } else if (sceneStale_) {
    scene_->updatePositions(mesh_.positions);
  }
  sceneStale_ = false;
  return *scene_;
}

void FastSimulator::updatePositions(const std::vector<float>& positions) {
  if (positions.size() != mesh_.positions.size()) {
    throw std::invalid_argument("FastSimulator::updatePositions: " + std::to_string(positions.size()) +
                                " coordinates for a mesh of " + std::to_string(mesh_.positions.size()));
  }
  if (positions == mesh_.positions) return;
  mesh_.positions = positions;
  sceneStale_ = true;
  computeDirect();
  if (options_.bounces > 0) {
    occlusionScene();  // evaluate() casts the reflected rays into it
    if (options_.visibilityLatticeDeg > 0.0) computeVertexLight();
  }
}

void FastSimulator::computeVertexLight() {
  const Vec3 lampPosition = lamp_.lamp().positionMm;
  const std::size_t vertices = mesh_.vertexCount();
  vertexLit_.assign(vertices, 0);
  constexpr std::size_t kVerticesPerBlock = 512;
  parallelOver((vertices + kVerticesPerBlock - 1) / kVerticesPerBlock, [&](std::size_t block) {
    for (std::size_t v = block * kVerticesPerBlock; v < std::min(vertices, (block + 1) * kVerticesPerBlock); ++v) {
      const Vec3 toVertex = mesh_.vertex(static_cast<unsigned>(v)) - lampPosition;
      const double distance = glm::length(toVertex);
      vertexLit_[v] = distance > 0.0 && litFromLamp(lampPosition, toVertex / distance, distance);
    }
  });
}

bool FastSimulator::escapesDirectly(const Vec3& origin, const Vec3& direction) const {
  const double tNear = 1e-5 * std::max(1.0, scene_->extentMm());
  return !scene_->occluded(origin, direction, tNear, std::numeric_limits<double>::infinity());
}

bool FastSimulator::litFromLamp(const Vec3& lamp, const Vec3& direction, double distanceMm) const {
  return !scene_->occluded(lamp, direction, 0.0, distanceMm * (1.0 - 1e-6));
}

bool FastSimulator::followReflections(Vec3 origin, Vec3& direction, double& carried) const {
  // Offset along the ray, not the normal: the ray leaves the mirror's lit side.
  const double tNear = 1e-5 * std::max(1.0, scene_->extentMm());
  for (int bounce = 0;; ++bounce) {
    SurfaceHit hit;
    if (!scene_->intersect(origin, direction, tNear, std::numeric_limits<double>::infinity(), hit)) return true;
    if (bounce == options_.bounces) return false;
    origin += hit.distanceMm * direction;
    const Vec3& normal = scene_->frontNormal(hit.triangle);
    direction = glm::normalize(direction - 2.0 * glm::dot(direction, normal) * normal);
    carried *= reflectance_;
  }
}

template <class Body>
void FastSimulator::parallelOver(std::size_t count, Body&& body) const {
  auto all = [&] { tbb::parallel_for(std::size_t{0}, count, [&](std::size_t i) { body(i); }); };
  if (options_.threads == 1 || count <= 1) {
    for (std::size_t i = 0; i < count; ++i) body(i);
  } else if (options_.threads <= 0) {
    all();  // the caller's arena: no arena to set up per evaluation
  } else {
    runInThreadArena(options_.threads, all);
  }
}

void FastSimulator::computeDirectFromHorizon() {
  const std::size_t cCount = grid_.cCount(), gammaCount = grid_.gammaCount();
  const int n = options_.directSamples;
  const bool isotropic = !lamp_.lamp().distribution;
  const double isotropicIntensity = lamp_.emittedFlux() / (4.0 * kPi);
  directFlux_.assign(omega_.size(), 0.0);
  for (std::size_t i = 0; i < cCount; ++i) {
    const CellBounds cBounds = cellBounds(grid_, i, 0);
    const double cStepRad = radians(cBounds.cHiDeg - cBounds.cLoDeg) / n;
    // Per azimuth a the cell's directions leave for cos γ > escapeCosine: all (for every a when
    // the largest is ≤ cos γ_hi), none (the smallest ≥ cos γ_lo) or a part. A spherical lamp:
    // all above its penumbra, none below it, the leaving share of its disc inside.
    double lowestEscape = horizon_->penumbraEndCosine(i * n), highestEscape = horizon_->penumbraStartCosine(i * n);
    for (int a = 1; a < n; ++a) {
      lowestEscape = std::min(lowestEscape, horizon_->penumbraEndCosine(i * n + a));
      highestEscape = std::max(highestEscape, horizon_->penumbraStartCosine(i * n + a));
    }
    for (std::size_t j = 0; j < gammaCount; ++j) {
      const std::size_t k = i * gammaCount + j;
      const double cosLo = cosGammaLo_[j], cosHi = cosGammaHi_[j];
      const bool whole = highestEscape <= cosHi, none = lowestEscape >= cosLo;
      if (whole) {
        directFlux_[k] = unoccludedFlux_[k];
        continue;
      }
      if (none) continue;
      // The lamp's flux in column a over cos γ ∈ [lower, upper] ⊂ [cos γ_hi, cos γ_lo].
      auto columnFlux = [&](int a, double lower, double upper) {
        if (isotropic) return isotropicIntensity * cStepRad * (upper - lower);
        const double* prefix = &samplePrefixFlux_[(k * n + a) * (n + 1)];
        auto below = [&](double cosGamma) {  // from cos γ_lo down to cosGamma
          const double position = std::clamp((cosLo - cosGamma) / (cosLo - cosHi) * n, 0.0, static_cast<double>(n));
          const int b = std::min(static_cast<int>(position), n - 1);
          return prefix[b] + (position - b) * (prefix[b + 1] - prefix[b]);
        };
        return below(lower) - below(upper);
      };
      double flux = 0.0;
      for (int a = 0; a < n; ++a) {
        const double escape = horizon_->escapeCosine(i * n + a);
        if (horizon_->lampRadius() > 0.0) {
          const double start = horizon_->penumbraStartCosine(i * n + a), end = horizon_->penumbraEndCosine(i * n + a);
          if (end >= cosLo) continue;
          // In full view above the penumbra; inside it, the lamp's flux times the mean leaving
          // share over the cell's part of the penumbra (uniform in cos γ: exact for an isotropic
          // lamp, for a measured one as long as its intensity hardly changes across the part).
          if (start < cosLo) flux += columnFlux(a, std::max(start, cosHi), cosLo);
          const double upper = std::min(start, cosLo), lower = std::max(end, cosHi);
          if (!(upper > lower)) continue;
          // (The grid's γ edges come with their sines.)
          const double sinUpper = upper == cosLo ? sinGammaLo_[j] : std::sqrt(1.0 - upper * upper);
          const double sinLower = lower == cosHi ? sinGammaHi_[j] : std::sqrt(1.0 - lower * lower);
          flux += horizon_->meanLeavingShare(i * n + a, lower, sinLower, upper, sinUpper) * columnFlux(a, lower, upper);
          continue;
        }
        if (escape >= cosLo) continue;
        if (isotropic) {
          // Exact in γ: the lamp's flux over cos γ ∈ [max(cos γ_hi, cos γ*), cos γ_lo].
          flux += isotropicIntensity * cStepRad * (cosLo - std::max(cosHi, escape));
        } else if (escape <= cosHi) {
          flux += columnFlux_[k * n + a];
        } else {
          // The column's midpoint samples above γ* (in view), and the one that straddles γ* cut
          // to its leaving part: γ* lies `position` samples below cos γ_lo, 0 < position < n.
          const double* prefix = &samplePrefixFlux_[(k * n + a) * (n + 1)];
          const double position = (cosLo - escape) / (cosLo - cosHi) * n;
          const int b = std::clamp(static_cast<int>(position), 0, n - 1);
          flux += prefix[b] + (position - b) * (prefix[b + 1] - prefix[b]);
        }
      }
      directFlux_[k] = flux;
    }
  }
  directTotal_ = 0.0;
  for (double cellFlux : directFlux_) directTotal_ += cellFlux;
}

void FastSimulator::computeDirect() {
  heightFieldHolds_ = horizon_ && horizon_->update(mesh_.positions);
  if (heightFieldHolds_) {
    computeDirectFromHorizon();
    return;
  }
  const Scene& scene = occlusionScene();
  const std::size_t cells = omega_.size();
  const std::size_t raysPerCell = static_cast<std::size_t>(options_.occlusionSamples * options_.occlusionSamples);
  const Vec3 lamp = lamp_.lamp().positionMm;
  const std::size_t refineRays = static_cast<std::size_t>(options_.visibilitySamples * options_.visibilitySamples);
  directFlux_.assign(cells, 0.0);
  // Each cell writes its own slot: the result does not depend on the thread count.
  constexpr std::size_t kCellsPerTask = 32;
  constexpr char kOpen = 0, kCovered = 1, kCrossed = 2;
  std::vector<char> coarse(cells, kCrossed);
  // Occlusion rays from the lamp, one coherent stream per batch (rtcOccluded1M); hit[r] is set
  // when ray r is stopped.
  const float origin[3] = {static_cast<float>(lamp.x), static_cast<float>(lamp.y), static_cast<float>(lamp.z)};
  auto occludedStream = [&](const float* directions, std::size_t count, std::vector<RTCRay>& rays, std::vector<char>& hit) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    rays.resize(count);
    for (std::size_t r = 0; r < count; ++r) {
      RTCRay& ray = rays[r];
      ray.org_x = origin[0];
      ray.org_y = origin[1];
      ray.org_z = origin[2];
      ray.dir_x = directions[3 * r];
      ray.dir_y = directions[3 * r + 1];
      ray.dir_z = directions[3 * r + 2];
      ray.tnear = 0.0f;
      ray.tfar = std::numeric_limits<float>::infinity();
      ray.time = 0.0f;
      ray.mask = 0xFFFFFFFFu;
      ray.id = static_cast<unsigned>(r);
      ray.flags = 0;
    }
    if (count > 0) rtcOccluded1M(scene.handle(), &context, rays.data(), static_cast<unsigned>(count), sizeof(RTCRay));
    hit.resize(count);
    for (std::size_t r = 0; r < count; ++r) hit[r] = rays[r].tfar < 0.0f;  // Embree sets tfar to −inf on a hit
  };
  parallelOver((cells + kCellsPerTask - 1) / kCellsPerTask, [&](std::size_t task) {
    const std::size_t first = task * kCellsPerTask, end = std::min(cells, (task + 1) * kCellsPerTask);
    std::vector<RTCRay> rays;
    std::vector<char> hit;
    occludedStream(occlusionDirections_.data() + 3 * first * raysPerCell, (end - first) * raysPerCell, rays, hit);
    for (std::size_t k = first; k < end; ++k) {
      std::size_t visible = 0;
      for (std::size_t r = (k - first) * raysPerCell; r < (k - first + 1) * raysPerCell; ++r) visible += !hit[r];
      coarse[k] = visible == raysPerCell ? kOpen : (visible == 0 ? kCovered : kCrossed);
    }
  });
  // A cell is taken as open or covered only when its coarse rays and its eight neighbours'
  // agree (an edge that clips a corner between the coarse rays shows in a neighbour);
  // otherwise every ray of its fine grid is tested.
  const std::size_t cCount = grid_.cCount(), gammaCount = grid_.gammaCount();
  auto uniform = [&](std::size_t i, std::size_t j) {
    const char state = coarse[i * gammaCount + j];
    if (state == kCrossed) return false;
    for (int di = -1; di <= 1; ++di) {
      const std::size_t ni = static_cast<std::size_t>(static_cast<long>(i + cCount) + di) % cCount;  // C wraps
      for (int dj = -1; dj <= 1; ++dj) {
        const long nj = static_cast<long>(j) + dj;
        if (nj < 0 || nj >= static_cast<long>(gammaCount)) continue;
        if (coarse[ni * gammaCount + static_cast<std::size_t>(nj)] != state) return false;
      }
    }
    return true;
  };
  parallelOver((cells + kCellsPerTask - 1) / kCellsPerTask, [&](std::size_t task) {
    std::vector<RTCRay> rays;
    std::vector<char> hit;
    for (std::size_t k = task * kCellsPerTask; k < std::min(cells, (task + 1) * kCellsPerTask); ++k) {
      if (uniform(k / gammaCount, k % gammaCount)) {
        directFlux_[k] = coarse[k] == kOpen ? unoccludedFlux_[k] : 0.0;
        continue;
      }
      // The cell's flux times the intensity-weighted share of its visibility grid that leaves.
      occludedStream(visibilityDirections_.data() + 3 * k * refineRays, refineRays, rays, hit);
      double visible = 0.0, total = 0.0;
      for (std::size_t r = 0; r < refineRays; ++r) {
        const double weight = visibilityWeights_[k * refineRays + r];
        total += weight;
        if (!hit[r]) visible += weight;
      }
      directFlux_[k] = total > 0.0 ? unoccludedFlux_[k] * visible / total : 0.0;
    }
  });
  directTotal_ = 0.0;
  for (double flux : directFlux_) directTotal_ += flux;
}

void FastSimulator::chooseEmitters() {
  const std::size_t triangles = mesh_.triangleCount();
  emitters_.clear();
  emitterWeight_.clear();
  if (!options_.rotationalSymmetry) {
    emitters_.resize(triangles);
    for (std::size_t t = 0; t < triangles; ++t) emitters_[t] = static_cast<std::uint32_t>(t);
    emitterWeight_.assign(triangles, 1.0);
    return;
  }
  // Plan centroids about the lamp's vertical, found again by position to within kTolerance.
  constexpr double kTolerance = 1e-3;  // mm
  const Vec3 lamp = lamp_.lamp().positionMm;
  std::vector<Vec2> centroids(triangles);
  std::map<std::pair<long long, long long>, std::vector<std::uint32_t>> buckets;
  auto bucket = [](double v) { return static_cast<long long>(std::floor(v / kTolerance)); };
  for (std::size_t t = 0; t < triangles; ++t) {
    Vec3 sum(0.0);
    for (int v = 0; v < 3; ++v) sum += mesh_.vertex(mesh_.indices[3 * t + v]);
    centroids[t] = Vec2(sum.x / 3.0 - lamp.x, sum.y / 3.0 - lamp.y);
    buckets[{bucket(centroids[t].x), bucket(centroids[t].y)}].push_back(static_cast<std::uint32_t>(t));
  }
  auto find = [&](Vec2 p) -> long long {
    const long long bx = bucket(p.x), by = bucket(p.y);
    for (long long dx = -1; dx <= 1; ++dx) {
      for (long long dy = -1; dy <= 1; ++dy) {
        auto it = buckets.find({bx + dx, by + dy});
        if (it == buckets.end()) continue;
        for (std::uint32_t t : it->second) {
          if (glm::length(centroids[t] - p) <= kTolerance) return t;
        }
      }
    }
    return -1;
  };
  // The square's symmetries about the vertical (the identity first), kept when they map every
  // centroid onto one: they form a group, and each orbit of it is found from any member.
  const std::array<std::array<double, 4>, 8> square{{{1, 0, 0, 1}, {0, -1, 1, 0}, {-1, 0, 0, -1}, {0, 1, -1, 0},
                                                     {1, 0, 0, -1}, {-1, 0, 0, 1}, {0, 1, 1, 0}, {0, -1, -1, 0}}};
  std::vector<std::vector<long long>> images;  // per kept symmetry, the image of each triangle
  for (const auto& m : square) {
    std::vector<long long> image(triangles);
    bool kept = true;
    for (std::size_t t = 0; t < triangles && kept; ++t) {
      const Vec2 c = centroids[t];
      image[t] = find(Vec2(m[0] * c.x + m[1] * c.y, m[2] * c.x + m[3] * c.y));
      kept = image[t] >= 0;
    }
    if (kept) images.push_back(std::move(image));
  }
  std::vector<bool> assigned(triangles, false);
  for (std::size_t t = 0; t < triangles; ++t) {
    if (assigned[t]) continue;
    double size = 0.0;
    for (const std::vector<long long>& image : images) {
      const std::size_t member = static_cast<std::size_t>(image[t]);
      if (!assigned[member]) {
        assigned[member] = true;
        size += 1.0;
      }
    }
    emitters_.push_back(static_cast<std::uint32_t>(t));
    emitterWeight_.push_back(size);
  }
}

double FastSimulator::depositReflected(std::size_t firstEmitter, std::size_t endEmitter,
                                       std::vector<double>& cellFlux, double& left) const {
  const double factor = reflectance_;
  const Vec3 lampPosition = lamp_.lamp().positionMm;
  const bool isotropic = !lamp_.lamp().distribution;
  const double isotropicIntensity = lamp_.emittedFlux() / (4.0 * kPi);
  const int maxSubdivision = options_.subdivision;
  const double footprintRad = options_.footprintCells * smallestGammaStepRad_;
  const double subtriangleRad = radians(options_.maxSubtriangleDeg);
  const int splitLimit = subtriangleRad > 0.0 ? std::max(maxSubdivision, FastOptions::kMaxSplit) : maxSubdivision;
  double total = 0.0;

  const bool visibility = options_.bounces > 0;
  struct SubSample {
    Vec3 direction;
    double distance;  // mm from the lamp
    double weight;
    double spread;  // sr added to the footprint: a spherical lamp's mirror image (0 for a point)
    double u, v;    // barycentric: the sample is a + u (b − a) + v (c − a)
    double intensity;  // cd: the lamp's, over the sub-triangle
  };
  // With visibility, a coarser lattice's points as the lamp sees them (see below): per point
  // kLit, and once asked kEscapeKnown with kEscapes.
  enum : unsigned char { kLit = 1, kEscapeKnown = 2, kEscapes = 4 };
  thread_local std::vector<unsigned char> pointState;
  const double shortcutAngleRad = options_.visibilityLatticeDeg * kPi / 180.0;
  const double lampRadius = lamp_.lamp().radiusMm;
  // At most splitLimit² samples per triangle; no allocation per evaluation.
  thread_local std::vector<SubSample> samples;
  samples.resize(static_cast<std::size_t>(splitLimit * splitLimit));
  // A measured lamp is read at the split's points too (once a triangle, when asked): where the
  // corners of a sub-triangle disagree with its centroid by more than kSteepIntensity, or the
  // sub-triangle straddles an edge of the lamp's lit γ range, its intensity is the mean over it
  // (LampSampler::meanIntensity, kMeanSplit² pieces) instead of the centroid's. A lamp file
  // stored to 90° in 2.5° steps lights to 91.25°; the split's centroids missed that band and
  // the fast method intercepted 13 % less than the tracer on every lattice (a border facet
  // spans it whatever the resolution); a lamp falling from 241 to 99 cd over 5° lost 6 % more.
  constexpr double kSteepIntensity = 0.05;
  constexpr int kMeanSplit = 4;
  const double litLo = lamp_.litGammaLo(), litHi = lamp_.litGammaHi();
  thread_local std::vector<double> pointIntensity;
  pointIntensity.resize(static_cast<std::size_t>((splitLimit + 1) * (splitLimit + 1)));

  for (std::size_t e = firstEmitter; e < endEmitter; ++e) {
    const std::size_t t = emitters_[e];
    const double orbit = emitterWeight_[e];
    // A triangle whose corners have not moved since it was last computed adds what it added
    // then, replayed in the same order: the same sums bit for bit as computing it again.
    TriangleCache& cache = triangleCache_[t];
    std::array<float, 9> corners;
    for (int v = 0; v < 3; ++v) {
      const float* position = &mesh_.positions[3 * static_cast<std::size_t>(mesh_.indices[3 * t + v])];
      corners[3 * v] = position[0];
      corners[3 * v + 1] = position[1];
      corners[3 * v + 2] = position[2];
    }
    const bool moved = cache.corners != corners;
    if (cache.recorded && !moved && (cache.heightField || !heightFieldHolds_)) {
      for (double flux : cache.sampleFlux) total += flux;
      for (const CellSplatter::Deposit& deposit : cache.deposits) cellFlux[deposit.cell] += deposit.flux;
      continue;  // (replayed only when bounces = 0, where what leaves is R × intercepted)
    }
    // Recording costs ~15 % of a triangle's time: a triangle that moved at each of its last
    // two evaluations (all of them do in a conic start) is computed without it until it stays.
    cache.movedInARow = moved ? std::min(cache.movedInARow + 1, 2) : 0;
    cache.corners = corners;
    cache.recorded = cache.movedInARow < 2 && !visibility && options_.replay;
    cache.heightField = heightFieldHolds_;
    cache.sampleFlux.clear();
    cache.deposits.clear();
    const bool record = cache.recorded;

    const Vec3 a = mesh_.vertex(mesh_.indices[3 * t]) - lampPosition;
    const Vec3 b = mesh_.vertex(mesh_.indices[3 * t + 1]) - lampPosition;
    const Vec3 c = mesh_.vertex(mesh_.indices[3 * t + 2]) - lampPosition;
    Vec3 normal = glm::cross(b - a, c - a);
    const double doubleArea = glm::length(normal);
    if (!(doubleArea > 0.0)) continue;
    normal /= doubleArea;
    // Lit from behind: under a height field's hypotheses (HeightFieldHorizon: the lamp inside
    // its plan and under it, the border at z = 0, every z >= 0) a lamp ray that reaches a
    // triangle's upper side has crossed the surface before (z is monotone along it: at the
    // border, or where it ends, it is above the surface it started under), so a triangle whose
    // upper side faces the whole lamp gets no light. The paper's method lit it: on circle.json's
    // target, its paraboloid clamped flat to 0 beyond r = 63 mm, 1 532 lm of a 1 500 lm lamp
    // were direct or intercepted and 29.6 lm left upward, where the tracer finds none.
    if (heightFieldHolds_ && normal.z != 0.0) {
      const double lampAbove = -glm::dot(normal.z > 0.0 ? normal : -normal, a);  // along the upward normal
      if (lampAbove > lampRadius) {
        cache.recorded = false;  // (never replayed: the hypotheses may not hold next time)
        continue;
      }
    }
    const double solidAngle = triangleSolidAngle(a, b, c);
    if (!(solidAngle > 0.0)) continue;
    // The split: fixed, or just fine enough for the footprints to stay footprintCells wide;
    // with maxSubtriangleDeg, fine enough for the sub-triangles to stay that narrow.
    int m = splitFor(solidAngle, subtriangleRad > 0.0 ? angleAcross(a, b, c) : 0.0, maxSubdivision, footprintRad,
                     subtriangleRad, splitLimit);
    if (lampRadius > 0.0 && !visibility) {
      // A spherical lamp blurs every footprint by its image, at least √3 ρ across with ρ seen
      // from the triangle's farthest corner: samples closer than half that add nothing a
      // coarser split does not (the footprint keeps the triangle's whole solid angle).
      // Not with visibility: there each sample's shadow test and reflected path stand for its
      // part of the triangle, and a tooth's shadow or a neighbour in the way changes across a
      // triangle at its own scale, not the blur's (one sample per triangle on the 64 × 64
      // circle's saw-tooth target: 47 lm, 5 %, more light intercepted than the tracer finds,
      // Error_2 against a 2 M-ray trace 66.1; the full split: 0.1 %, 29.5).
      const double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
      const double blur = std::sqrt(3.0) * std::asin(std::min(1.0, lampRadius / std::max({la, lb, lc})));
      // Near a pole the splatter deposits a footprint as the disc of its variance, whose
      // peak falls short of the true one (the lamp's disc blurred by the sub-triangle) by
      // ρ² / (ρ² + s² / 3): the triangles whose light lands there are split five times finer
      // than the blur (a 1 % shortfall) — measured on the 64 × 64 circle's paraboloid, 100 → 48
      // against a 4 M-ray trace (at half the blur everywhere).
      double finest = 0.5;
      if (options_.poleDisc) {
        const Vec3 towardCentroid = glm::normalize(a + b + c);
        const double nearestRho = std::asin(std::min(1.0, lampRadius / std::min({la, lb, lc})));
        const double reach = std::sqrt(solidAngle) + 2.0 * std::sqrt(solidAngle / 3.0 + nearestRho * nearestRho);
        if (splatter_.nearPole(towardCentroid - 2.0 * glm::dot(towardCentroid, normal) * normal, reach)) finest = 0.2;
      }
      m = std::clamp(static_cast<int>(std::ceil(std::sqrt(solidAngle) / (finest * blur))), 1, m);
    }
    const double inverseM = 1.0 / m;
    // With visibility, the lamp's and the reflected rays are cast at the points of a coarser
    // split, level b × b, whose sub-triangles the lamp sees at most visibilityLatticeDeg across
    // (b = 1: the triangle's corners, whose lamp rays computeVertexLight cast once per vertex):
    // a sample in a sub-triangle none of whose corners the lamp sees is dark, one in a
    // sub-triangle whose corners it all sees is lit without a ray of its own, and when besides
    // the light each of those corners reflects leaves unblocked, the sample's light leaves
    // too; other samples cast their own rays. (A shadow or an obstacle that reaches into a
    // sub-triangle or its reflected beam without touching a corner or a corner's ray is missed:
    // see FastOptions::bounces for what that costs.) Only when b < m: otherwise the samples'
    // own rays are as few.
    int level = 0;
    if (visibility && shortcutAngleRad > 0.0) {
      const Vec3 ua = glm::normalize(a), ub = glm::normalize(b), uc = glm::normalize(c);
      const double across =
          std::acos(std::clamp(std::min({glm::dot(ua, ub), glm::dot(ub, uc), glm::dot(uc, ua)}), -1.0, 1.0));
      const int coarse = std::max(1, static_cast<int>(std::ceil(across / shortcutAngleRad)));
      if (coarse < m) level = coarse;
    }
    const int side = level + 1;
    if (level > 0) {
      pointState.assign(static_cast<std::size_t>(side * side), 0);
      const unsigned* corner = &mesh_.indices[3 * t];
      for (int i = 0; i <= level; ++i) {
        for (int j = 0; i + j <= level; ++j) {
          bool lit;
          if (level == 1) {
            lit = vertexLit_[corner[i == 1 ? 1 : j == 1 ? 2 : 0]];
          } else {
            const Vec3 p = a + (static_cast<double>(i) / level) * (b - a) + (static_cast<double>(j) / level) * (c - a);
            const double distance = glm::length(p);
            lit = distance > 0.0 && litFromLamp(lampPosition, p / distance, distance);
          }
          if (lit) pointState[static_cast<std::size_t>(i * side + j)] = kLit;
        }
      }
    }
    // Whether the light point (i, j) reflects leaves unblocked (cast once, when first asked).
    auto escapes = [&](int i, int j) {
      unsigned char& state = pointState[static_cast<std::size_t>(i * side + j)];
      if (!(state & kEscapeKnown)) {
        const Vec3 p = a + (static_cast<double>(i) / level) * (b - a) + (static_cast<double>(j) / level) * (c - a);
        const Vec3 d = glm::normalize(p);
        state |= kEscapeKnown;
        if (escapesDirectly(lampPosition + p, d - 2.0 * glm::dot(d, normal) * normal)) state |= kEscapes;
      }
      return (state & kEscapes) != 0;
    };
    // Sub-triangle centroids of the regular m × m split, in barycentric steps of 1/m:
    // "upright" ones at (i + 1/3, j + 1/3), "inverted" ones at (i + 2/3, j + 2/3).
    const Vec3 stepU = (b - a) * inverseM, stepV = (c - a) * inverseM;
    const double planeDistance = std::abs(glm::dot(a, normal));
    double weightSum = 0.0;
    std::size_t count = 0;
    if (!isotropic) std::fill(pointIntensity.begin(), pointIntensity.end(), -1.0);
    // The lamp's intensity over the sub-triangle whose centroid p is (see above).
    auto subIntensity = [&](int i, int j, bool inverted, const Vec3& direction) {
      const double centre = lamp_.intensity(direction);
      const std::array<std::array<int, 2>, 3> points =
          inverted ? std::array<std::array<int, 2>, 3>{{{i + 1, j}, {i, j + 1}, {i + 1, j + 1}}}
                   : std::array<std::array<int, 2>, 3>{{{i, j}, {i + 1, j}, {i, j + 1}}};
      std::array<Vec3, 3> corner;
      bool uneven = false;
      double gammaMin = kPi, gammaMax = 0.0;
      for (int k = 0; k < 3; ++k) {
        corner[static_cast<std::size_t>(k)] = a + static_cast<double>(points[static_cast<std::size_t>(k)][0]) * stepU +
                                              static_cast<double>(points[static_cast<std::size_t>(k)][1]) * stepV;
        const Vec3& q = corner[static_cast<std::size_t>(k)];
        const double gamma = std::acos(std::clamp(-q.z / glm::length(q), -1.0, 1.0));
        gammaMin = std::min(gammaMin, gamma);
        gammaMax = std::max(gammaMax, gamma);
        double& value = pointIntensity[static_cast<std::size_t>(points[static_cast<std::size_t>(k)][0] * (m + 1) +
                                                                points[static_cast<std::size_t>(k)][1])];
        if (value < 0.0) value = lamp_.intensity(q);
        uneven = uneven || std::abs(value - centre) > kSteepIntensity * centre;
      }
      const bool straddles = (litLo > 0.0 && gammaMin < litLo && litLo < gammaMax) ||
                             (litHi < kPi && gammaMin < litHi && litHi < gammaMax);
      return uneven || straddles ? lamp_.meanIntensity(corner[0], corner[1], corner[2], kMeanSplit) : centre;
    };
    for (int i = 0; i < m; ++i) {
      for (int j = 0; i + j < m; ++j) {
        for (int inverted = 0; inverted < 2; ++inverted) {
          if (inverted && i + j + 1 >= m) continue;
          const double offset = inverted ? 2.0 / 3.0 : 1.0 / 3.0;
          Vec3 p = a + (i + offset) * stepU + (j + offset) * stepV;
          double distanceSquared = glm::dot(p, p);
          double inverseDistance = 1.0 / std::sqrt(distanceSquared);
          // dω = cos θ dA / r² with cos θ = planeDistance / r.
          double weight = planeDistance * inverseDistance / distanceSquared;
          double spread = 0.0;
          if (lampRadius > 0.0) {
            // The lamp seen from p: a disc of angular radius ρ; so is its image in the mirror.
            // A footprint square of side s convolved with that disc has per-axis variance
            // s²/12 + ρ²/4: the square of the same variance has side² s² + 3ρ².
            const double rho = std::asin(std::min(1.0, lampRadius * inverseDistance));
            spread = 3.0 * rho * rho;
          }
          const Vec3 direction = p * inverseDistance;
          samples[count++] = {direction, distanceSquared * inverseDistance, weight, spread, (i + offset) * inverseM,
                              (j + offset) * inverseM,
                              isotropic ? isotropicIntensity : subIntensity(i, j, inverted != 0, direction)};
          weightSum += weight;
        }
      }
    }
    if (!(weightSum > 0.0)) {
      // The lamp lies in the triangle's plane: spread the (zero-measure) solid angle evenly.
      for (std::size_t k = 0; k < count; ++k) samples[k].weight = 1.0;  // (spread kept)
      weightSum = static_cast<double>(count);
    }
    const double scale = solidAngle / weightSum;
    for (std::size_t k = 0; k < count; ++k) {
      const Vec3& d = samples[k].direction;
      const double flux = orbit * samples[k].intensity * samples[k].weight * scale;
      // With visibility: lit only when the lamp sees the centroid (a tooth in front shadows it).
      bool litKnown = false, leaves = false;
      if (level > 0) {
        // The coarse sub-triangle the sample lies in, and its corners.
        const double u = samples[k].u * level, v = samples[k].v * level;
        const int i = std::min(static_cast<int>(u), level - 1), j = std::min(static_cast<int>(v), level - 1);
        const bool inverted = (u - i) + (v - j) > 1.0 && i + j + 1 < level;
        const std::array<std::array<int, 2>, 3> points =
            inverted ? std::array<std::array<int, 2>, 3>{{{i + 1, j}, {i, j + 1}, {i + 1, j + 1}}}
                     : std::array<std::array<int, 2>, 3>{{{i, j}, {i + 1, j}, {i, j + 1}}};
        int lit = 0;
        for (const auto& point : points) lit += pointState[static_cast<std::size_t>(point[0] * side + point[1])] & kLit;
        if (lit == 0) continue;
        litKnown = lit == 3;
        leaves = litKnown && escapes(points[0][0], points[0][1]) && escapes(points[1][0], points[1][1]) &&
                 escapes(points[2][0], points[2][1]);
      }
      if (visibility && !litKnown && !litFromLamp(lampPosition, d, samples[k].distance)) continue;
      total += flux;
      Vec3 mirrored = d - 2.0 * glm::dot(d, normal) * normal;
      double carried = factor * flux;
      if (visibility && !leaves && !followReflections(lampPosition + samples[k].distance * d, mirrored, carried)) continue;
      const double footprint = samples[k].weight * scale + samples[k].spread;
      left += carried;
      if (record) {
        cache.sampleFlux.push_back(flux);
        splatter_.splat(mirrored, footprint, carried, cellFlux, cache.deposits);
      } else {
        splatter_.splat(mirrored, footprint, carried, cellFlux);
      }
    }
  }
  return total;
}

FastResult FastSimulator::evaluate() const {
  // (The direct light is added first, or after the orbits' light has been spread over C.)
  const bool averaged = options_.rotationalSymmetry;
  std::vector<double> cellFlux = averaged ? std::vector<double>(directFlux_.size(), 0.0) : directFlux_;
  // Reflected light: fixed blocks of triangles in parallel, each into its own buffer, added
  // in block order (deterministic for any thread count).
  const std::size_t triangles = emitters_.size();
  const std::size_t blocks = (triangles + kTrianglesPerBlock - 1) / kTrianglesPerBlock;
  std::vector<std::vector<double>> blockFlux(blocks);
  std::vector<double> blockIntercepted(blocks, 0.0), blockLeft(blocks, 0.0);
  auto depositBlock = [&](std::size_t block) {
    blockFlux[block].assign(cellFlux.size(), 0.0);
    blockIntercepted[block] = depositReflected(block * kTrianglesPerBlock, std::min(triangles, (block + 1) * kTrianglesPerBlock),
                                               blockFlux[block], blockLeft[block]);
  };
  parallelOver(blocks, depositBlock);
  double intercepted = 0.0, left = 0.0;
  for (std::size_t block = 0; block < blocks; ++block) {
    for (std::size_t k = 0; k < cellFlux.size(); ++k) cellFlux[k] += blockFlux[block][k];
    intercepted += blockIntercepted[block];
    left += blockLeft[block];
  }
  if (averaged) {
    // The orbits' light, spread evenly over C, row by row.
    const std::size_t cCount = grid_.cCount(), gammaCount = grid_.gammaCount();
    for (std::size_t j = 0; j < gammaCount; ++j) {
      double flux = 0.0, omega = 0.0;
      for (std::size_t i = 0; i < cCount; ++i) {
        flux += cellFlux[i * gammaCount + j];
        omega += omega_[i * gammaCount + j];
      }
      const double perSteradian = omega > 0.0 ? flux / omega : 0.0;
      for (std::size_t i = 0; i < cCount; ++i) cellFlux[i * gammaCount + j] = perSteradian * omega_[i * gammaCount + j];
    }
    for (std::size_t k = 0; k < cellFlux.size(); ++k) cellFlux[k] += directFlux_[k];
  }
  FastResult result;
  result.farField = grid_;
  result.farField.unit = IntensityUnit::Candela;
  for (std::size_t k = 0; k < cellFlux.size(); ++k) result.farField.values[k] = std::max(0.0, cellFlux[k]) / omega_[k];
  correctPoles(result.farField);
  result.directFlux = directTotal_;
  result.reflectedFlux = options_.bounces > 0 ? left : reflectance_ * intercepted;
  result.interceptedFlux = intercepted;
  return result;
}

FastResult fastFarField(const TriangleMeshView& mesh, const Lamp& lamp, double reflectance, const CGammaMatrix& grid,
                        const FastOptions& options) {
  FastOptions once = options;
  once.replay = false;  // (nothing to replay: the records only cost memory, on a fine grid gigabytes)
  return FastSimulator(mesh, lamp, reflectance, grid, once).evaluate();
}

FastSplitCheck checkFastSplit(const TriangleMeshView& mesh, const Lamp& lamp, double reflectance, const CGammaMatrix& grid,
                              const FastOptions& options, const CGammaMatrix& farField) {
  const auto begin = std::chrono::steady_clock::now();
  FastSplitCheck check;
  check.spacingDeg = 180.0;
  for (std::size_t j = 1; j < grid.gammaCount(); ++j) {
    check.spacingDeg = std::min(check.spacingDeg, grid.gammaAngles[j] - grid.gammaAngles[j - 1]);
  }
  const SplitCoarseness coarseness = splitCoarseness(mesh, lamp, options, check.spacingDeg);
  check.widestDeg = coarseness.widestDeg;
  if (coarseness.shareWider < 0.05) return check;
  FastOptions finer = options;
  finer.maxSubtriangleDeg = std::max(0.1, 0.5 * check.spacingDeg);
  if (options.maxSubtriangleDeg > 0.0) finer.maxSubtriangleDeg = std::min(finer.maxSubtriangleDeg, options.maxSubtriangleDeg);
  const SplitCoarseness finerCost = splitCoarseness(mesh, lamp, finer, check.spacingDeg);
  check.finerWidestDeg = finerCost.widestDeg;
  check.finerPieceRatio = finerCost.samples / std::max(1.0, coarseness.samples);
  constexpr std::size_t kMaxCells = std::size_t{1} << 18;
  constexpr double kMaxPieces = 16777216.0;
  if (finerCost.samples <= coarseness.samples) {
    // No finer: 64 a side at most, or the lamp's blur. Said when the key asked for finer pieces
    // than these (a lamp's blur alone coarsens on purpose: its image blurs finer samples together).
    if (options.maxSubtriangleDeg > 0.0 && coarseness.widestDeg > options.maxSubtriangleDeg * 1.001) {
      char why[200];
      std::snprintf(why, sizeof why, "fast_subtriangle_deg %g is not reached: the pieces stay up to %.3g deg across (64 a side "
                    "at most, or the lamp's blur)", options.maxSubtriangleDeg, coarseness.widestDeg);
      check.skipped = why;
    }
    return check;
  }
  if (grid.values.size() > kMaxCells) {
    check.skipped = "not checked on a grid of over 262144 cells (a second evaluation would cost as much as the first)";
  } else if (finerCost.samples > kMaxPieces) {
    check.skipped = "not checked: a finer split would take over 16777216 pieces";
  }
  if (!check.skipped.empty()) return check;
  const CGammaMatrix reference = fastFarField(mesh, lamp, reflectance, grid, finer).farField;
  const std::vector<double> omega = cellSolidAngles(grid);
  double difference = 0.0, norm = 0.0, peak = 0.0;
  for (std::size_t k = 0; k < omega.size(); ++k) {
    difference += omega[k] * (farField.values[k] - reference.values[k]) * (farField.values[k] - reference.values[k]);
    norm += omega[k] * reference.values[k] * reference.values[k];
    peak = std::max(peak, reference.values[k]);
  }
  check.checked = true;
  check.relativeChange = norm > 0.0 ? std::sqrt(difference / norm) : 0.0;
  double worst = -1.0;
  for (std::size_t i = 0; i < grid.cCount(); ++i) {
    for (std::size_t j = 0; j < grid.gammaCount(); ++j) {
      const double finerCd = reference.at(i, j), cd = farField.at(i, j);
      if (!(finerCd >= 0.1 * peak) || !(peak > 0.0)) continue;
      // Only cells at least as wide as the finer pieces (a cell next to the pole, an arc of its C
      // step narrower than a piece, is grained in the finer far field too: 9 % at 5 degrees with
      // 1 degree pieces on a 10 degree C step); a pole's cap is a disc.
      const CellBounds b = cellBounds(grid, i, j);
      const bool cap = b.gammaLoDeg <= 0.0 || b.gammaHiDeg >= 180.0;
      const double across =
          cap ? 2.0 * (b.gammaHiDeg - b.gammaLoDeg)
              : std::min(b.gammaHiDeg - b.gammaLoDeg,
                         (b.cHiDeg - b.cLoDeg) * std::sin(radians(0.5 * (b.gammaLoDeg + b.gammaHiDeg))));
      if (across < finer.maxSubtriangleDeg) continue;
      const double moved = std::abs(cd - finerCd) / finerCd;
      if (moved > worst) {
        worst = moved;
        check.worstC = grid.cAngles[i];
        check.worstGamma = grid.gammaAngles[j];
        check.worstCd = cd;
        check.worstFinerCd = finerCd;
      }
    }
  }
  check.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  return check;
}

}  // namespace reflector
