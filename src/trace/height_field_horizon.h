#pragma once
// Exact visibility of a point lamp under a height-field reflector, per azimuth.
//
// The hypotheses (checked; valid() and update() say when they fail): the mesh's projection on
// z = 0 is a triangulation (every triangle projects with the same orientation and a positive
// area, every edge is shared by at most two triangles), the lamp's (x, y) lies inside it, every
// boundary vertex is at z = 0, every z ≥ 0, and the lamp is above z = 0 and under the surface.
// A lamp ray then leaves the luminaire if and only if it reaches z = 0 inside the boundary
// without crossing the surface: rays with d_z ≥ 0 never do (at the boundary the surface is at
// 0, below them). A downward ray at azimuth φ and angle γ from the nadir runs at
// z(r) = z_L − r cot γ over the distance r from the lamp along φ; under the surface h(r) while
// cot γ > g(r) = (z_L − h(r)) / r. Along φ the surface is linear between the points where the
// half-line crosses the triangles' edges, and there g = A / r − slope is monotone, so its
// maximum sits at a crossing; past the point where the ray reaches z = 0 every crossing has
// g ≤ z_L / r < cot γ because h ≥ 0. So the ray leaves if and only if
//     cot γ > G(φ) = max(z_L / r_B, max over the crossings before r_B of (z_L − h_k) / r_k),
// with r_B the distance to the first boundary edge along φ: visibility along φ is one
// threshold γ*(φ) = atan(1 / G(φ)), and the escaping directions of a cell an integral in C.
//
// The crossings depend only on (x, y); they are found once (and again when (x, y) changes),
// after which an update reads the heights at about a hundred crossings per azimuth.
//
// A spherical lamp of radius ρ (the tracer's emission model, trace/lamp.h: seen along a ray
// it is a uniform disc across the ray) has a penumbra instead of one threshold. In the
// vertical plane of the azimuth, a point of the disc offset by s along e = (cos γ û, sin γ)
// (across the ray, upwards) sends its ray under the edge point (r_k, h_k) when
//     s < m_k(γ) = r_k cos γ − (z_L − h_k) sin γ,
// the signed distance of that point from the central ray (r cot γ > z_L + s / sin γ − h turned
// around); so the share of the disc whose rays leave is the share with s < M(γ) = min_k m_k(γ),
// the disc's area beyond a chord: leavingShare = V(M / ρ) with V(t) = 1 − (acos t − t √(1 − t²)) / π.
// The offset across the plane is neglected (each edge point taken as a straight edge across
// the azimuth: exact for a surface of revolution about the lamp to first order in ρ / r), and
// so are edge points within ρ of the lamp's vertical (behind some of its points; there the
// surface is above the lamp). M is decreasing in γ: the penumbra runs from γ_start (M = ρ,
// all of the disc in view) to γ_end (M = −ρ, none), and each update keeps per azimuth the few
// edge points that can be the minimum in between.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "core/math.h"
#include "trace/scene.h"

namespace reflector {

class HeightFieldHorizon {
 public:
  // azimuthsRad: the azimuths φ (rad, any range; C = 0 along +x, C = 90° along +y) whose
  // thresholds are wanted, in any order.
  // lampRadiusMm > 0: a spherical lamp's penumbra is kept too (above).
  HeightFieldHorizon(const TriangleMeshView& mesh, const Vec3& lampMm, std::vector<double> azimuthsRad,
                     double lampRadiusMm = 0.0);

  // False when the mesh's projection, or the lamp's (x, y) in it, breaks the hypotheses; the
  // thresholds are then never available.
  bool valid() const { return valid_; }

  // Reads new positions (same count and order). Returns true, with the thresholds updated,
  // when every hypothesis holds; false otherwise (a negative z, a boundary vertex off z = 0,
  // the lamp not strictly between z = 0 and the surface, or a changed projection that is no
  // longer a triangulation around the lamp). A changed (x, y) recomputes the crossings.
  bool update(const std::vector<float>& positions);

  std::size_t azimuthCount() const { return azimuths_.size(); }
  // G(φ_s) of the last successful update: a ray at azimuth s leaves when cot γ > G. Always > 0.
  double escapeCotangent(std::size_t s) const { return escapeCotangent_[s]; }
  // cos γ*(φ_s): a ray at azimuth s leaves when cos γ > escapeCosine(s). In (0, 1).
  double escapeCosine(std::size_t s) const { return escapeCosine_[s]; }
  // Distance (mm, in the plane) from the lamp's (x, y) to the first boundary edge along φ_s.
  double boundaryDistance(std::size_t s) const { return boundaryDistance_[s]; }

