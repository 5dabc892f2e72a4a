#include "geometry/border.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/error.h"

namespace reflector {

namespace {

std::string formatPoint(Vec2 p) {
  char buffer[96];
  std::snprintf(buffer, sizeof buffer, "(%.6g, %.6g)", p.x, p.y);
  return buffer;
}

double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }

// Orientation of c relative to the line a -> b, with a tolerance: +1 left, -1 right, 0 on it.
int orientation(Vec2 a, Vec2 b, Vec2 c, double tolerance) {
  double value = cross(b - a, c - a);
  if (value > tolerance) return 1;
  if (value < -tolerance) return -1;
  return 0;
}

bool onSegment(Vec2 a, Vec2 b, Vec2 p) {
  return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
         p.y <= std::max(a.y, b.y);
}

// Whether closed segments ab and cd share any point (touching counts).
bool segmentsIntersect(Vec2 a, Vec2 b, Vec2 c, Vec2 d, double tolerance) {
  int o1 = orientation(a, b, c, tolerance), o2 = orientation(a, b, d, tolerance);
  int o3 = orientation(c, d, a, tolerance), o4 = orientation(c, d, b, tolerance);
  if (o1 != o2 && o3 != o4) return true;
  if (o1 == 0 && onSegment(a, b, c)) return true;
  if (o2 == 0 && onSegment(a, b, d)) return true;
  if (o3 == 0 && onSegment(c, d, a)) return true;
  if (o4 == 0 && onSegment(c, d, b)) return true;
  return false;
}

double distanceToSegment(Vec2 p, Vec2 a, Vec2 b, Vec2* closest) {
  Vec2 ab = b - a;
  double length2 = glm::dot(ab, ab);
  double t = length2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / length2, 0.0, 1.0) : 0.0;
  Vec2 q = a + t * ab;
  if (closest) *closest = q;
  return glm::length(p - q);
}

}  // namespace

const char* borderKindName(BorderKind kind) {
  switch (kind) {
    case BorderKind::Rectangle: return "rectangle";
    case BorderKind::Circle: return "circle";
    case BorderKind::Ellipse: return "ellipse";
    case BorderKind::Polygon: return "polygon";
  }
  return "polygon";
}

double signedArea(const std::vector<Vec2>& polygon) {
  double twiceArea = 0.0;
  for (std::size_t i = 0, n = polygon.size(); i < n; ++i) twiceArea += cross(polygon[i], polygon[(i + 1) % n]);
  return 0.5 * twiceArea;
}

Border Border::rectangle(double widthMm, double depthMm) {
  if (!(widthMm > 0.0) || !std::isfinite(widthMm)) throw InputError("rectangle width must be a finite number > 0");
  if (!(depthMm > 0.0) || !std::isfinite(depthMm)) throw InputError("rectangle depth must be a finite number > 0");
  double hx = 0.5 * widthMm, hy = 0.5 * depthMm;
  return polygon({{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}}, BorderKind::Rectangle);
}

Border Border::circle(double radiusMm, int segments) {
  if (!(radiusMm > 0.0) || !std::isfinite(radiusMm)) throw InputError("circle radius must be a finite number > 0");
  return ellipse(radiusMm, radiusMm, segments).withKind(BorderKind::Circle);
}

Border Border::ellipse(double rxMm, double ryMm, int segments) {
  if (!(rxMm > 0.0) || !(ryMm > 0.0) || !std::isfinite(rxMm) || !std::isfinite(ryMm)) {
    throw InputError("ellipse semi-axes must be finite numbers > 0");
  }
  if (segments < 3) throw InputError("needs at least 3 segments, got " + std::to_string(segments));
  std::vector<Vec2> points;
  points.reserve(static_cast<std::size_t>(segments));
  for (int k = 0; k < segments; ++k) {
    double angle = 2.0 * kPi * static_cast<double>(k) / static_cast<double>(segments);
    points.push_back({rxMm * std::cos(angle), ryMm * std::sin(angle)});
  }
  return polygon(std::move(points), BorderKind::Ellipse);
}

Border Border::withKind(BorderKind kind) const {
  Border copy = *this;
  copy.kind_ = kind;
  return copy;
}

