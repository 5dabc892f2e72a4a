#include "geometry/border.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>

#include "core/error.h"
#include "core/text_scanner.h"

namespace reflector {

namespace {

// Points and edges closer than this × the border's extent meet (mm per mm).
constexpr double kMeetingDistance = 1e-9;

// (The fewest digits that read back: two points 1e-7 apart were both "(-50, -50)"; helper-72.)
std::string formatPoint(Vec2 p) { return "(" + formatShortest(p.x) + ", " + formatShortest(p.y) + ")"; }

double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }

// Orientation of c relative to the line a -> b, with a tolerance: +1 left, -1 right, 0 on it.
int orientation(Vec2 a, Vec2 b, Vec2 c, double tolerance) {
  double value = cross(b - a, c - a);
  if (value > tolerance) return 1;
  if (value < -tolerance) return -1;
  return 0;
}

double distanceToSegment(Vec2 p, Vec2 a, Vec2 b, Vec2* closest);

// The side of c of the line a -> b by c's distance from it: +1 left, -1 right, 0 within
// distance (mm) of it, or a = b. (By distance, not by the cross product: against a 0.003 mm edge
// every point within a millimetre read as "on its line".)
int sideOf(Vec2 a, Vec2 b, Vec2 c, double distance) {
  const double length = glm::length(b - a);
  if (!(length > 0.0)) return 0;
  const double value = cross(b - a, c - a) / length;
  if (value > distance) return 1;
  if (value < -distance) return -1;
  return 0;
}

// Whether closed segments ab and cd share a point, to within distance (mm): they cross, each
// one's ends strictly on both sides of the other's line, or an end of one lies within distance
// of the other. (The cross-product test "o1 != o2 && o3 != o4" took two short edges 0.011 mm
// apart along one line for a crossing, and refused a 50 000-point ellipse; helper-73 found the
// exact end-on-segment test that replaced it missing a vertex 1e-13 mm past a vertical edge.)
bool segmentsIntersect(Vec2 a, Vec2 b, Vec2 c, Vec2 d, double distance) {
  // Boxes apart by more than the distance: apart.
  if (std::max(a.x, b.x) + distance < std::min(c.x, d.x) || std::max(c.x, d.x) + distance < std::min(a.x, b.x) ||
      std::max(a.y, b.y) + distance < std::min(c.y, d.y) || std::max(c.y, d.y) + distance < std::min(a.y, b.y)) {
    return false;
  }
  const int o1 = sideOf(a, b, c, distance), o2 = sideOf(a, b, d, distance);
  const int o3 = sideOf(c, d, a, distance), o4 = sideOf(c, d, b, distance);
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;
  // Both ends of one beyond the distance on one side of the other's line: no point of it is
  // within the distance of the other (an exact early out: every pair of a crowded border paid
  // four distances; helper-74).
  if ((o1 != 0 && o1 == o2) || (o3 != 0 && o3 == o4)) return false;
  return distanceToSegment(c, a, b, nullptr) <= distance || distanceToSegment(d, a, b, nullptr) <= distance ||
         distanceToSegment(a, c, d, nullptr) <= distance || distanceToSegment(b, c, d, nullptr) <= distance;
}

// The pairs (i, j), i < j, of the closed polygon's edges (edge k from point k to k + 1) whose
// bounding boxes (grown by a millionth of the extent) share a cell of a uniform grid of about n
// cells over the bounds, ascending.
// Empty optional when the boxes cover the grid so thickly (long diagonal edges: a 45 degree
// comb of 20 002 points, 124 s and 1.6 GB; helper-73) that testing every pair is cheaper.
std::optional<std::vector<std::pair<std::size_t, std::size_t>>> candidateEdgePairs(const std::vector<Vec2>& points,
                                                                                     const Bounds2& bounds) {
  const std::size_t n = points.size();
  const double extent = std::max(bounds.width(), bounds.depth());
  const double margin = 1e-6 * extent;
  const std::size_t side = std::clamp<std::size_t>(static_cast<std::size_t>(std::sqrt(static_cast<double>(n))), 1, 1024);
  const double cellX = std::max(bounds.width(), 1e-300) / static_cast<double>(side);
  const double cellY = std::max(bounds.depth(), 1e-300) / static_cast<double>(side);
  auto cellOf = [&](double value, double origin, double size) {
    const double k = std::floor((value - origin) / size);
    return static_cast<std::size_t>(std::clamp(k, 0.0, static_cast<double>(side - 1)));
  };
  struct Range {
    std::size_t x0, x1, y0, y1;
  };
  std::vector<Range> ranges(n);
  double occupancy = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2 a = points[k], b = points[(k + 1) % n];
    Range& r = ranges[k];
    r.x0 = cellOf(std::min(a.x, b.x) - margin, bounds.min.x, cellX);
    r.x1 = cellOf(std::max(a.x, b.x) + margin, bounds.min.x, cellX);
    r.y0 = cellOf(std::min(a.y, b.y) - margin, bounds.min.y, cellY);
    r.y1 = cellOf(std::max(a.y, b.y) + margin, bounds.min.y, cellY);
    occupancy += static_cast<double>(r.x1 - r.x0 + 1) * static_cast<double>(r.y1 - r.y0 + 1);
  }
  if (occupancy > 16.0 * static_cast<double>(n) + 4096.0) return std::nullopt;
  std::vector<std::vector<std::size_t>> cells(side * side);
  for (std::size_t k = 0; k < n; ++k) {
    const Range& r = ranges[k];
    for (std::size_t y = r.y0; y <= r.y1; ++y)
      for (std::size_t x = r.x0; x <= r.x1; ++x) cells[y * side + x].push_back(k);
  }
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t y = 0; y < side; ++y) {
    for (std::size_t x = 0; x < side; ++x) {
      const std::vector<std::size_t>& here = cells[y * side + x];
      for (std::size_t p = 0; p < here.size(); ++p) {
        for (std::size_t q = p + 1; q < here.size(); ++q) {
          const Range& a = ranges[here[p]];
          const Range& b = ranges[here[q]];
          // Each pair once: in the lowest cell both ranges cover.
          if (x == std::max(a.x0, b.x0) && y == std::max(a.y0, b.y0)) pairs.emplace_back(here[p], here[q]);
        }
      }
    }
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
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

std::vector<Vec2> dropNearlyCollinear(const std::vector<Vec2>& closedPolygon, double toleranceMm) {
  const std::size_t n = closedPolygon.size();
  if (n <= 3) return closedPolygon;
  std::size_t first = 0;
  for (std::size_t k = 1; k < n; ++k) {
    const Vec2 p = closedPolygon[k], q = closedPolygon[first];
    if (p.x < q.x || (p.x == q.x && p.y < q.y)) first = k;
  }
  auto at = [&](std::size_t k) { return closedPolygon[(first + k) % n]; };
  // From each point kept, the farthest point (at most back at the first) with every point between
  // within the tolerance of the chord to it.
  std::vector<Vec2> kept{at(0)};
  std::size_t anchor = 0;
  while (anchor < n) {
    std::size_t end = anchor + 1;
    // (At most kMaxRun points a chord: each extension checks the whole run again, and a straight
    // side of 100 000 points took 22 s; helper-73.)
    constexpr std::size_t kMaxRun = 256;
    while (end < n && end - anchor < kMaxRun) {
      const std::size_t next = end + 1;  // (n: the first point again)
      bool within = true;
      for (std::size_t k = anchor + 1; k < next && within; ++k) {
        within = distanceToSegment(at(k), at(anchor), at(next), nullptr) <= toleranceMm;
      }
      if (!within) break;
      end = next;
    }
    if (end >= n) break;
    kept.push_back(at(end));
    anchor = end;
  }
  return kept.size() >= 3 ? kept : closedPolygon;
}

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
  // About the first point, not the origin: far from the origin the products of absolute
  // coordinates lose the area to rounding (a 0.001 mm square at (5000, 5000) read 1.0021e-6
  // mm²; helper-74).
  if (polygon.size() < 3) return 0.0;
  const Vec2 origin = polygon[0];
  double twiceArea = 0.0;
  for (std::size_t i = 1, n = polygon.size(); i + 1 < n; ++i) twiceArea += cross(polygon[i] - origin, polygon[i + 1] - origin);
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
  // The unit circle's point k of n, reduced to the first octant so that the points mirror
  // exactly: k and n − k about the x axis, k and n/2 − k about the y axis (n even), k and n/4 − k
  // about the diagonal (n a multiple of 4), the points on the axes exactly there (helper-83:
  // cos and sin put the lattice row meant for y = 0 at 8.6e-15 and made mirrored triangles
  // differ in their last digits).
  const long n = segments;
  std::function<Vec2(long)> unit = [&](long k) -> Vec2 {
    if (2 * k > n) {
      const Vec2 mirrored = unit(n - k);
      return {mirrored.x, -mirrored.y};
    }
    if (n % 2 == 0 && 4 * k > n) {
      const Vec2 mirrored = unit(n / 2 - k);
      return {-mirrored.x, mirrored.y};
    }
    if (n % 4 == 0 && 8 * k > n) {
      const Vec2 mirrored = unit(n / 4 - k);
      return {mirrored.y, mirrored.x};
    }
    if (k == 0) return {1.0, 0.0};
    if (8 * k == n) return {0.5 * std::numbers::sqrt2, 0.5 * std::numbers::sqrt2};  // (cos 45° is not sin 45° in doubles)
    const double angle = 2.0 * kPi * static_cast<double>(k) / static_cast<double>(n);
    return {std::cos(angle), std::sin(angle)};
  };
  std::vector<Vec2> points;
  points.reserve(static_cast<std::size_t>(segments));
  for (long k = 0; k < n; ++k) {
    const Vec2 p = unit(k);
    points.push_back({rxMm * p.x, ryMm * p.y});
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
  // Drop consecutive duplicates, including a closing copy of the first point: equal, or within
  // the simplicity test's distance (a nanometre in a metre) of each other, as a closing point
  // 9e-14 mm off the first was refused as two edges meeting (helper-74).
  double inputExtent = 0.0;
  if (!pointsMm.empty()) {
    Vec2 low = pointsMm.front(), high = pointsMm.front();
    for (Vec2 p : pointsMm) {
      low = glm::min(low, p);
      high = glm::max(high, p);
    }
    inputExtent = std::max(high.x - low.x, high.y - low.y);
  }
  const double same = kMeetingDistance * inputExtent;
  auto duplicate = [same](Vec2 p, Vec2 q) { return p == q || glm::length(p - q) <= same; };
  std::vector<Vec2> points;
  for (Vec2 p : pointsMm) {
    if (points.empty() || !duplicate(p, points.back())) points.push_back(p);
  }
  while (points.size() > 1 && duplicate(points.back(), points.front())) points.pop_back();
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

  // A point visited twice (four corners listed twice over) is named as such, not as the two
  // edges that meet there (helper-72).
  {
    std::vector<std::size_t> order(points.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    auto less = [&](std::size_t a, std::size_t b) {
      return points[a].x < points[b].x || (points[a].x == points[b].x && (points[a].y < points[b].y || (points[a].y == points[b].y && a < b)));
    };
    std::sort(order.begin(), order.end(), less);
    std::size_t first = points.size(), second = points.size();
    for (std::size_t k = 1; k < order.size(); ++k) {
      if (points[order[k]] == points[order[k - 1]] && (first == points.size() || order[k] < second)) {
        first = order[k - 1];
        second = order[k];
      }
    }
    if (first != points.size()) {
      throw InputError("is self-intersecting: point " + std::to_string(second) + " " + formatPoint(points[second]) +
                       " repeats point " + std::to_string(first) + " (a simple polygon passes each point once)");
    }
  }
  // Simple: no two non-adjacent edges share a point, adjacent edges share only their vertex.
  // The pairs tested are those whose bounding boxes share a cell of a uniform grid of about one
  // edge a cell (pairs in no common cell cannot meet), in the order of the all-pairs loop, so
  // the first fault named is the same: 100 000 points took minutes as n² / 2 pairs.
  const std::size_t n = points.size();
  const double distance = kMeetingDistance * extent;  // (mm: below a float's resolution at that size)
  const auto candidates = candidateEdgePairs(points, bounds);
  auto check = [&](std::size_t i, std::size_t j) {
    {
      Vec2 a = points[i], b = points[(i + 1) % n];
      Vec2 c = points[j], d = points[(j + 1) % n];
      bool adjacent = (j == i + 1) || (i == 0 && j == n - 1);
      if (adjacent) {
        // The shared vertex is b (j == i + 1) or a (wrap); the edges must not fold back.
        Vec2 shared = (j == i + 1) ? b : a;
        Vec2 otherOfFirst = (j == i + 1) ? a : b;
        Vec2 otherOfSecond = (j == i + 1) ? d : c;
        if (sideOf(otherOfFirst, shared, otherOfSecond, distance) == 0 &&
            glm::dot(otherOfFirst - shared, otherOfSecond - shared) > 0.0) {
          throw InputError("is self-intersecting: edges " + std::to_string(i) + " and " + std::to_string(j) +
                           " fold back over each other at " + formatPoint(shared));
        }
        return;
      }
      if (segmentsIntersect(a, b, c, d, distance)) {
        throw InputError("is self-intersecting: edge " + std::to_string(i) + " " + formatPoint(a) + "-" +
                         formatPoint(b) + " meets edge " + std::to_string(j) + " " + formatPoint(c) + "-" +
                         formatPoint(d));
      }
    }
  };
  if (candidates) {
    for (const auto& [i, j] : *candidates) check(i, j);
  } else {
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) check(i, j);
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