  // The spherical lamp's penumbra along φ_s (last successful update; with radius 0 both are
  // escapeCosine): every ray of the lamp leaves for cos γ ≥ penumbraStartCosine, none for
  // cos γ ≤ penumbraEndCosine.
  double lampRadius() const { return lampRadius_; }
  double penumbraStartCosine(std::size_t s) const { return lampRadius_ > 0.0 ? penumbraStart_[s] : escapeCosine_[s]; }
  double penumbraEndCosine(std::size_t s) const { return lampRadius_ > 0.0 ? penumbraEnd_[s] : escapeCosine_[s]; }
  // The share of the lamp's rays in direction (φ_s, γ) that leave, in [0, 1] (radius > 0;
  // exact 1 before the penumbra and 0 after it). Continuous in γ and in the heights.
  double leavingShare(std::size_t s, double cosGamma) const;
  // Its mean over cos γ ∈ [lower, upper] (uniform in cos γ: an isotropic lamp's flux), in
  // closed form with M taken as linear in cos γ across the part inside the penumbra (over a
  // penumbra of ±3.5° that is within 1e-3 of the exact M of one edge).
  double meanLeavingShare(std::size_t s, double lower, double upper) const;
  // The same with sin γ of both ends given (a grid's cell edges: no square root).
  // (Inline: the fast method calls it for every cell and azimuth its penumbra crosses.)
  double meanLeavingShare(std::size_t s, double lower, double sinLower, double upper, double sinUpper) const {
    if (!(upper > lower)) return leavingShare(s, lower);
    const double start = penumbraStart_[s], end = penumbraEnd_[s];
    double sum = std::max(0.0, upper - std::max(lower, start));  // in full view
    const double a = std::max(lower, end), b = std::min(upper, start);
    if (b > a) {
      // At the penumbra's own ends M = −ρ and ρ (t = ∓1) by construction.
      const double ta = lower > end ? margin(s, lower, sinLower) / lampRadius_ : -1.0;
      const double tb = upper < start ? margin(s, upper, sinUpper) / lampRadius_ : 1.0;
      sum += std::abs(tb - ta) > 1e-9 ? (b - a) * (discShareIntegralTable(tb) - discShareIntegralTable(ta)) / (tb - ta)
                                      : (b - a) * discShareBelow(0.5 * (ta + tb));
    }
    return sum / (upper - lower);
  }
  // V(t): the share of a unit disc on the near side of a chord at signed distance t, and its
  // integral from −1, W(t) = t / 2 + (t asin t + √(1 − t²) (2 + t²) / 3) / π (t for t ≥ 1);
  // discShareIntegralTable: W by linear interpolation in a table of 4 096 intervals (within
  // 1e-7 of it: W'' = 2 √(1 − t²) / π ≤ 0.64).
  static double discShareBelow(double t);
  static double discShareIntegral(double t);
  static double discShareIntegralTable(double t) {
    if (t >= 1.0) return t;
    if (t <= -1.0) return 0.0;
    const double position = (t + 1.0) * (0.5 * kIntegralIntervals);
    const int k = std::min(static_cast<int>(position), kIntegralIntervals - 1);
    return integralTable_[k] + (position - k) * (integralTable_[k + 1] - integralTable_[k]);
  }

 private:
  struct Crossing {
    unsigned from, to;     // the edge's vertices
    double weight;         // h = (1 − weight) z_from + weight z_to
    double inverseDistance;  // 1 / r
    double distance;         // r
  };
  void build(const std::vector<float>& positions);

  Vec3 lamp_;
  std::vector<double> azimuths_;
  std::vector<unsigned> indices_;
  std::vector<float> xy_;                 // the projection the crossings belong to
  std::vector<unsigned> boundaryVertices_;
  unsigned lampTriangle_[3] = {0, 0, 0};  // the triangle under the lamp and the lamp's barycentric weights
  double lampWeights_[3] = {0, 0, 0};
  std::vector<std::size_t> firstCrossing_;  // CSR: azimuth s owns crossings_[firstCrossing_[s], firstCrossing_[s + 1])
  std::vector<Crossing> crossings_;
  std::vector<double> boundaryDistance_;
  std::vector<double> escapeCotangent_, escapeCosine_;
  // Penumbra (lampRadius_ > 0): per azimuth its cosines and, CSR, the edge points (r_k, z_L − h_k) that
  // can bind inside it.
  double lampRadius_ = 0.0;
  std::vector<double> penumbraStart_, penumbraEnd_;
  std::vector<std::size_t> firstPenumbraEdge_;
  struct PenumbraEdge {
    double distance, drop;
  };
  std::vector<PenumbraEdge> penumbraEdges_;
  // M(γ) over the azimuth's penumbra edges.
  double margin(std::size_t s, double cosGamma, double sinGamma) const {
    double least = std::numeric_limits<double>::infinity();
    for (std::size_t k = firstPenumbraEdge_[s]; k < firstPenumbraEdge_[s + 1]; ++k) {
      least = std::min(least, penumbraEdges_[k].distance * cosGamma - penumbraEdges_[k].drop * sinGamma);
    }
    return least;
  }
  static constexpr int kIntegralIntervals = 4096;
  static const std::vector<double> integralTable_;  // W at kIntegralIntervals + 1 points from −1 to 1
  bool valid_ = false;
};

}  // namespace reflector
