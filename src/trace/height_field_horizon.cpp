#include "trace/height_field_horizon.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace reflector {

namespace {

double cross2(const Vec2& a, const Vec2& b) { return a.x * b.y - a.y * b.x; }

double wrapAngle(double angle) {
  angle = std::fmod(angle, 2.0 * kPi);
  return angle < 0.0 ? angle + 2.0 * kPi : angle;
}

// Boundary vertices may sit this far from z = 0 (mm) and still count as on it.
constexpr double kBoundaryHeightToleranceMm = 1e-6;

}  // namespace

HeightFieldHorizon::HeightFieldHorizon(const TriangleMeshView& mesh, const Vec3& lampMm, std::vector<double> azimuthsRad,
                                       double lampRadiusMm)
    : lamp_(lampMm), azimuths_(std::move(azimuthsRad)), indices_(mesh.indices) {
  if (!(lampRadiusMm >= 0.0) || !std::isfinite(lampRadiusMm)) {
    throw std::invalid_argument("HeightFieldHorizon: the lamp's radius must be finite and >= 0");
  }
  lampRadius_ = lampRadiusMm;
  build(mesh.positions);
}

double HeightFieldHorizon::discShareBelow(double t) {
  if (t >= 1.0) return 1.0;
  if (t <= -1.0) return 0.0;
  return 1.0 - (approximateArccosine(t) - t * std::sqrt(1.0 - t * t)) / kPi;
}

double HeightFieldHorizon::discShareIntegral(double t) {
  if (t >= 1.0) return t;
  if (t <= -1.0) return 0.0;
  const double arcsine = 0.5 * kPi - approximateArccosine(t);
  return 0.5 * t + (t * arcsine + std::sqrt(1.0 - t * t) * (2.0 + t * t) / 3.0) / kPi;
}

const std::vector<double> HeightFieldHorizon::integralTable_ = [] {
  std::vector<double> values(kIntegralIntervals + 1);
  for (int k = 0; k <= kIntegralIntervals; ++k) values[k] = discShareIntegral(-1.0 + 2.0 * k / kIntegralIntervals);
  return values;
}();

double HeightFieldHorizon::leavingShare(std::size_t s, double cosGamma) const {
  if (cosGamma >= penumbraStart_[s]) return 1.0;
  if (cosGamma <= penumbraEnd_[s]) return 0.0;
  return discShareBelow(margin(s, cosGamma, std::sqrt(std::max(0.0, 1.0 - cosGamma * cosGamma))) / lampRadius_);
}

double HeightFieldHorizon::meanLeavingShare(std::size_t s, double lower, double upper) const {
  return meanLeavingShare(s, lower, std::sqrt(std::max(0.0, 1.0 - lower * lower)), upper,
                          std::sqrt(std::max(0.0, 1.0 - upper * upper)));
}

