#pragma once
// The height lattice (paper section 6): nx × ny points over the border's bounding box, one at
// the centre of each of nx × ny equal cells,
//   x_k = xmin + (k + 0.5)·W/nx,  y_l = ymin + (l + 0.5)·D/ny   (mm),
// indexed l·nx + k (row l = y index, row 0 at the smallest y). A 200 × 100 mm rectangle with
// nx = 2, ny = 4 has 8 points, all inside; doubling gives 2nx × 2ny points.
//
// Points strictly inside the border, farther than snapTolerance() from it, are *free*: they
// carry the heights the optimizer moves (paper constraint 3 keeps them in [0, case height]).
// Every other point is *fixed*: outside the border, or so close to it (closer than the snap
// tolerance, 1e-3 of the smaller cell side) that the tessellation snaps it onto the border at
// z = 0 (constraint 2) rather than make a sliver triangle.
//
// Heights over a lattice are a std::vector<double> of pointCount() values in mm; entries of
// fixed points are ignored and kept at 0.

#include <array>
#include <string>
#include <vector>

#include "geometry/border.h"

namespace reflector {

// How the tessellation (tessellation.h) splits the cells between the lattice points: all along
// one diagonal, as the paper's Fig. 10 (Paper), or mirrored about the border frame's x axis
// (MirroredY: the triangles at y > 0 are the mirror images of those at y < 0) or about both
// axes (MirroredXY), so that heights that are mirror images (symmetry bilateral, biaxial) give a
// mesh, and a far field, that are mirror images too.
enum class CellSplit { Paper, MirroredY, MirroredXY };

// Fraction of the smaller cell side under which lattice points, border crossings and border
// corners closer than that are merged into one vertex.
inline constexpr double kSnapFraction = 1e-3;

class Lattice {
 public:
  // Throws InputError when nx or ny is < 1.
  Lattice(Border border, int nx, int ny, CellSplit split = CellSplit::Paper);

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  std::size_t pointCount() const { return static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_); }
  std::size_t index(int k, int l) const { return static_cast<std::size_t>(l) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(k); }
  int column(std::size_t index) const { return static_cast<int>(index % static_cast<std::size_t>(nx_)); }
  int row(std::size_t index) const { return static_cast<int>(index / static_cast<std::size_t>(nx_)); }

  const Border& border() const { return border_; }
  const Bounds2& bounds() const { return border_.bounds(); }
  double cellWidth() const { return cellWidth_; }  // W / nx (mm)
  double cellDepth() const { return cellDepth_; }  // D / ny (mm)
  double snapTolerance() const { return snapTolerance_; }  // mm
  CellSplit cellSplit() const { return split_; }

  double x(int k) const { return bounds().min.x + (k + 0.5) * cellWidth_; }
  double y(int l) const { return bounds().min.y + (l + 0.5) * cellDepth_; }
  Vec2 point(std::size_t index) const { return {x(column(index)), y(row(index))}; }

  bool isFree(std::size_t index) const { return free_[index] != 0; }
  // Free point indices, ascending.
  const std::vector<std::size_t>& freeIndices() const { return freeIndices_; }
  std::size_t freeCount() const { return freeIndices_.size(); }

  // The free points among the up to 8 lattice neighbours (k ± 1, l ± 1) of index, ascending.
  std::vector<std::size_t> freeNeighbours(std::size_t index) const;
  // The lattice index nearest to p (clamped into the lattice).
  std::size_t nearestIndex(Vec2 p) const;
  // The lattice index whose point is within 1e-9 of a cell of p, or -1.
  long indexAt(Vec2 p) const;

  // The same border and cell split with a different resolution.
  Lattice withResolution(int nx, int ny) const { return Lattice(border_, nx, ny, split_); }

  std::string toString() const;

 private:
  Border border_;
  int nx_, ny_;
  CellSplit split_ = CellSplit::Paper;
  double cellWidth_, cellDepth_, snapTolerance_;
  std::vector<unsigned char> free_;
  std::vector<std::size_t> freeIndices_;
};

}  // namespace reflector
