#pragma once
// A manufacturing constraint on the reflector (the problem's max_slope_deg): no face of the
// surface steeper than a limit from the horizontal. Spinning, deep drawing and hydroforming
// need walls short of vertical; an optimizer left free builds walls of 88° (measured on the
// 64 × 64 circle's designs: two thirds of their area steeper than 80°).
//
// limitSlopes lowers heights until every face of the surface meets the limit: the largest
// lowering-only repair, face by face, of each steep face's highest free corner (the border's
// vertices stay at z = 0), swept forwards and backwards until no face is steeper. Heights are
// only ever lowered, never below 0, so the result stays inside the case; a surface that already
// meets the limit is returned unchanged.

#include <vector>

#include "geometry/reflector_surface.h"
#include "geometry/symmetry_map.h"

namespace reflector {

// The steepest face's slope of the surface with these lattice heights (degrees from the horizontal).
double steepestFaceDeg(const ReflectorSurface& surface, const std::vector<double>& heights);

// Heights (pointCount() values, mm) whose surface has no face steeper than maxSlopeDeg, which
// must lie in (0, 90). Throws std::invalid_argument otherwise or on a size mismatch.
std::vector<double> limitSlopes(const ReflectorSurface& surface, std::vector<double> heights, double maxSlopeDeg);

// The same keeping a symmetry: each group of lattice points that must share one height
// (ParameterMap::equalHeightGroups) is lowered to its lowest member after each repair, and the
// two alternate until neither moves a height (both only lower, so they meet). The face-by-face
// repair alone is not symmetric (each cell has one diagonal): a rotational design limited to
// 60° had points at one radius 3.3 mm apart, a bilateral one mirror images 0.3 mm apart.
std::vector<double> limitSlopes(const ReflectorSurface& surface, std::vector<double> heights, double maxSlopeDeg,
                                const std::vector<std::vector<std::size_t>>& equalHeightGroups);

// What the limit keeps of a symmetry: the groups that share one height and, under rotational
// symmetry, the rings of free points by radius, so that the turned part's profile through their
// heights (profile.csv) keeps the limit too. The faces alone did not: rings 0.4 mm apart in
// radius but far apart on the lattice were lowered unrelated, and the 45°-limited 64 × 64
// circle's profile rose and fell in a saw-tooth with segments of 85°.
struct SlopeSymmetry {
  std::vector<std::vector<std::size_t>> equalHeightGroups;  // ParameterMap::equalHeightGroups
  struct Ring {
    double radiusMm = 0.0;
    std::vector<std::size_t> points;
  };
  std::vector<Ring> rings;   // ascending radius (points within 1e-6 mm); empty unless rotational
  double rimRadiusMm = 0.0;  // > 0: the profile meets z = 0 there (a circle border about the axis)
};
SlopeSymmetry slopeSymmetry(const ParameterMap& map, const Lattice& lattice);

// The same keeping the rings' profile as well: after each levelling, the rings' heights are
// lowered to the largest profile of slope at most maxSlopeDeg under them (a forward and a
// backward sweep over the radii, from 0 at the rim when there is one), the three alternating
// until none moves a height.
std::vector<double> limitSlopes(const ReflectorSurface& surface, std::vector<double> heights, double maxSlopeDeg,
                                const SlopeSymmetry& symmetry);

}  // namespace reflector