void HeightFieldHorizon::build(const std::vector<float>& positions) {
  valid_ = false;
  crossings_.clear();
  boundaryVertices_.clear();
  const std::size_t vertexCount = positions.size() / 3, triangleCount = indices_.size() / 3;
  xy_.resize(2 * vertexCount);
  for (std::size_t v = 0; v < vertexCount; ++v) {
    xy_[2 * v] = positions[3 * v];
    xy_[2 * v + 1] = positions[3 * v + 1];
  }
  const std::size_t azimuthCount = azimuths_.size();
  firstCrossing_.assign(azimuthCount + 1, 0);
  boundaryDistance_.assign(azimuthCount, 0.0);
  escapeCotangent_.assign(azimuthCount, 0.0);
  escapeCosine_.assign(azimuthCount, 0.0);
  penumbraStart_.assign(lampRadius_ > 0.0 ? azimuthCount : 0, 0.0);
  penumbraEnd_.assign(lampRadius_ > 0.0 ? azimuthCount : 0, 0.0);
  firstPenumbraEdge_.assign(azimuthCount + 1, 0);
  penumbraEdges_.clear();
  if (triangleCount == 0 || !std::isfinite(lamp_.x) || !std::isfinite(lamp_.y) || !std::isfinite(lamp_.z)) return;
  const Vec2 lampXy(lamp_.x, lamp_.y);
  // Positions relative to the lamp's (x, y), and the scale for tolerances.
  std::vector<Vec2> planar(vertexCount);
  double scale = 0.0;
  for (std::size_t v = 0; v < vertexCount; ++v) {
    planar[v] = Vec2(xy_[2 * v], xy_[2 * v + 1]) - lampXy;
    scale = std::max({scale, std::abs(planar[v].x), std::abs(planar[v].y)});
  }
  if (!(scale > 0.0)) return;

  // 1. Every triangle projects with one orientation and a positive area.
  int orientation = 0;
  for (std::size_t t = 0; t < triangleCount; ++t) {
    const Vec2 &a = planar[indices_[3 * t]], &b = planar[indices_[3 * t + 1]], &c = planar[indices_[3 * t + 2]];
    const double doubleArea = cross2(b - a, c - a);
    if (!(std::abs(doubleArea) > 1e-12 * scale * scale)) return;
    const int sign = doubleArea > 0.0 ? 1 : -1;
    if (orientation == 0) orientation = sign;
    if (sign != orientation) return;
  }

  // 2. Edges: shared by two triangles in opposite directions, or on the boundary (one).
  struct DirectedEdge {
    std::uint64_t key;  // (min, max) vertex pair
    unsigned from, to;
  };
  std::vector<DirectedEdge> directed;
  directed.reserve(3 * triangleCount);
  for (std::size_t t = 0; t < triangleCount; ++t) {
    for (int e = 0; e < 3; ++e) {
      const unsigned from = indices_[3 * t + e], to = indices_[3 * t + (e + 1) % 3];
      const std::uint64_t lo = std::min(from, to), hi = std::max(from, to);
      directed.push_back({lo << 32 | hi, from, to});
    }
  }
  std::sort(directed.begin(), directed.end(), [](const DirectedEdge& a, const DirectedEdge& b) { return a.key < b.key; });
  struct Edge {
    unsigned a, b;
    bool boundary;
  };
  std::vector<Edge> edges;
  std::vector<char> onBoundary(vertexCount, 0);
  for (std::size_t first = 0; first < directed.size();) {
    std::size_t end = first + 1;
    while (end < directed.size() && directed[end].key == directed[first].key) ++end;
    if (end - first > 2) return;  // non-manifold
    if (end - first == 2 && directed[first].from == directed[first + 1].from) return;  // inconsistent orientation
    const bool boundary = end - first == 1;
    edges.push_back({directed[first].from, directed[first].to, boundary});
    if (boundary) onBoundary[directed[first].from] = onBoundary[directed[first].to] = 1;
    first = end;
  }
  for (std::size_t v = 0; v < vertexCount; ++v) {
    if (onBoundary[v]) boundaryVertices_.push_back(static_cast<unsigned>(v));
  }

  // 3. The triangle under the lamp (the lamp is at the origin of `planar`).
  bool found = false;
  for (std::size_t t = 0; t < triangleCount && !found; ++t) {
    const unsigned i0 = indices_[3 * t], i1 = indices_[3 * t + 1], i2 = indices_[3 * t + 2];
    const Vec2 &a = planar[i0], &b = planar[i1], &c = planar[i2];
    const double doubleArea = cross2(b - a, c - a);
    const double w0 = cross2(b, c) / doubleArea, w1 = cross2(c, a) / doubleArea, w2 = cross2(a, b) / doubleArea;
    const double tolerance = -1e-12;
    if (w0 >= tolerance && w1 >= tolerance && w2 >= tolerance) {
      lampTriangle_[0] = i0, lampTriangle_[1] = i1, lampTriangle_[2] = i2;
      lampWeights_[0] = w0, lampWeights_[1] = w1, lampWeights_[2] = w2;
      found = true;
    }
  }
  if (!found) return;

  // 4. Where each azimuth's half-line crosses each edge: the azimuths sorted, each edge's
  // angular span from the lamp searched among them.
  std::vector<std::pair<double, std::size_t>> sorted(azimuthCount);
  std::vector<Vec2> unit(azimuthCount);
  for (std::size_t s = 0; s < azimuthCount; ++s) {
    sorted[s] = {wrapAngle(azimuths_[s]), s};
    unit[s] = Vec2(std::cos(azimuths_[s]), std::sin(azimuths_[s]));
  }
  std::sort(sorted.begin(), sorted.end());
  struct Found {
    std::size_t azimuth;
    Crossing crossing;
    double distance;
    bool boundary;
  };
  std::vector<Found> hits;
  constexpr double kAngleSlack = 1e-9;  // rad: the exact test below decides
  auto visitArc = [&](double from, double length, auto&& visit) {
    const double lo = wrapAngle(from - kAngleSlack), hi = lo + length + 2.0 * kAngleSlack;
    auto it = std::lower_bound(sorted.begin(), sorted.end(), std::make_pair(lo, std::size_t{0}));
    for (; it != sorted.end() && it->first <= hi; ++it) visit(it->second);
    if (hi >= 2.0 * kPi) {
      for (it = sorted.begin(); it != sorted.end() && it->first <= hi - 2.0 * kPi; ++it) visit(it->second);
    }
  };
  for (const Edge& edge : edges) {
    const Vec2 &p = planar[edge.a], &q = planar[edge.b];
    const double spanSine = cross2(p, q);
    // An edge on a line through the lamp: its points are other edges' end points.
    if (!(std::abs(spanSine) > 1e-12 * glm::length(p) * glm::length(q))) continue;
    const double start = spanSine > 0.0 ? std::atan2(p.y, p.x) : std::atan2(q.y, q.x);
    const double length = std::atan2(std::abs(spanSine), glm::dot(p, q));
    visitArc(start, length, [&](std::size_t s) {
      const Vec2& u = unit[s];
      const double denominator = cross2(u, q - p);
      if (denominator == 0.0) return;
      const double weight = cross2(p, u) / denominator, distance = spanSine / denominator;
      if (weight < -1e-9 || weight > 1.0 + 1e-9 || !(distance > 1e-9 * scale)) return;
      hits.push_back({s, Crossing{edge.a, edge.b, std::clamp(weight, 0.0, 1.0), 1.0 / distance, distance}, distance, edge.boundary});
    });
  }
  // The first boundary crossing ends each half-line; the interior crossings before it count.
  std::vector<double> boundary(azimuthCount, std::numeric_limits<double>::infinity());
  for (const Found& hit : hits) {
    if (hit.boundary) boundary[hit.azimuth] = std::min(boundary[hit.azimuth], hit.distance);
  }
  for (std::size_t s = 0; s < azimuthCount; ++s) {
    if (!std::isfinite(boundary[s])) return;
    boundaryDistance_[s] = boundary[s];
  }
  std::vector<std::size_t> count(azimuthCount, 0);
  for (const Found& hit : hits) {
    if (!hit.boundary && hit.distance < boundary[hit.azimuth]) ++count[hit.azimuth];
  }
  for (std::size_t s = 0; s < azimuthCount; ++s) firstCrossing_[s + 1] = firstCrossing_[s] + count[s];
  crossings_.resize(firstCrossing_[azimuthCount]);
  std::vector<std::size_t> next(firstCrossing_.begin(), firstCrossing_.end() - 1);
  for (const Found& hit : hits) {
    if (!hit.boundary && hit.distance < boundary[hit.azimuth]) crossings_[next[hit.azimuth]++] = hit.crossing;
  }
  valid_ = true;
}

