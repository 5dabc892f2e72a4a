#pragma once
// Resolution doubling (paper 8.3.2): when the wrapper has no vertex left to add, the lattice
// doubles on both axes, nx × ny -> 2nx × 2ny, and the new lattice starts from the current
// surface: its free heights are the ScatteredAkima interpolation (akima.h) of the current free
// heights. Only free heights are data (the border is not), so a plane stays exactly the same
// plane. The lattice is cell-centred: no old point lies on the doubled lattice (each sits at the
// common corner of four new cells), so the new heights interpolate the old everywhere.

#include <vector>

#include "geometry/lattice.h"

namespace reflector {

struct DoubledLattice {
  Lattice lattice;
  std::vector<double> heights;  // mm, pointCount() of the new lattice, fixed points 0
};

// True when doubling stays within max_nx × max_ny.
bool canDouble(const Lattice& lattice, int maxNx, int maxNy);

// The doubled lattice and its heights. Throws std::invalid_argument when the current lattice
// has no free point or heights has the wrong size.
DoubledLattice doubleResolution(const Lattice& lattice, const std::vector<double>& heights);

// Heights of one lattice interpolated (ScatteredAkima of its free heights) on another lattice's
// free points.
std::vector<double> resampleHeights(const Lattice& from, const std::vector<double>& heights, const Lattice& to);

}  // namespace reflector
