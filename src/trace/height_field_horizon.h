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

#include <cstddef>
#include <vector>

#include "core/math.h"
#include "trace/scene.h"

namespace reflector {

class HeightFieldHorizon {
 public:
  // azimuthsRad: the azimuths φ (rad, any range; C = 0 along +x, C = 90° along +y) whose
  // thresholds are wanted, in any order.
  HeightFieldHorizon(const TriangleMeshView& mesh, const Vec3& lampMm, std::vector<double> azimuthsRad);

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

 private:
  struct Crossing {
    unsigned from, to;     // the edge's vertices
    double weight;         // h = (1 − weight) z_from + weight z_to
    double inverseDistance;  // 1 / r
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
  bool valid_ = false;
};

}  // namespace reflector