bool HeightFieldHorizon::update(const std::vector<float>& positions) {
  if (positions.size() != xy_.size() / 2 * 3) {
    throw std::invalid_argument("HeightFieldHorizon::update: " + std::to_string(positions.size()) +
                                " coordinates for a mesh of " + std::to_string(xy_.size() / 2 * 3));
  }
  const std::size_t vertexCount = xy_.size() / 2;
  for (std::size_t v = 0; v < vertexCount; ++v) {
    if (positions[3 * v] != xy_[2 * v] || positions[3 * v + 1] != xy_[2 * v + 1]) {
      build(positions);
      break;
    }
  }
  if (!valid_ || !(lamp_.z > 0.0)) return false;
  for (std::size_t v = 0; v < vertexCount; ++v) {
    if (!(positions[3 * v + 2] >= 0.0f)) return false;
  }
  for (unsigned v : boundaryVertices_) {
    if (!(positions[3 * v + 2] <= kBoundaryHeightToleranceMm)) return false;
  }
  double lampSurface = 0.0;
  for (int i = 0; i < 3; ++i) lampSurface += lampWeights_[i] * positions[3 * lampTriangle_[i] + 2];
  if (!(lampSurface > lamp_.z)) return false;
  const double lampHeight = lamp_.z, radius = lampRadius_;
  if (radius > 0.0) penumbraEdges_.clear();
  auto heightAt = [&positions](const Crossing& crossing) {
    const double zFrom = positions[3 * crossing.from + 2], zTo = positions[3 * crossing.to + 2];
    return zFrom + crossing.weight * (zTo - zFrom);
  };
  for (std::size_t s = 0; s < azimuths_.size(); ++s) {
    double steepest = lampHeight / boundaryDistance_[s];
    std::size_t bindingCrossing = firstCrossing_[s + 1];  // none: the border binds
    for (std::size_t k = firstCrossing_[s]; k < firstCrossing_[s + 1]; ++k) {
      const double slope = (lampHeight - heightAt(crossings_[k])) * crossings_[k].inverseDistance;
      if (slope > steepest) {
        steepest = slope;
        bindingCrossing = k;
      }
    }
    escapeCotangent_[s] = steepest;
    escapeCosine_[s] = steepest / std::sqrt(1.0 + steepest * steepest);
    if (radius > 0.0) {
      const double inverseNorm = 1.0 / std::sqrt(1.0 + steepest * steepest);
      const PenumbraEdge binding = bindingCrossing < firstCrossing_[s + 1]
                                       ? PenumbraEdge{crossings_[bindingCrossing].distance, lampHeight - heightAt(crossings_[bindingCrossing])}
                                       : PenumbraEdge{boundaryDistance_[s], lampHeight};
      // The penumbra ends where the binding point's margin reaches −ρ: m = −R sin(γ − γ*) there
      // (R its distance from the lamp), so γ_end = γ* + asin(ρ / R), by the angle sum; no ray
      // leaves upwards.
      const double cosStar = escapeCosine_[s], sinStar = inverseNorm;
      const double sinBlur = std::min(1.0, radius / std::sqrt(binding.distance * binding.distance + binding.drop * binding.drop));
      const double cosBlur = std::sqrt(1.0 - sinBlur * sinBlur);
      double cosEnd = cosStar * cosBlur - sinStar * sinBlur, sinEnd = sinStar * cosBlur + cosStar * sinBlur;
      if (cosEnd < 0.0) cosEnd = 0.0, sinEnd = 1.0;
      // The points whose margin m_k = R_k cos(γ + α_k) falls below ρ before γ_end (its minimum
      // over [0, γ_end] is at an end, and m_k(0) = r_k > ρ; points within ρ of the lamp's
      // vertical are left out), and the first γ where one does:
      // γ_k = acos(ρ / R_k) − α_k, cos γ_k = (ρ r_k + √(R_k² − ρ²) (z_L − h_k)) / R_k².
      // A point no nearer and no deeper below the lamp than another has a margin no smaller at
      // any γ ≤ 90° (cos γ, sin γ ≥ 0): only the others are kept (on a flat rim beyond the
      // binding point, all of its crossings go).
      const std::size_t first = penumbraEdges_.size();
      auto consider = [&](const PenumbraEdge& edge) {
        if (!(edge.distance > radius) || !(edge.distance * cosEnd - edge.drop * sinEnd < radius)) return;
        if (edge.distance >= binding.distance && edge.drop <= binding.drop &&
            (edge.distance != binding.distance || edge.drop != binding.drop)) {
          return;
        }
        penumbraEdges_.push_back(edge);
      };
      consider(PenumbraEdge{boundaryDistance_[s], lampHeight});
      for (std::size_t k = firstCrossing_[s]; k < firstCrossing_[s + 1]; ++k) {
        consider(PenumbraEdge{crossings_[k].distance, lampHeight - heightAt(crossings_[k])});
      }
      double cosStart = cosEnd;
      auto kept = penumbraEdges_.begin() + static_cast<std::ptrdiff_t>(first);
      if (penumbraEdges_.end() - kept > 1) {
        std::sort(kept, penumbraEdges_.end(), [](const PenumbraEdge& a, const PenumbraEdge& b) {
          return a.distance < b.distance || (a.distance == b.distance && a.drop > b.drop);
        });
        double deepest = -std::numeric_limits<double>::infinity();
        kept = std::remove_if(kept, penumbraEdges_.end(), [&deepest](const PenumbraEdge& edge) {
          if (edge.drop <= deepest) return true;
          deepest = edge.drop;
          return false;
        });
        penumbraEdges_.erase(kept, penumbraEdges_.end());
      }
      for (std::size_t k = first; k < penumbraEdges_.size(); ++k) {
        const PenumbraEdge& edge = penumbraEdges_[k];
        const double squared = edge.distance * edge.distance + edge.drop * edge.drop;
        cosStart = std::max(cosStart, (radius * edge.distance + std::sqrt(std::max(0.0, squared - radius * radius)) * edge.drop) / squared);
      }
      firstPenumbraEdge_[s + 1] = penumbraEdges_.size();
      penumbraStart_[s] = std::min(1.0, cosStart);
      penumbraEnd_[s] = cosEnd;
    }
  }
  return true;
}

}  // namespace reflector
