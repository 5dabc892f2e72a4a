#pragma once
// A reflector as manufactured to a tolerance: its heights with a seeded form error added. Used by
// `simulate --form-error-mm` (how far a design's far field moves when the shop makes it to σ) and
// by `experiment unseen` (the target reflector as made: how much of a target any manufactured
// reflector could reproduce).

#include <cstdint>
#include <vector>

#include "geometry/lattice.h"
#include "problem/problem.h"
#include "simulation/optical_set.h"

namespace reflector {

// The heights of `lattice` (one per lattice point, the problem's border) with a form error: one
// normal deviate × sigmaMm per parameter of the deviation lattice (the same border at
// deviationLattice, under the problem's symmetry, its parameters as the optimizer's), interpolated
// onto `lattice` as the optimizer resamples (resampleHeights, then symmetrized), added to the
// free points' heights and clamped into the case [0, case_height_mm] (a height already outside
// it: no further out than it was); fixed points keep theirs. Drawn on `lattice` itself the error
// is a tooth at every parameter (every point, or every ring under rotational symmetry: a rough
// finish, slope errors up to σ√2 per spacing); drawn coarser it is a smooth form error, what
// spinning, pressing or hydroforming leaves. Seeded by draw alone (a stream of its own): the
// same draw gives the same error on any lattice of the same deviation lattice; sigmaMm 0 gives
// the heights as they are. Throws std::invalid_argument on a negative or non-finite sigmaMm,
// heights that are not one per lattice point, or a deviation lattice finer than `lattice` or
// with no point inside the border.
std::vector<double> formErrorHeights(const Problem& problem, const Lattice& lattice, const std::vector<double>& heights,
                                     double sigmaMm, std::uint64_t draw, LatticeSize deviationLattice);

// The deviation lattice a form error is drawn on when none is asked for: the problem's start
// lattice (grid.nx × grid.ny) doubled once, at most `lattice`'s own size — a form error smooth
// over a few cells, as a formed sheet's is.
LatticeSize defaultFormLattice(const Problem& problem, const Lattice& lattice);

}  // namespace reflector
