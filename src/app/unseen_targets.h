#pragma once
// Reachable targets the optimizer has never seen, for `reflector experiment unseen` (the
// issue's "any reachable distribution for a given border, lamp and case"): a base problem's
// target reflector on its finest lattice, lowered and roughened by seeded random amounts per
// parameter of its symmetry, clamped into the case. Every such surface lies on the lattice the
// optimizer ends at, so its far field is reachable; none belongs to a family the optimizer
// starts from (the conic start's biconics).
//
// Each target is written as a problem file of its own (the base problem with this target, its
// relative file names made absolute) beside its heights CSV, so `reflector design` reruns it.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "geometry/lattice.h"
#include "problem/problem.h"
#include "simulation/optical_set.h"

namespace reflector {

// The recipe: every parameter is lowered by one lower_mm drawn per target from
// [lowerMinMm, lowerMaxMm] and gets its own bump drawn from [−bump_mm, bump_mm], bump_mm drawn
// per target from [bumpMinMm, bumpMaxMm]; then clamped into [0, case height].
// With bumpLattice the bumps are drawn per parameter of that coarser lattice (of the same
// border) and interpolated onto the finest (ScatteredAkima, resolution.h), then the surface is
// symmetrized and clamped: a smooth reachable target whose profile varies on that lattice's
// scale, where the default draws a bump per parameter of the finest (a saw-tooth on fine lattices).
struct UnseenRecipe {
  double lowerMinMm = 4, lowerMaxMm = 8;
  double bumpMinMm = 4, bumpMaxMm = 6;
  std::optional<LatticeSize> bumpLattice;
};

struct UnseenTarget {
  int index = 0;                // 1-based; with the recipe it fixes every random draw
  Lattice lattice;              // the base problem's finest lattice
  std::vector<double> heights;  // pointCount() values, mm, symmetric, in [0, case]
  double lowerMm = 0, bumpMm = 0;
  std::size_t clampedCount = 0;  // parameters the clamp moved
};

// The base problem file as JSON with its file names (lamp distribution, shape and target
// files) made absolute against the file's directory, and, when finest is given, its finest
// lattice (grid.max_nx × grid.max_ny) replaced. Throws InputError naming the file.
nlohmann::json portableProblemJson(const std::filesystem::path& problemFile, std::optional<LatticeSize> finest);

// The base surface of the recipe: the problem's target shape at targetLatticeSize (its start
// shape when the target is a distribution file).
ShapeSpec unseenBaseShape(const Problem& problem);

// Target `index` (≥ 1) of the recipe for the problem (parsed from portableProblemJson).
UnseenTarget makeUnseenTarget(const Problem& problem, int index, const UnseenRecipe& recipe = {});

// Writes DIR/NAME.csv (the heights) and DIR/NAME.json (base with name NAME and the target
// {"shape": {"shape": "heights", "file": "NAME.csv"}} at the base target's rays and seed),
// atomically; returns the problem file's path.
std::filesystem::path writeUnseenProblem(const nlohmann::json& base, const Problem& baseProblem,
                                         const UnseenTarget& target, const std::filesystem::path& dir,
                                         const std::string& name);

// The target reflector as manufactured to a tolerance: formErrorHeights (app/form_error.h) of
// the target's heights, sigmaMm × a normal deviate per parameter of the deviation lattice (the
// target's own lattice or a coarser one). How far such copies' far fields lie from the target says
// how much of it a manufactured reflector could reproduce at all. Throws std::invalid_argument on
// a negative or non-finite sigmaMm or a deviation lattice finer than the target's.
std::vector<double> manufacturedHeights(const Problem& problem, const UnseenTarget& target, double sigmaMm,
                                        std::uint64_t draw, LatticeSize deviationLattice);

// The straight path in heights from a design to the target reflector, judged by the fast
// method as the problem's simulation block sets it up for a design's search
// (designEvaluatorOptions) against the fast far field of the target reflector, so that it ends
// at 0: Error_used at (1 − t) · design + t · target for t = 0, 1/steps, …, 1 (the design
// resampled onto the target's lattice when it ended on another; the path stays in the case, as
// both ends do: a resampled design is clamped into it). Where the path rises above the design's own error the design lies in another
// basin of the search's own model, and a local search from it does not reach the target; where
// it falls all the way, the search stopped short in the target's basin.
struct BasinPath {
  std::vector<double> errors;  // cd·sr^½, steps + 1 values; front() the design's, back() 0
  double peak() const;         // the largest
  // How far the path rises above the design's own error, as a fraction of it (0: never).
  double rise() const;
};

// steps ≥ 1; designHeights: designLattice.pointCount() values, mm (a lattice of the target's
// border). Throws std::invalid_argument on steps < 1 or a height count that does not fit.
BasinPath basinPath(const Problem& problem, const UnseenTarget& target, const Lattice& designLattice,
                    const std::vector<double>& designHeights, int steps = 10);

// A path rising more than this fraction above the design's error counts as a barrier.
inline constexpr double kBasinBarrierRise = 0.1;

}  // namespace reflector
