#include "app/form_error.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/rng.h"
#include "geometry/resolution.h"
#include "geometry/symmetry_map.h"

namespace reflector {

namespace {

// Stream 0x746f6c ("tol") of a form error's draw.
constexpr std::uint64_t kFormErrorStream = 0x746f6cull;

}  // namespace

std::vector<double> formErrorHeights(const Problem& problem, const Lattice& lattice, const std::vector<double>& heights,
                                     double sigmaMm, std::uint64_t draw, LatticeSize deviationLattice) {
  if (!(sigmaMm >= 0.0) || !std::isfinite(sigmaMm)) {
    throw std::invalid_argument("formErrorHeights: sigma must be finite and at least 0");
  }
  if (heights.size() != lattice.pointCount()) {
    throw std::invalid_argument("formErrorHeights: expected one height per lattice point");
  }
  if (deviationLattice.nx < 1 || deviationLattice.ny < 1 || deviationLattice.nx > lattice.nx() ||
      deviationLattice.ny > lattice.ny()) {
    throw std::invalid_argument("formErrorHeights: the deviation lattice is empty or finer than the reflector's");
  }
  const Vec2 axis(problem.lamp.positionMm.x, problem.lamp.positionMm.y);
  const bool own = deviationLattice.nx == lattice.nx() && deviationLattice.ny == lattice.ny();
  const Lattice coarse = problem.lattice(deviationLattice.nx, deviationLattice.ny);
  if (!own && coarse.freeIndices().empty()) {
    throw std::invalid_argument("formErrorHeights: the deviation lattice has no point inside the border");
  }
  const ParameterMap coarseMap(own ? lattice : coarse, problem.symmetry, axis);
  Rng rng(draw, kFormErrorStream);
  std::vector<double> moves(coarseMap.parameterCount());
  for (double& move : moves) move = sigmaMm * rng.normal();
  // The moves' own heights (0 at fixed points), resampled when drawn coarser, add to the heights.
  std::vector<double> offsets = coarseMap.heightsFromParameters(moves);
  if (!own) {
    const ParameterMap map(lattice, problem.symmetry, axis);
    offsets = map.symmetrize(resampleHeights(coarse, offsets, lattice));
  }
  // Into the case, or where a height lies outside it, no further out than it: the error moves
  // the heights as they are (a reflector given above its case compared with copies clamped into
  // it read 445.8 against 571.8 at a form error of 1e-9 mm; helper-70).
  std::vector<double> result = heights;
  for (std::size_t i = 0; i < result.size(); ++i) {
    if (!lattice.isFree(i)) continue;
    result[i] = std::clamp(result[i] + offsets[i], std::min(0.0, heights[i]), std::max(problem.caseHeightMm, heights[i]));
  }
  return result;
}

LatticeSize defaultFormLattice(const Problem& problem, const Lattice& lattice) {
  const LatticeSize start = startLatticeSize(problem);
  return {std::clamp(2 * start.nx, 1, lattice.nx()), std::clamp(2 * start.ny, 1, lattice.ny())};
}

}  // namespace reflector
