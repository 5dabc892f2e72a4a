#pragma once
// The paper's fast, approximate light simulation (section 7).
//
// Hypotheses, as the paper states them: perfectly specular reflector (reflectance R, no
// other BRDF attenuation), no attenuation with distance, no visibility and hence no
// interreflections, far field, polygonal reflector. The lamp is a point (isotropic or
// measured) at any position — or, beyond the paper, a sphere of radius r (Lamp::radiusMm):
// seen from a reflector point at distance d it is a disc of angular radius ρ = asin(r / d),
// and a flat mirror sends its light over the disc's mirror image, so each sub-triangle's
// footprint below is widened to the square of the same spread (side² Ω + 3ρ²), and a triangle
// is split only as finely as that blur needs (sub-triangles at most half of √3 ρ across, ρ
// from its farthest corner: finer samples would be blurred together) — unless the reflector's
// visibility is on (bounces ≥ 1): each sample's shadow test and reflected path stand for its
// part of the triangle, so the split stays the geometric one. Without the blur a
// paraboloid with the lamp at its focus sends a spike the tracer does not see (measured on
// assets/problems/circle.json's target: Error_2 against the traced far field 9 192 as a
// point, 159 with the lamp's extent, the tracer's own noise 25). The direct light (below)
// of a height-field reflector has the sphere's penumbra at the opening's edge
// (HeightFieldHorizon); with occlusion rays (other meshes) it treats the lamp as a point.
//
// Each triangle reflects the flux the lamp sends into its solid angle. That flux arrives
// from a region of directions (the triangle's spherical projection from the lamp) and
// leaves over the region's mirror image about the triangle's plane. The region is sampled:
// the triangle is split into subdivision² congruent sub-triangles, each carrying the exact
// solid angle of the triangle (Van Oosterom–Strackee) shared in proportion to its cos θ / r²
// at the centroid, times the lamp's intensity there, spread (CellSplatter) over the cells
// its mirrored solid angle covers around the mirrored centroid direction. A single point
// direction per triangle is too coarse; the footprint keeps even subdivision 2 smooth. A
// measured lamp is read at the sub-triangle's corners too: where they differ from the
// centroid's by more than 5 % or the sub-triangle straddles an edge of the lamp's lit γ
// range, its intensity is the mean over it (LampSampler::meanIntensity, 4 × 4 pieces).
//
// Direct light: the lamp's light that no triangle intercepts — the light leaving through the
// border opening. Per cell the unoccluded flux is integrated once by a directSamples ×
// directSamples midpoint grid in (C, cos γ) (equal solid angles). Visibility, recomputed
// whenever a vertex moves (updatePositions; the slope next to a border at z = 0 shadows steep
// rays that leave near the border, so it depends on the whole surface):
// - a height-field reflector (the lattice surfaces the optimizer moves: see
//   HeightFieldHorizon for the hypotheses, checked on every update) is seen exactly: along
//   each of the directSamples azimuths per C cell the escaping directions are γ < γ*(C), so a
//   cell gets, per azimuth, the flux of the part of its cos γ range below γ* (exact in γ for an
//   isotropic lamp, the midpoint rule with the straddling sample cut for a measured one; the
//   midpoint rule in C); a spherical lamp's flux inside its penumbra is weighted by the
//   share of its disc whose rays leave (its mean over the cell's part of the penumbra, in
//   closed form, times the lamp's flux over that part as above);
// - any other mesh (or exactVisibility off): an occlusionSamples × occlusionSamples grid of
//   rays from the lamp is tested against the mesh (Embree occlusion rays on a refit BVH); a
//   cell whose rays all leave gets its flux, one whose rays are all stopped nothing — both only
//   when the eight neighbouring cells (in C and γ, not across a pole) agree, which catches an
//   edge that clips a corner between the coarse rays when the edge runs on into a neighbour; a
//   sliver narrower than the coarse spacing that touches none of them is missed — and a cell
//   the reflector's edge crosses gets its flux times the intensity-weighted share of a
//   visibilitySamples × visibilitySamples grid of rays that leave.
//
// For a single-bounce mirror with no shadowing it is exact up to its sampling.

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "photometry/cgamma_matrix.h"
#include "trace/far_field.h"
#include "trace/height_field_horizon.h"
#include "trace/lamp.h"
#include "trace/scene.h"

