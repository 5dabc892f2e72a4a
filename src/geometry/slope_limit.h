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

}  // namespace reflector
