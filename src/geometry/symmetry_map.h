#pragma once
// The parameter vector η ↔ lattice heights, for each symmetry of the problem file.
//
//   none        one parameter per free lattice point.
//   bilateral   mirror y -> −y (about the border frame's x axis): a free point and its mirror
//               share one parameter; points on y = 0 are their own mirror. The paper's 2×4 start
//               on a centred rectangle has 4 parameters.
//   biaxial     mirror x -> −x and y -> −y: up to four points share one parameter.
//   rotational  h depends on r, the distance from the lamp's vertical axis, only: a radial
//               profile with K knots at r_k = r_min + k·(r_max − r_min)/(K − 1) over the free
//               points' radii, K = min(max(nx, ny)/2 + 1, distinct radii, 64) (K = 1: a constant),
//               interpolated PIECEWISE LINEARLY in r (linear in η, so heights -> η is a least-
//               squares fit, with a 1e-9-weighted second-difference term that fills knots no
//               point constrains).
// A point whose mirror image is not a free lattice point (the border is not symmetric, or the
// lattice is not centred on the axis) keeps its own parameter.
// Parameters are ordered by their smallest lattice index; heights are in mm.

#include <optional>
#include <string>
#include <vector>

#include "geometry/lattice.h"

namespace reflector {

enum class SymmetryKind { None, Bilateral, Biaxial, Rotational };
const char* symmetryKindName(SymmetryKind kind);

class ParameterMap {
 public:
  // axis: the rotational symmetry's axis (the lamp's x, y in mm); unused otherwise.
  ParameterMap(const Lattice& lattice, SymmetryKind kind, Vec2 axis = Vec2(0.0));

  SymmetryKind kind() const { return kind_; }
  std::size_t parameterCount() const { return kind_ == SymmetryKind::Rotational ? knotRadii_.size() : members_.size(); }

  // Lattice heights (pointCount() values, fixed points 0) of a parameter vector.
  // Throws std::invalid_argument on a size mismatch.
  std::vector<double> heightsFromParameters(const std::vector<double>& parameters) const;
  // The parameters that best reproduce heights: the mean over each class, or the radial
  // least-squares fit. Exact when the heights are symmetric (rotational: when they follow a
  // piecewise-linear profile on the knots).
  std::vector<double> parametersFromHeights(const std::vector<double>& heights) const;
  // heightsFromParameters(parametersFromHeights(h)): the symmetric part of h.
  std::vector<double> symmetrize(const std::vector<double>& heights) const;
  // The same with every parameter clamped into [low, high] first, so the symmetric part stays
  // in that range wherever h does: a class mean already does, but the rotational least-squares
  // profile overshoots at a kink between knots (a shape clamped at 0 before the border, e.g. the
  // 64 × 64 circle's sphere start: knots up to 0.1 mm below 0, the case penalty 17× its Error_2).
  std::vector<double> symmetrizeWithin(const std::vector<double>& heights, double low, double high) const;

  // Class maps (none, bilateral, biaxial): the free lattice points each parameter sets, and
  // the parameter of a free point (−1 for fixed points or rotational maps).
  const std::vector<std::vector<std::size_t>>& members() const { return members_; }
  // The free lattice points the symmetry asks to share one height, each group of two or more:
  // a class map's classes, or a rotational map's points at one radius (to 1e-6 mm). What a
  // lowering that breaks the symmetry (the slope limit, face by face) must level again.
  std::vector<std::vector<std::size_t>> equalHeightGroups() const;
  long parameterOfPoint(std::size_t index) const { return parameterOfPoint_[index]; }
  // Rotational maps: the knots' radii (mm) and each free point's radius.
  const std::vector<double>& knotRadii() const { return knotRadii_; }
  // Class maps: how many free points lack a free mirror image (a border not symmetric about
  // the axes, a lattice not centred on them), and a warning saying so (nullopt when none do).
  std::size_t unmatchedPoints() const { return unmatchedPoints_; }
  std::optional<std::string> unmatchedWarning() const;
  Vec2 axis() const { return axis_; }

 private:
  double radiusOf(std::size_t index) const;

  const Lattice* lattice_;
  SymmetryKind kind_;
  Vec2 axis_;
  std::vector<std::vector<std::size_t>> members_;
  std::vector<long> parameterOfPoint_;
  std::vector<double> knotRadii_;
  std::size_t unmatchedPoints_ = 0;
  std::size_t aloneUnmatched_ = 0;  // of them, with no image at all among the free points: their own height
};

// Above this a symmetrized shape is reported (a mesh read from floats is symmetric only to its
// rounding, ~4e-6 mm at 60 mm).
inline constexpr double kSymmetrizedNoteMm = 1e-4;
// The warning for a start shape that symmetrizing moved by up to movedMm. A class map averages
// mirror images, which moves only a shape that is not symmetric; the rotational map fits its
// profile's knots by least squares, linear between them, which also moves an exactly rotational
// curved shape (0.073 mm for a paraboloid start of f = 40 mm on circle.json's border at 16 × 16),
// most at a kink (3.4 mm for its own sphere start, which meets 0 inside the border).
std::string symmetrizedShapeWarning(const ParameterMap& map, double movedMm);

}  // namespace reflector