namespace reflector {

struct FastOptions {
  int subdivision = 3;     // sub-triangles per side for the reflected light (≥ 1); the maximum when adaptive
  int directSamples = 12;    // direction samples per cell side for the unoccluded direct flux (≥ 1)
  int occlusionSamples = 2;   // rays per cell side that classify a cell as open, covered or crossed (≥ 1)
  int visibilitySamples = 6;  // rays per cell side for the leaving share of a crossed cell (≥ 1)
  // The direct light's visibility of a height-field reflector computed exactly per azimuth
  // (HeightFieldHorizon) instead of by occlusion rays; other meshes always use the rays.
  bool exactVisibility = true;
  // Adaptive split: a triangle seen under solid angle Ω is split into m per side with m the
  // smallest making √Ω / m ≤ footprintCells × the grid's smallest γ step (so sub-footprints
  // are at most that many cells across), capped at subdivision. 0 splits every triangle
  // into subdivision² (the paper's fixed sampling).
  double footprintCells = 0.0;
  // Beyond the paper's fixed split: > 0 splits a triangle further, until its sub-triangles are
  // at most this many degrees across seen from the lamp (the widest angle between the lamp's
  // directions to their corners), up to kMaxSplit per side; a spherical lamp's blur may still
  // coarsen it (below). The fixed split is exact only for sub-triangles small against the
  // grid's cells: a 200 mm plane mirror of 4 × 4 cells 30 mm over a point lamp (3 × 3
  // sub-triangles up to ~27° across) sent no reflected light into the 5° grid's nadir cap,
  // 47 % short there and 40 % over in a cell at γ 40° (helper-79); simulation.fast_subtriangle_deg.
  double maxSubtriangleDeg = 0.0;
  static constexpr int kMaxSplit = 64;
  // Whether triangles record their deposits for the replay of unmoved ones (the same far field
  // either way; a one-off evaluation, fastFarField, has nothing to replay: off).
  bool replay = true;
  // Beyond the paper's "no visibility": 0 lets the reflected light through the reflector (the
  // paper's hypothesis); n ≥ 1 tests each sub-triangle's reflected ray from its centroid
  // against the reflector (Embree, the BVH refit at every move) and follows it through up to
  // n further mirror reflections (R each), depositing where it leaves with the same footprint
  // (a plane mirror keeps a bundle's solid angle); light still blocked after them is dropped.
  // A sample the lamp does not see (a tooth in front of it) gets no light: it is not counted
  // as intercepted either. With visibilityLatticeDeg > 0 the rays are cast at the points of a
  // coarser split, see there.
  // It turns off the replay of unmoved triangles (a move anywhere can block or free any
  // triangle's light).
  int bounces = 0;
  // bounces > 0: the lamp's and the reflected rays are cast at the points of a coarser split
  // whose sub-triangles the lamp sees at most this many degrees across (a triangle that small:
  // its corners, whose lamp rays are cast once per vertex), where that is coarser than the
  // samples': a sample in a sub-triangle none of whose corners the lamp sees is dark, one
  // whose corners it all sees is lit, and when besides the light each of those corners
  // reflects leaves unblocked, so does the sample's; only the others cast rays of their own.
  // (A shadow or an obstacle that reaches into a sub-triangle or its reflected beam without
  // touching a corner or a corner's ray is missed: on the 64 × 64 circle's sphere, saw-tooth
  // and conic-start designs 4° moves the far field by Error_2 ≤ 0.12 — fast and traced differ
  // by about 30 there — 8° by 0.6, one ray per triangle corner by 9.9 on the sphere; the
  // bench's 64 × 64 dish evaluates 1.5× faster.) 0: every sample casts its own rays.
  double visibilityLatticeDeg = 4.0;
  // Rotational symmetry: the caller vouches that the surface's heights and the lamp's
  // distribution are symmetric under every rotation about the vertical through the lamp (the
  // mesh's plan, being a lattice's, need not be). The simulator then finds, from the positions
  // it is built with (a height field's vertices move only in z), which of the square's eight
  // symmetries about that vertical map the triangles' plan centroids onto each other, and only
  // one triangle of each orbit under them reflects light, carrying the light of the whole orbit
  // (its size); the reflected far field is then averaged over C in each γ row, by solid angle.
  // Each orbit member's light is its representative's moved by an isometry that keeps γ, so
  // this is exactly the C average of the whole mesh's reflected far field (up to the splat's
  // cells), from 4× fewer samples on a lattice with one diagonal per cell (its plan is
  // symmetric under the half turn and the two diagonal mirrors), 8× on an eight-fold mesh, 1×
  // on one with no plan symmetry. What the average drops is the far field's C ripple, which a
  // square lattice's facets give a round surface. The direct light is computed in full.
  bool rotationalSymmetry = false;
  // Footprints near a pole deposited as the round disc of their variance, and the triangles whose
  // light lands there split five times finer than a spherical lamp's blur (CellSplatter): far
  // more exact at the nadir, 2–2.5× the cost of an evaluation on a downlight (README).
  bool poleDisc = false;
  // Threads for the reflected and the direct light (0: all cores). Triangles are split into fixed blocks of
  // kTrianglesPerBlock, each deposited into its own buffer and the buffers added in block
  // order, so the result is the same bit for bit whatever the thread count.
  int threads = 0;
};

struct FastResult {
  CGammaMatrix farField;  // cd
  double directFlux = 0;     // lm leaving unreflected
  double reflectedFlux = 0;  // lm that leaves after reflections (R × intercepted when bounces = 0)
  double interceptedFlux = 0;  // lm the lamp sends into the triangles' solid angles (exact for an isotropic lamp, a measured one's integrated as above; with bounces, into their lit samples)
};

class FastSimulator {
 public:
  // reflectance in [0, 1]; a lamp's radius widens the reflected footprints (see above).
  FastSimulator(const TriangleMeshView& mesh, const Lamp& lamp, double reflectance, const CGammaMatrix& grid,
                const FastOptions& options = {});

