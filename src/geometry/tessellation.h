#pragma once
// Tessellation of the lattice inside the border (paper section 6, Fig. 10), in the plane z = 0.
//
// The cells are the rectangles between consecutive grid lines
//   {−∞, x_0 … x_{nx−1}, +∞} × {−∞, y_0 … y_{ny−1}, +∞}
// (the outer strips reach the bounding box, which the border never leaves). A cell wholly
// inside the border gives two triangles (diagonal from its lower-left to its upper-right
// lattice point; mirrored on one side of an axis under a mirrored cell split, below). A cell the border crosses is clipped against the border polygon (concave
// borders can leave several pieces per cell); each piece — its inside lattice points, the
// border's crossings with the grid lines and the border corners inside the cell — is
// triangulated by ear clipping.
//
// Vertices are shared between cells through stable keys (lattice index; crossing = border edge
// × grid line; border corner), so the result is manifold with one boundary loop on the border.
// A point on a grid line counts as lying on its +x / +y side, so borders through lattice lines
// or points need no special case. Then vertices closer than Lattice::snapTolerance() are merged
// (border corner > crossing > lattice point), so no triangle is degenerate: a crossing next to
// a corner becomes the corner, a lattice point next to the border becomes a fixed border vertex.

#include <array>
#include <string>
#include <vector>

#include "geometry/lattice.h"

namespace reflector {

struct TessellationVertex {
  Vec2 position{0.0};     // mm, z = 0 plane
  long latticeIndex = -1;  // the free lattice point this vertex carries, or −1: fixed on the border at z = 0
};

struct Tessellation {
  std::vector<TessellationVertex> vertices;
  std::vector<std::array<unsigned, 3>> triangles;  // counter-clockwise seen from +z
  std::size_t mergedVertices = 0;                  // vertices removed by snapping
  // The lattice asked for mirrored cells (Lattice::cellSplit) and the region is symmetric, so
  // the triangles on the upper side of each axis are the lower side's mirror images.
  bool mirrored = false;
};

// With a mirrored cell split (Lattice::cellSplit) and a border region that is symmetric about
// the border frame's axis (x axis: y -> −y; with MirroredXY the y axis too), the triangles
// on the upper side are then replaced by the mirror images of the lower side's, so mirrored
// heights give a mirrored mesh: the inner cells are split along mirrored diagonals and the
// border cells' ear clipping is mirrored. The row of cells the axis runs through (the middle
// row of an even lattice) keeps its triangles: its inner cells are planar under mirrored
// heights, whichever diagonal splits them (its border cells are not, the one asymmetry left). A
// region that is not symmetric keeps the paper's split (mirrored stays false).
//
// Tessellates the lattice's border region. Throws std::logic_error if the construction fails
// (a bug, never a user error: every validated border works).
Tessellation tessellate(const Lattice& lattice);

}  // namespace reflector
