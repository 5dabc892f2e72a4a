#pragma once
// The reflector's border: a simple polygon in the plane z = 0 (mm), counter-clockwise seen
// from +z. The paper (section 3, constraint 2) requires the surface to meet it at z = 0.
//
// Curved borders (circle, ellipse) are polygons with `segments` vertices on the curve, so the
// tessellated area converges to the curve's area as segments and the lattice grow.

#include <string>
#include <vector>

#include "core/math.h"

namespace reflector {

struct Bounds2 {
  Vec2 min{0.0};
  Vec2 max{0.0};
  double width() const { return max.x - min.x; }
  double depth() const { return max.y - min.y; }
};

enum class BorderKind { Rectangle, Circle, Ellipse, Polygon };
const char* borderKindName(BorderKind kind);

class Border {
 public:
  // Centred axis-aligned rectangle: width along x, depth along y (mm, > 0).
  static Border rectangle(double widthMm, double depthMm);
  // Centred circle of radius (mm) as a regular polygon with segments vertices (>= 3),
  // the first vertex at angle 0 (+x).
  static Border circle(double radiusMm, int segments);
  // Centred ellipse with semi-axes rx along x, ry along y (mm), segments vertices (>= 3).
  static Border ellipse(double rxMm, double ryMm, int segments);
  // Any simple polygon (mm). Consecutive duplicate points (and a closing point equal to the
  // first) are dropped; clockwise input is reversed to counter-clockwise.
  // Throws InputError with a plain message (no file or key: the caller adds them) when the
  // polygon has fewer than 3 distinct points, zero area, non-finite coordinates, or crosses
  // itself.
  static Border polygon(std::vector<Vec2> pointsMm, BorderKind kind = BorderKind::Polygon);

  BorderKind kind() const { return kind_; }
  // Vertices, counter-clockwise, not closed (the last connects back to the first).
  const std::vector<Vec2>& points() const { return points_; }
  std::size_t size() const { return points_.size(); }
  // Edge i runs from points()[i] to points()[(i + 1) % size()].
  Vec2 edgeStart(std::size_t edge) const { return points_[edge]; }
  Vec2 edgeEnd(std::size_t edge) const { return points_[(edge + 1) % points_.size()]; }

  double area() const { return area_; }  // mm², > 0
  double perimeter() const;              // mm
  const Bounds2& bounds() const { return bounds_; }

  // True when p lies strictly inside (points on the border may go either way; callers that
  // care use distance()).
  bool contains(Vec2 p) const;
  // Euclidean distance from p to the border polyline (mm).
  double distance(Vec2 p) const;
  // Closest point of the border polyline to p.
  Vec2 closestPoint(Vec2 p) const;

  std::string toString() const;

  // Where the border was given, for messages that arise later (the tessellation's):
  // "problem.json: key 'border.points_mm'"; empty when it was not read from a file.
  const std::string& origin() const { return origin_; }
  void setOrigin(std::string origin) { origin_ = std::move(origin); }

 private:
  Border withKind(BorderKind kind) const;
  Border() = default;
  BorderKind kind_ = BorderKind::Polygon;
  std::vector<Vec2> points_;
  double area_ = 0.0;
  Bounds2 bounds_;
  std::string origin_;
};

// The closed polygon's points with those dropped that lie within toleranceMm of the line between
// the points kept on either side: every dropped point lies within toleranceMm of the polygon
// kept, whose points are the input's, in order, starting from its leftmost (lowest x, then y);
// a chord spans at most 256 of the input's points.
// A border of 100 000 points along an ellipse (edges of 0.003 mm) left the tessellation cell
// pieces whose every corner was flat to rounding.
std::vector<Vec2> dropNearlyCollinear(const std::vector<Vec2>& closedPolygon, double toleranceMm);

// Signed area of a closed polygon (mm², positive when counter-clockwise).
double signedArea(const std::vector<Vec2>& polygon);

}  // namespace reflector
