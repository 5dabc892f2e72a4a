#pragma once
// A start from the biconic family (not in the paper): before the lattice search, the designer
// can search the few parameters of a biconic surface, the anamorphic conic of optical design
// (Zemax's "Biconic" surface), whose vertex sits above the lamp:
//
//   z(x, y) = z0 − (c_x X² + c_y Y²) / (1 + √(1 − (1 + k_x) c_x² X² − (1 + k_y) c_y² Y²)),
//   X = x − x_lamp − x_v, Y = y − y_lamp − y_v, clamped into [0, case height],
//
// (beyond the conic's extent, where the root's argument is negative, the root counts as 0).
// It holds the reflectors luminaires are built from, exactly: paraboloids (k = −1), spheres
// and spheroids (k = 0, k > −1), ellipsoids with axes a, b, c along x, y, z (c_x = c/a²,
// c_y = c/b², 1 + k_x = a²/c², 1 + k_y = b²/c²), hyperboloids (k < −1) and cylinders / troughs
// (c_x = 0 or c_y = 0). On the lattice a 0.1 mm height error already costs 5–15 % of a
// start's Error_2 (README), and a search over all lattice heights from a plane rarely finds the
// narrow basin of such a target; in 5–7 parameters a coarse grid and a few CMA-ES runs do.
// Free-form targets get a smooth start near them and are left to the lattice search.
//
// The search (conicStart):
//   1. a grid under 20° smoothing: z0 ∈ {¼, ½, ¾, 1} × case, the sags c_x·w², c_y·d² (w, d: the
//      border's half-width and half-depth) ∈ {−½, 0, ½, 1, 3/2} × case, k ∈ {−2, 0, 2}, vertex offsets 0
//      (900 surfaces with two axes, 60 under rotational symmetry);
//   2. from the best grid point, `starts` (6) IPOP-CMA-ES runs (alternatives.h) that differ in
//      their seeds, each under the smoothing schedule 20°, 10°, 5°, 2.5°, then plain,
//      evaluationsPerStage (2500) per stage, σ0 10 in the scaled parameters (mm for z0, the sags
//      and the offsets; 0.02 for k);
//   3. the lowest plain Error_used of the runs wins.
// Measured (fast method, coarse paper-C, 4 × 8, the ellipsoid found to 1e-4 of the start's
// error): one run finds it from 40–60 % of the seeds (5 of 8 with k scaled 0.02, 2 of 8 with
// 0.05, none with 0.1); six runs from the best grid point found it for 9 of 10 seeds, six runs
// alternating between the two best grid points for 4 of 6.
// Parameters per symmetry: none (z0, sag_x, sag_y, k_x, k_y, x_v, y_v), bilateral (no y_v),
// biaxial (no offsets), rotational (z0, sag, k: one for both axes).

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "geometry/lattice.h"
#include "geometry/symmetry_map.h"
#include "optimize/objective.h"

namespace reflector {

struct Biconic {
  double vertexHeightMm = 0.0;      // z0
  double sagXMm = 0.0, sagYMm = 0.0;  // c_x·w², c_y·d² (mm): the paraxial sag at the border's half-width w, half-depth d
  double conicX = 0.0, conicY = 0.0;  // k_x, k_y
  double vertexXMm = 0.0, vertexYMm = 0.0;  // the vertex's offset from the lamp's axis
};

// The biconic's heights on the lattice's free points (fixed points 0), clamped into
// [0, caseHeightMm]; axis: the lamp's (x, y).
std::vector<double> biconicHeights(const Lattice& lattice, const Biconic& surface, Vec2 axis, double caseHeightMm);

struct ConicStartOptions {
  std::uint64_t rays = 0;   // per evaluation (traced), 0 for the fast method
  std::uint64_t seed = 1;   // simulation seed (every evaluation: common random numbers) and CMA-ES's
  double caseHeightMm = 60.0;
  Vec2 axis{0.0, 0.0};      // the lamp's (x, y)
  double gridSmoothingDeg = 20.0;
  std::vector<double> schedule{20.0, 10.0, 5.0, 2.5, 0.0};
  std::uint64_t evaluationsPerStage = 2500;
  int starts = 6;
  int parallel = 1;            // starts run at once (each on its own evaluator from makeEvaluator)
  double goodEnough = 0.0;     // no further starts once the best plain Error_used is at most this
  std::uint64_t maxEvaluations = ~0ull;  // in all; each group of parallel runs shares what is left equally
};

struct ConicStartResult {
  Biconic surface;
  std::vector<double> heights;  // symmetrized lattice heights of the winner
  Evaluation evaluation;        // its plain Error_used
  std::uint64_t evaluations = 0;
  std::size_t gridSize = 0;
  std::size_t startsRun = 0;    // CMA-ES starts run (≤ starts: goodEnough or the budget ends them)
  bool stopped = false;         // cut short by stop(): the result is the best so far
};

// Runs the search with evaluator (its lattice set to map's lattice) and, for parallel > 1,
// parallel − 1 more evaluators from makeEvaluator (their counts are added to evaluator's).
// The result does not depend on parallel unless goodEnough or maxEvaluations cut the starts
// (they are checked after each group of parallel starts). Leaves the evaluator's smoothing at 0.
// stop() is polled before every evaluation, from several threads at once when parallel > 1.
ConicStartResult conicStart(Evaluator& evaluator, const ParameterMap& map, const ConicStartOptions& options,
                            const std::function<bool()>& stop = {},
                            const std::function<std::unique_ptr<Evaluator>()>& makeEvaluator = {});

}  // namespace reflector