  // New positions (same count and order): the BVH is refit and the direct light's visibility
  // recomputed when any vertex moved. Throws std::invalid_argument on a count mismatch.
  void updatePositions(const std::vector<float>& positions);

  // Not to be called from two threads at once on one simulator (it keeps a per-triangle
  // cache; the result does not depend on it).
  FastResult evaluate() const;
  // The triangles whose reflected light is computed: all of them, or one per orbit (rotationalSymmetry).
  std::size_t emitterCount() const { return emitters_.size(); }

 private:
  // Adds R × the flux sampled over the emitters first..end (emitters_) into cellFlux at the mirrored directions
  // (followed through further reflections when bounces > 0); returns the intercepted flux (lm)
  // and adds what leaves to left.
  double depositReflected(std::size_t firstEmitter, std::size_t endEmitter, std::vector<double>& cellFlux,
                          double& left) const;
  // bounces > 0: the ray from origin along direction (unit) through up to bounces further
  // reflections; false when it is still blocked after them. direction becomes the leaving
  // one, carried is multiplied by R per reflection.
  bool followReflections(Vec3 origin, Vec3& direction, double& carried) const;
  // bounces > 0: whether the lamp's ray along direction (unit) reaches distanceMm unblocked.
  bool litFromLamp(const Vec3& lamp, const Vec3& direction, double distanceMm) const;
  // bounces > 0: the ray from origin along direction (unit) meets no triangle.
  bool escapesDirectly(const Vec3& origin, const Vec3& direction) const;
  // bounces > 0: vertexLit_ for mesh_'s positions.
  void computeVertexLight();
  static constexpr std::size_t kTrianglesPerBlock = 128;
  // emitters_ and emitterWeight_ from the construction positions (rotationalSymmetry).
  void chooseEmitters();
  void computeDirect();
  // The direct light from horizon_'s thresholds (its last update succeeded).
  void computeDirectFromHorizon();
  // The occlusion rays' scene, built on first use and refit to mesh_ when stale.
  const Scene& occlusionScene();
  template <class Body>
  void parallelOver(std::size_t count, Body&& body) const;

