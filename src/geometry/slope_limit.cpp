#include "geometry/slope_limit.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/math.h"

namespace reflector {

namespace {

// The squared gradient of the plane through three (x, y, z) points; 0 for a degenerate plan.
double squaredGradient(Vec2 a, double za, Vec2 b, double zb, Vec2 c, double zc) {
  const Vec2 u = b - a, v = c - a;
  const double det = u.x * v.y - u.y * v.x;
  if (det == 0.0) return 0.0;
  const double du = zb - za, dv = zc - za;
  const double gx = (du * v.y - dv * u.y) / det, gy = (dv * u.x - du * v.x) / det;
  return gx * gx + gy * gy;
}

}  // namespace

double steepestFaceDeg(const ReflectorSurface& surface, const std::vector<double>& heights) {
  const Lattice& lattice = surface.lattice();
  if (heights.size() != lattice.pointCount()) throw std::invalid_argument("steepestFaceDeg: wrong height count");
  const TriangleMesh& mesh = surface.mesh();
  auto z = [&](unsigned v) {
    const long index = surface.latticeIndexOfVertex(v);
    return index < 0 ? 0.0 : heights[static_cast<std::size_t>(index)];
  };
  auto plan = [&](unsigned v) {
    const Vec3 p = mesh.position(v);
    return Vec2(p.x, p.y);
  };
  double steepest = 0.0;
  for (std::size_t f = 0; f < mesh.faceCount(); ++f) {
    const auto [a, b, c] = mesh.triangle(f);
    steepest = std::max(steepest, squaredGradient(plan(a), z(a), plan(b), z(b), plan(c), z(c)));
  }
  return degrees(std::atan(std::sqrt(steepest)));
}

std::vector<double> limitSlopes(const ReflectorSurface& surface, std::vector<double> heights, double maxSlopeDeg) {
  if (!(maxSlopeDeg > 0.0 && maxSlopeDeg < 90.0)) {
    throw std::invalid_argument("limitSlopes: the slope limit must lie in (0, 90) degrees, got " +
                                std::to_string(maxSlopeDeg));
  }
  const Lattice& lattice = surface.lattice();
  if (heights.size() != lattice.pointCount()) throw std::invalid_argument("limitSlopes: wrong height count");
  const double limit = std::tan(radians(maxSlopeDeg));
  // A hair below the limit, so that rounding never leaves a repaired face above it.
  const double target = limit * (1.0 - 1e-9), limit2 = limit * limit;
  const TriangleMesh& mesh = surface.mesh();
  const std::size_t faces = mesh.faceCount();
  std::vector<std::array<unsigned, 3>> triangles(faces);
  for (std::size_t f = 0; f < faces; ++f) triangles[f] = mesh.triangle(f);
  std::vector<Vec2> plan(mesh.vertexCount());
  for (std::size_t v = 0; v < plan.size(); ++v) plan[v] = Vec2(mesh.position(v).x, mesh.position(v).y);
  auto index = [&](unsigned v) { return surface.latticeIndexOfVertex(v); };
  auto z = [&](unsigned v) { return index(v) < 0 ? 0.0 : heights[static_cast<std::size_t>(index(v))]; };

  auto set = [&](unsigned v, double h) { heights[static_cast<std::size_t>(index(v))] = std::max(0.0, h); };
  // Lowers one free corner of a steep face; true when it moved. Every edge steeper than the limit
  // first (a face is at least as steep as each of its edges): its upper end down to the limit
  // above its lower. Then the face itself: a corner's height h moves its plane's gradient as
  // u − h·w, and |u − h·w| = limit has roots r1 ≤ r2; a corner above r2 comes down to r2 (the
  // highest corner first, else the middle one). Failing both (a skinny border face), the highest
  // free corner comes level with the next, so the sweeps always end.
  auto repair = [&](const std::array<unsigned, 3>& t) {
    std::array<unsigned, 3> order = t;
    std::sort(order.begin(), order.end(), [&](unsigned p, unsigned q) { return z(p) > z(q); });
    for (unsigned v : order) {
      if (index(v) < 0) continue;
      for (unsigned o : order) {
        if (z(o) >= z(v)) continue;
        const double cap = z(o) + target * glm::length(plan[v] - plan[o]);
        if (z(v) > cap) {
          set(v, cap);
          return true;
        }
      }
    }
    for (int k = 0; k < 2; ++k) {
      const unsigned top = order[static_cast<std::size_t>(k)];
      if (index(top) < 0) continue;
      const unsigned p = order[k == 0 ? 1u : 0u], q = order[2];
      const Vec2 e1 = plan[p] - plan[top], e2 = plan[q] - plan[top];
      const double det = e1.x * e2.y - e1.y * e2.x;
      if (det == 0.0) continue;
      auto solve = [&](double d1, double d2) {  // the gradient g with g·e1 = d1, g·e2 = d2
        return Vec2((d1 * e2.y - d2 * e1.y) / det, (d2 * e1.x - d1 * e2.x) / det);
      };
      const Vec2 u = solve(z(p), z(q)), w = solve(1.0, 1.0);
      const double a = glm::dot(w, w), b = glm::dot(u, w), c = glm::dot(u, u) - target * target;
      const double disc = b * b - a * c;
      if (!(a > 0.0) || disc < 0.0) continue;
      const double upper = (b + std::sqrt(disc)) / a;
      if (z(top) > upper) {
        set(top, upper);
        return true;
      }
    }
    for (int k = 0; k < 2; ++k) {
      const unsigned v = order[static_cast<std::size_t>(k)], next = order[static_cast<std::size_t>(k) + 1];
      if (index(v) >= 0 && z(v) > z(next)) {
        set(v, z(next));
        return true;
      }
    }
    return false;
  };

  for (int sweep = 0; sweep < 10000; ++sweep) {
    bool moved = false;
    for (std::size_t n = 0; n < faces; ++n) {
      const std::array<unsigned, 3>& t = triangles[sweep % 2 == 0 ? n : faces - 1 - n];
      const auto [a, b, c] = t;
      if (squaredGradient(plan[a], z(a), plan[b], z(b), plan[c], z(c)) <= limit2) continue;
      // One face may need several repairs (its highest corner, then the next).
      for (int tries = 0; tries < 4 && squaredGradient(plan[a], z(a), plan[b], z(b), plan[c], z(c)) > limit2; ++tries) {
        if (!repair(t)) break;
        moved = true;
      }
    }
    if (!moved) break;
  }
  return heights;
}

std::vector<double> limitSlopes(const ReflectorSurface& surface, std::vector<double> heights, double maxSlopeDeg,
                                const std::vector<std::vector<std::size_t>>& equalHeightGroups) {
  SlopeSymmetry symmetry;
  symmetry.equalHeightGroups = equalHeightGroups;
  return limitSlopes(surface, std::move(heights), maxSlopeDeg, symmetry);
}

SlopeSymmetry slopeSymmetry(const ParameterMap& map, const Lattice& lattice) {
  SlopeSymmetry symmetry;
  symmetry.equalHeightGroups = map.equalHeightGroups();
  if (map.kind() != SymmetryKind::Rotational) return symmetry;
  std::vector<std::pair<double, std::size_t>> byRadius;
  for (std::size_t i : lattice.freeIndices()) byRadius.emplace_back(glm::length(lattice.point(i) - map.axis()), i);
  std::sort(byRadius.begin(), byRadius.end());
  for (std::size_t k = 0; k < byRadius.size();) {
    SlopeSymmetry::Ring ring;
    ring.radiusMm = byRadius[k].first;
    std::size_t end = k;
    while (end < byRadius.size() && byRadius[end].first - byRadius[k].first <= 1e-6) ring.points.push_back(byRadius[end++].second);
    symmetry.rings.push_back(std::move(ring));
    k = end;
  }
  // A circle about the axis meets z = 0 at its radius (profileOfDesign's rim row).
  double nearest = 1e300, farthest = 0.0;
  for (Vec2 p : lattice.border().points()) {
    const double r = glm::length(p - map.axis());
    nearest = std::min(nearest, r);
    farthest = std::max(farthest, r);
  }
  if (lattice.border().kind() == BorderKind::Circle && farthest - nearest <= 1e-6 * farthest &&
      (symmetry.rings.empty() || farthest > symmetry.rings.back().radiusMm)) {
    symmetry.rimRadiusMm = farthest;
  }
  return symmetry;
}

std::vector<double> limitSlopes(const ReflectorSurface& surface, std::vector<double> heights, double maxSlopeDeg,
                                const SlopeSymmetry& symmetry) {
  heights = limitSlopes(surface, std::move(heights), maxSlopeDeg);
  if (symmetry.equalHeightGroups.empty() && symmetry.rings.empty()) return heights;
  const double rise = std::tan(radians(maxSlopeDeg));
  for (int round = 0; round < 1000; ++round) {
    bool moved = false;
    auto lower = [&](std::size_t i, double value) {
      if (heights[i] > value) {
        heights[i] = value;
        moved = true;
      }
    };
    for (const auto& group : symmetry.equalHeightGroups) {
      double lowest = heights[group.front()];
      for (std::size_t i : group) lowest = std::min(lowest, heights[i]);
      for (std::size_t i : group) lower(i, lowest);
    }
    if (!symmetry.rings.empty()) {
      // The rings' profile: each ring at its lowest point, then the largest profile under those
      // heights whose slope keeps the limit (exact in two sweeps, as a distance transform).
      const std::size_t count = symmetry.rings.size();
      std::vector<double> profile(count);
      for (std::size_t k = 0; k < count; ++k) {
        profile[k] = heights[symmetry.rings[k].points.front()];
        for (std::size_t i : symmetry.rings[k].points) profile[k] = std::min(profile[k], heights[i]);
      }
      for (std::size_t k = 1; k < count; ++k)
        profile[k] = std::min(profile[k], profile[k - 1] + rise * (symmetry.rings[k].radiusMm - symmetry.rings[k - 1].radiusMm));
      if (symmetry.rimRadiusMm > 0.0)
        profile[count - 1] = std::min(profile[count - 1], rise * (symmetry.rimRadiusMm - symmetry.rings[count - 1].radiusMm));
      for (std::size_t k = count - 1; k-- > 0;)
        profile[k] = std::min(profile[k], profile[k + 1] + rise * (symmetry.rings[k + 1].radiusMm - symmetry.rings[k].radiusMm));
      for (std::size_t k = 0; k < count; ++k)
        for (std::size_t i : symmetry.rings[k].points) lower(i, std::max(0.0, profile[k]));
    }
    if (!moved) break;
    heights = limitSlopes(surface, std::move(heights), maxSlopeDeg);
  }
  return heights;
}

}  // namespace reflector
