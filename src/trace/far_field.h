#pragma once
// Finding the far-field cell of a direction quickly, for the tracer's and the fast method's
// inner loops.
//
// CellLocator gives the same answer as photometry's cGammaFromDirection + locateCell (up
// to ties exactly on a cell edge) without trigonometry, degrees or fmod: γ is found from the
// direction's z alone (cos γ = −z) by a lookup table over cos γ that gives the first
// candidate cell, refined against the exact cos γ edges; C likewise from a pseudo-angle of
// (x, y) (monotone in the true angle, one division), refined against the edges' own
// pseudo-angles. Any C and γ spacing works; a lookup rarely needs more than one refinement.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "photometry/cgamma_matrix.h"

namespace reflector {

class CellLocator {
 public:
  explicit CellLocator(const CGammaMatrix& grid);

  static constexpr std::size_t kOutside = static_cast<std::size_t>(-1);
  // C-major index (i · t + j) of the cell containing the unit direction, or kOutside when
  // its γ lies beyond the grid's γ cells.
  std::size_t cellOf(const Vec3& direction) const {
    const double cosGamma = -direction.z;
    if (cosGamma > cosFirstEdge_ || cosGamma < cosLastEdge_) return kOutside;
    const std::size_t j = gammaIndex(cosGamma);
    if (cCount_ == 1) return j;
    return cIndex(direction.x, direction.y) * gammaCount_ + j;
  }

  // γ index of cos γ (inside the grid's γ cells), and C index of the horizontal part (x, y).
  std::size_t gammaIndex(double cosGamma) const {
    const double scaled = (cosGamma + 1.0) * (0.5 * kGammaBins);
    std::size_t j = gammaStart_[static_cast<std::size_t>(std::clamp(scaled, 0.0, kGammaBins - 1.0))];
    while (j < cosInteriorEdges_.size() && cosInteriorEdges_[j] >= cosGamma) ++j;
    return j;
  }
  std::size_t cIndex(double x, double y) const {
    // The pole direction counts as C = 0 like cGammaFromDirection.
    if (x == 0.0 && y == 0.0) return cellAtZero_;
    // Rotate so that the first cell's lower edge lies at pseudo-angle 0: no wrap below.
    const double p = pseudoAngle(x * cosFirstEdge0_ + y * sinFirstEdge0_, y * cosFirstEdge0_ - x * sinFirstEdge0_);
    std::size_t i = cStart_[static_cast<std::size_t>(std::clamp(p * (kCBins / 4.0), 0.0, kCBins - 1.0))];
    while (i + 1 < cCount_ && p >= cEdgePseudo_[i + 1]) ++i;
    return i;
  }

  // A function of (x, y) ≠ 0 in [0, 4) increasing with the angle atan2(y, x) taken in [0, 2π).
  static double pseudoAngle(double x, double y) {
    const double r = y / (std::abs(x) + std::abs(y));
    return x < 0.0 ? 2.0 - r : (y >= 0.0 ? r : 4.0 + r);
  }

 private:
  // Small enough (2 × 2 KiB) to stay in L1 next to the tally and Embree's working set.
  static constexpr std::size_t kGammaBins = 1024, kCBins = 1024;
  std::size_t gammaCount_ = 0, cCount_ = 0;
  double cosFirstEdge_ = 1, cosLastEdge_ = -1;  // cos γ of the outer γ edges
  std::vector<double> cosInteriorEdges_;         // cos γ of the t − 1 inner γ edges, descending
  std::vector<std::uint16_t> gammaStart_;         // per cos γ bin: a lower bound of the γ index
  double cosFirstEdge0_ = 1, sinFirstEdge0_ = 0;  // the first C cell's lower edge direction
  std::vector<double> cEdgePseudo_;              // lower C edge of each cell, pseudo-angle from the first
  std::vector<std::uint16_t> cStart_;            // per pseudo-angle bin: a lower bound of the C index
  std::size_t cellAtZero_ = 0;                   // C index of C = 0
};

// Deposits flux that arrives over a small region of directions rather than at a point: the
// region (solid angle Ω around a centre direction) is taken as a square of side √Ω on the
// sphere, i.e. [γ ± √Ω/2] × [C ± √Ω/(2 sin γ)], and its flux is shared among the cells it
// overlaps in proportion to the overlapped solid angle (cos γ measure in γ, angle in C).
// Flux stays in the grid's γ range (the square is clipped and renormalized there); a square
// around a pole spreads over the whole ring of C cells — or, with poleDisc, within 2.5 disc
// radii (side / √3) of a pole the grid holds, the footprint is deposited in whole or part as
// the disc of the square's variance, round about the pole. This removes most of the aliasing a
// point deposit shows when regions are comparable to cells. No trigonometric call in the
// common case: the square's γ edges come from angle-addition formulas on precomputed cosines,
// its C position from a short arctangent series of the offset to the centre cell's edge.
class CellSplatter {
 public:
  // poleDisc: footprints near a pole as discs (below); else as γ × C rectangles everywhere.
  explicit CellSplatter(const CGammaMatrix& grid, bool poleDisc = false);
  // Adds flux to cellFlux (C-major, grid-sized); returns false (and adds nothing) when the
  // centre lies outside the grid's γ cells.
  bool splat(const Vec3& direction, double solidAngle, double flux, std::vector<double>& cellFlux) const;
  // The same, and appends each addition (cell, flux) to record in the order it was made:
  // replaying record onto the same buffer adds exactly what this call added.
  struct Deposit {
    std::uint32_t cell;
    double flux;
  };
  bool splat(const Vec3& direction, double solidAngle, double flux, std::vector<double>& cellFlux,
             std::vector<Deposit>& record) const;
  // Whether the unit direction lies within reach (rad) of a pole the grid's γ cells hold,
  // where (with poleDisc) a footprint within 2.5 of its disc radii (side / √3) is deposited as
  // a disc, in part or whole (see splatTo).
  bool nearPole(const Vec3& direction, double reach) const {
    const double cosReach = reach < kPi ? std::cos(reach) : -1.0;
    return (gammaEdgesRad_.front() == 0.0 && -direction.z > cosReach) ||
           (gammaEdgesRad_.back() >= kPi && direction.z > cosReach);
  }

 private:
  template <class Add>
  bool splatTo(const Vec3& direction, double solidAngle, double flux, Add&& add) const;
  // A footprint near a pole, as the disc of its variance (see splatTo): its centre r0 from the
  // pole, radius in rad.
  static constexpr double kPoleDiscMaxHalfSide = 0.5, kPoleDiscReach = 2.5;
  template <class Add>
  void splatDiscAtPole(const Vec3& direction, double r0, double radius, bool nadir, double flux, Add&& add) const;
  CellLocator locator_;
  std::size_t cCount_, gammaCount_;
  std::vector<double> cEdgesRad_;      // s + 1 ascending edges, cEdgesRad_[s] = cEdgesRad_[0] + 2π
  std::vector<double> cEdgeCos_, cEdgeSin_;  // direction of each cell's lower C edge
  std::vector<double> gammaEdgesRad_;  // t + 1 ascending edges
  std::vector<double> cosGammaEdges_;  // their cosines, descending
  double sinFirstGammaEdge_ = 0, sinLastGammaEdge_ = 0;
  bool poleDisc_ = false;
};

}  // namespace reflector