  TriangleMeshView mesh_;
  LampSampler lamp_;
  double reflectance_;
  CGammaMatrix grid_;
  FastOptions options_;
  CellSplatter splatter_;
  std::vector<double> omega_;
  double smallestGammaStepRad_ = 0;
  std::unique_ptr<HeightFieldHorizon> horizon_;  // null when the mesh is no height field (or exactVisibility is off)
  bool heightFieldHolds_ = false;  // horizon_'s last update succeeded: its hypotheses hold for mesh_
  std::unique_ptr<Scene> scene_;            // for the direct light's occlusion rays; built on first use
  bool sceneStale_ = false;                 // mesh_ moved since scene_ was last refit
  std::vector<double> cosGammaLo_, cosGammaHi_, sinGammaLo_, sinGammaHi_;  // per γ cell, cos and sin of its lower and upper edge
  std::vector<double> columnFlux_;  // measured lamps: per cell and C sample, the unoccluded flux of that column (lm)
  std::vector<double> samplePrefixFlux_;  // measured lamps: per cell and C sample, n + 1 running fluxes over its cos γ samples (lm)
  std::vector<double> unoccludedFlux_;      // lm per cell, the lamp's flux into the cell
  std::vector<float> occlusionDirections_;   // xyz per classifying ray, occlusionSamples² per cell
  std::vector<float> visibilityDirections_;  // xyz per visibility ray, visibilitySamples² per cell
  std::vector<double> visibilityWeights_;    // the lamp's intensity along each visibility ray
  std::vector<double> directFlux_;  // lm per cell
  double directTotal_ = 0;
  // Per triangle, what depositReflected added for it and the corners it had then (an
  // optimizer's evaluations mostly move a few vertices: the other triangles are replayed).
  // Each block of triangles touches only its own entries.
  struct TriangleCache {
    bool recorded = false;  // sampleFlux and deposits are those of corners
    bool heightField = false;  // recorded while heightFieldHolds_ (a triangle lit from behind is culled then)
    int movedInARow = 0;    // evaluations in a row (up to 2) at which the corners had moved
    std::array<float, 9> corners{};
    std::vector<double> sampleFlux;  // each sample's intercepted flux, in order
    std::vector<CellSplatter::Deposit> deposits;
  };
  mutable std::vector<TriangleCache> triangleCache_;
  std::vector<unsigned char> vertexLit_;  // bounces > 0: per vertex, whether the lamp's centre sees it
  std::vector<std::uint32_t> emitters_;  // the triangles that reflect (all, or one per orbit: rotationalSymmetry)
  std::vector<double> emitterWeight_;    // per emitter, the triangles whose light it carries (its orbit's size)
};

// How coarse options' split (fixed, with maxSubtriangleDeg if any, coarsened by a spherical
// lamp's blur as the reflected light's is) leaves the reflected light of mesh: the widest
// sub-triangle, in degrees across seen from the lamp as maxSubtriangleDeg measures, and the
// share of the solid angle the mesh's triangles subtend that lies in triangles whose
// sub-triangles are wider than limitDeg. (With poleDisc the triangles lit near a pole may be split
// finer than counted here; the adaptive footprintCells split is not counted.)
struct SplitCoarseness {
  double widestDeg = 0.0;
  double shareWider = 0.0;
  double samples = 0.0;  // sub-triangles in all (the split's cost)
};
SplitCoarseness splitCoarseness(const TriangleMeshView& mesh, const Lamp& lamp, const FastOptions& options, double limitDeg);

// A one-off fast far field checked against the same with a finer split: where pieces wider than
// the grid's γ spacing hold 5 % of the solid angle the reflector subtends, the far field is
// computed again with pieces at most half the spacing across (maxSubtriangleDeg; up to
// kMaxSplit a side, the blur's coarsening kept) and compared. Not checked when the pieces are
// fine enough or the finer split would be no finer (skipped says so when maxSubtriangleDeg asked
// for finer pieces than it gives); nor, with skipped saying why, when it would take over 2^24
// pieces or the grid has over 2^18 cells (a second evaluation would cost as much as the first).
struct FastSplitCheck {
  bool checked = false;
  std::string skipped;         // why not, when pieces are wider than the spacing but it was not checked
  double spacingDeg = 0.0;     // the grid's smallest γ step
  double widestDeg = 0.0;      // the split's widest piece
  double finerWidestDeg = 0.0;  // the finer split's
  double finerPieceRatio = 0.0;  // its pieces over the split's
  double relativeChange = 0.0;   // solid-angle-weighted l2 of the difference over the finer far field's
  // The cell that moves most among those holding at least a tenth of the finer far field's peak
  // and at least as wide as the finer pieces asked for (half the spacing): its C, γ, and its
  // intensity in both (cd).
  double worstC = 0.0, worstGamma = 0.0, worstCd = 0.0, worstFinerCd = 0.0;
  double seconds = 0.0;
  // Worth a warning: the far field moves by 5 % overall, or by 20 % in a cell that holds a tenth
  // of the peak (a 16 x 16 plane's nadir cap, 28 % low, weighs 4 % overall).
  bool significant() const {
    return checked && (relativeChange >= 0.05 || (worstFinerCd > 0.0 && std::abs(worstCd - worstFinerCd) >= 0.2 * worstFinerCd));
  }
};
FastSplitCheck checkFastSplit(const TriangleMeshView& mesh, const Lamp& lamp, double reflectance, const CGammaMatrix& grid,
                              const FastOptions& options, const CGammaMatrix& farField);

// One-off evaluation.
FastResult fastFarField(const TriangleMeshView& mesh, const Lamp& lamp, double reflectance, const CGammaMatrix& grid,
                        const FastOptions& options = {});

}  // namespace reflector