Border Border::polygon(std::vector<Vec2> pointsMm, BorderKind kind) {
  for (Vec2 p : pointsMm) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) throw InputError("has a non-finite coordinate");
  }
  // Drop consecutive duplicates, including a closing copy of the first point.
  std::vector<Vec2> points;
  for (Vec2 p : pointsMm) {
    if (points.empty() || p != points.back()) points.push_back(p);
  }
  while (points.size() > 1 && points.back() == points.front()) points.pop_back();
  if (points.size() < 3) {
    throw InputError("needs at least 3 distinct points, got " + std::to_string(points.size()));
  }

  Bounds2 bounds{points.front(), points.front()};
  for (Vec2 p : points) {
    bounds.min = glm::min(bounds.min, p);
    bounds.max = glm::max(bounds.max, p);
  }
  double extent = std::max(bounds.width(), bounds.depth());
  double area = signedArea(points);
  const bool zeroArea = std::abs(area) <= 1e-12 * extent * extent;
  if (zeroArea) {
    // Collinear points; otherwise an outline whose parts cancel (a bow tie), which the
    // simplicity check below names by the edges that cross.
    bool collinear = true;
    for (Vec2 p : points) {
      collinear = collinear && orientation(points.front(), points[1], p, 1e-9 * extent * extent) == 0;
    }
    if (collinear) throw InputError("has zero area (its points are collinear)");
  }

  // Simple: no two non-adjacent edges share a point, adjacent edges share only their vertex.
  const std::size_t n = points.size();
  const double tolerance = 1e-12 * extent * extent;
  for (std::size_t i = 0; i < n; ++i) {
    Vec2 a = points[i], b = points[(i + 1) % n];
    for (std::size_t j = i + 1; j < n; ++j) {
      Vec2 c = points[j], d = points[(j + 1) % n];
      bool adjacent = (j == i + 1) || (i == 0 && j == n - 1);
      if (adjacent) {
        // The shared vertex is b (j == i + 1) or a (wrap); the edges must not fold back.
        Vec2 shared = (j == i + 1) ? b : a;
        Vec2 otherOfFirst = (j == i + 1) ? a : b;
        Vec2 otherOfSecond = (j == i + 1) ? d : c;
        if (orientation(otherOfFirst, shared, otherOfSecond, tolerance) == 0 &&
            glm::dot(otherOfFirst - shared, otherOfSecond - shared) > 0.0) {
          throw InputError("is self-intersecting: edges " + std::to_string(i) + " and " + std::to_string(j) +
                           " fold back over each other at " + formatPoint(shared));
        }
        continue;
      }
      if (segmentsIntersect(a, b, c, d, tolerance)) {
        throw InputError("is self-intersecting: edge " + std::to_string(i) + " " + formatPoint(a) + "-" +
                         formatPoint(b) + " meets edge " + std::to_string(j) + " " + formatPoint(c) + "-" +
                         formatPoint(d));
      }
    }
  }

  if (zeroArea) throw InputError("has zero area (its parts cancel)");
  if (area < 0.0) {
    std::reverse(points.begin(), points.end());
    area = -area;
  }
  Border border;
  border.kind_ = kind;
  border.points_ = std::move(points);
  border.area_ = area;
  border.bounds_ = bounds;
  return border;
}

double Border::perimeter() const {
  double length = 0.0;
  for (std::size_t i = 0; i < points_.size(); ++i) length += glm::length(edgeEnd(i) - edgeStart(i));
  return length;
}

bool Border::contains(Vec2 p) const {
  bool inside = false;
  for (std::size_t i = 0, n = points_.size(), j = n - 1; i < n; j = i++) {
    Vec2 a = points_[i], b = points_[j];
    if ((a.y > p.y) != (b.y > p.y)) {
      double x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
      if (p.x < x) inside = !inside;
    }
  }
  return inside;
}

double Border::distance(Vec2 p) const {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < points_.size(); ++i) best = std::min(best, distanceToSegment(p, edgeStart(i), edgeEnd(i), nullptr));
  return best;
}

Vec2 Border::closestPoint(Vec2 p) const {
  double best = std::numeric_limits<double>::infinity();
  Vec2 closest = points_.front();
  for (std::size_t i = 0; i < points_.size(); ++i) {
    Vec2 q;
    double d = distanceToSegment(p, edgeStart(i), edgeEnd(i), &q);
    if (d < best) {
      best = d;
      closest = q;
    }
  }
  return closest;
}

std::string Border::toString() const {
  char buffer[160];
  std::snprintf(buffer, sizeof buffer, "Border[%s, %zu points, area %.6g mm², bounds x %.6g..%.6g y %.6g..%.6g]",
                borderKindName(kind_), points_.size(), area_, bounds_.min.x, bounds_.max.x, bounds_.min.y,
                bounds_.max.y);
  return buffer;
}

}  // namespace reflector
