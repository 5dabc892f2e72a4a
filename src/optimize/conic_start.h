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
//   2. heats: `starts` (16) IPOP-CMA-ES runs (alternatives.h) of the schedule's first stage
//      (20°) from the `gridSeeds` (4) best grid points in turn, differing in their seeds,
//      evaluationsPerStage (2500) each, σ0 10 in the scaled parameters (mm for z0, the sags and
//      the offsets; 0.02 for k);
//   3. finals: the `finalists` (2) heats with the lowest smoothed error run the rest of the
//      schedule, 10°, 5°, 2.5°, plain, the same way;
//   4. closed biconics (closedBiconic: the surface meets z = 0 exactly at the border's
//      half-extents, as a reflector closing on its border does): a grid of their own under the
//      grid smoothing (z0 ∈ {0.2, 0.3, …, 1} × case, 100 t ∈ {0, 25, 50, 100} per axis: 144
//      surfaces, 36 under rotational symmetry), then `closedRuns` (2) runs of the whole schedule
//      in their 2–3 parameters from its best points, closedEvaluationsPerStage (400) each stage
//      (skipped when the finals already reach goodEnough);
//   the lowest plain Error_used of the finals and the closed runs wins.
// Why step 4 (measured, fast method, paper-C on 32 × 64, the ellipsoid with semi-axes 100, 50,
// 58 that closes on the 200 × 100 border): in the general parameters its basin is a needle — on
// the line from a typical end of the finals (z0 54.8, sags 63, k_x 1.87) to the ellipsoid the
// plain error stays at 0.12–0.16 of the start's until the last 4 % of the way, and at 0.005–0.01
// under 20° smoothing, because the near-vertical wall at the border moves by millimetres with
// the parameters — so 2 of 6 seeds of steps 1–3 found it. Among closed biconics the same error
// is V-shaped in z0 and t even plain (0.12 at z0 ± 1 mm, 0.27 at t = ±0.05), and the closed runs
// found it from 4 of 4 seeds (2e-5 of the start), for about 3 s more.
// Measured (fast method, coarse paper-C, 4 × 8): a run of the whole schedule from the best grid
// point finds the ellipsoid (1e-4 of the start's error) from 2 of 8 seeds (k scaled by 0.02;
// fewer with 0.05 or 0.1, or with a finer schedule, a 40° first stage, or fewer evaluations per
// stage), and a run's fate shows after its first stage: 0.006 at 20° for a successful run,
// 5.4–5.9 for failed ones. So heats race the first stage and only the winners go on. From the
// best grid point alone all 16 heats failed for one of 8 optimizer seeds; from the best four
// in turn every seed had winners (8 of 8 designs at 1e-5).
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

// The closed biconic: vertex height z0 > 0 over the lamp and z = 0 exactly at the border's
// half-extents (w, d) along x and y, with the sags z0 (1 + |t_x|), z0 (1 + |t_y|) and the conic
// constants that close it there: 1 + k_x = (1 − t_x²) w² / sag_x², likewise for y. t = 0 is the
// ellipsoid with semi-axes w, d, z0 (vertical at the border), |t| = 1 the paraboloid through
// the border, |t| > 1 a hyperboloid.
Biconic closedBiconic(double vertexHeightMm, double closingX, double closingY, Vec2 halfExtentsMm);

// Where a conic start is, reported after the grid and after each group of parallel runs.
struct ConicProgress {
  const char* phase = "";   // "grid", "heats", "finals" or "closed"
  std::size_t done = 0, total = 0;  // grid points or runs
  double best = 0;          // the lowest Error_used so far in this phase (smoothed for the grid and the heats)
  double smoothingDeg = 0;  // … at this σ (0: plain)
  int nx = 0, ny = 0;       // the lattice of the phase's last stage
};

// What a conic start has done, phase by phase, so that one cut by a stop or the clock goes on
// from there when resumed (and a crash loses at most the phase it was in): the grid's best
// points, every heat, final and closed run of the groups done whole, with the evaluations and
// rays each took. Every phase depends only on what came before it (a run's result on its index
// and its share of the budget), so a start resumed from a state ends as the uninterrupted one:
// the same heights, Error_used and evaluation count.
struct ConicStartRun {
  std::vector<double> parameters;  // scaled (closed: z0 and 100 t per axis)
  bool closed = false;
  double value = 0.0;              // Error_used at its last stage (plain when it ends plain)
  bool plain = false;              // value is the plain Error_used
  std::uint64_t evaluations = 0, rays = 0;
};
struct ConicStartGridPoint {
  double value = 0.0;              // smoothed Error_used
  std::vector<double> parameters;
};
struct ConicStartState {
  bool gridDone = false;
  std::size_t gridSize = 0;
  std::vector<ConicStartGridPoint> gridBest;  // ascending, at most gridSeeds (the heats start from them)
  std::uint64_t gridEvaluations = 0, gridRays = 0;
  std::vector<ConicStartRun> heats;    // in index order, whole groups
  std::vector<ConicStartRun> finals;   // in order, whole groups
  bool closedGridDone = false;
  std::vector<ConicStartGridPoint> closedGridBest;  // ascending, at most closedRuns
  std::uint64_t closedGridEvaluations = 0, closedGridRays = 0;
  std::vector<ConicStartRun> closedRuns;  // in order, whole groups
  bool empty() const { return !gridDone; }
};
// The number of searched parameters per symmetry: open biconics 3 (rotational), 5 (biaxial),
// 6 (bilateral), 7 (none); closed ones 2 (rotational) or 3.
std::size_t biconicParameterCount(SymmetryKind kind, bool closed);

struct ConicStartOptions {
  std::uint64_t rays = 0;   // per evaluation (traced), 0 for the fast method
  std::uint64_t seed = 1;   // simulation seed (every evaluation: common random numbers) and CMA-ES's
  double caseHeightMm = 60.0;
  Vec2 axis{0.0, 0.0};      // the lamp's (x, y)
  double gridSmoothingDeg = 20.0;
  std::vector<double> schedule{20.0, 10.0, 5.0, 2.5, 0.0};
  std::uint64_t evaluationsPerStage = 2500;
  // Optional, one per stage of the schedule: the lattice each stage runs on (all lattices of one
  // border, so the parameters mean the same surface on each) and its evaluations. The grid runs
  // on the evaluator's lattice; the result's heights are on the last stage's lattice. Empty: the
  // evaluator's lattice and evaluationsPerStage throughout. A coarse lattice finds the basin
  // cheaply, a fine one fits the surface its far field came from (the facets of a coarse lattice
  // bend the fit: multiresolution, conic_start.h).
  std::vector<Lattice> stageLattices;
  std::vector<std::uint64_t> stageEvaluations;
  std::vector<double> stageSigma0;  // CMA-ES's σ0 per stage (scaled parameters); empty: 10 throughout
  // The fast method's triangle split while the error is smoothed by σ (the grid and every stage
  // with σ > 0): adaptive (FastOptions::footprintCells), each triangle split just enough for its
  // sub-footprints to be at most smoothedFootprint × σ across, at most the evaluators' own
  // split; 0 keeps the evaluators' split. What a finer split resolves is smoothed away, and on
  // fine lattices most triangles then need no split at all (32 × 64 under 5°: one sub-triangle
  // instead of 9 for most, 1.9 → 1.0 ms an evaluation). Plain evaluations use the evaluators' own.
  double smoothedFootprint = 0.5;
  std::function<void(const ConicProgress&)> progress;  // optional; called on the calling thread
  int starts = 16;             // heats: runs of the schedule's first stage
  int gridSeeds = 4;           // the best grid points the heats start from, in turn
  int finalists = 2;           // the best heats, which run the rest of the schedule
  // Closed biconics (step 4 of the search): runs of the whole schedule in their family, each
  // stage with closedEvaluationsPerStage evaluations; 0 runs turn the step off.
  int closedRuns = 2;
  std::uint64_t closedEvaluationsPerStage = 400;
  // The closed runs are skipped when the finals' best plain Error_used is already at or below
  // this (the designer passes its tolerance).
  double goodEnough = 0.0;
  int parallel = 1;            // runs at once (each on its own evaluator from makeEvaluator)
  std::uint64_t maxEvaluations = ~0ull;  // in all; each group of parallel runs shares what is left equally
  // Optional: what a cut conic start with these options did (ConicStartResult::state); the
  // search skips it, its evaluations and rays counted as if run (the evaluator's counters too).
  const ConicStartState* resume = nullptr;
  // Optional: called on the calling thread after the grid and after each group of runs done
  // whole, with what is done (the designer checkpoints it).
  std::function<void(const ConicStartState&)> phaseDone;
};

struct ConicStartResult {
  Biconic surface;
  std::vector<double> heights;  // symmetrized lattice heights of the winner (on the last stage's lattice)
  Evaluation evaluation;        // its plain Error_used
  std::uint64_t evaluations = 0;
  std::size_t gridSize = 0;
  std::size_t startsRun = 0;    // heats run (≤ starts: the budget or a stop request ends them)
  bool stopped = false;         // cut short by stop(): the result is the best so far
  bool closed = false;          // the winner is a closed biconic (step 4)
  ConicStartState state;        // what was done whole (resume a cut start from it)
};

// Runs the search with evaluator (its lattice set to map's lattice) and, for parallel > 1,
// parallel − 1 more evaluators from makeEvaluator (their counts are added to evaluator's).
// With stageLattices the evaluator is left on the last stage's lattice.
// Throws std::invalid_argument when stageLattices or stageEvaluations is neither empty nor one
// per stage.
// The result does not depend on parallel unless maxEvaluations cuts the runs (checked before
// each group of parallel runs). Leaves the evaluator's smoothing at 0.
// stop() is polled before every evaluation, from several threads at once when parallel > 1.
ConicStartResult conicStart(Evaluator& evaluator, const ParameterMap& map, const ConicStartOptions& options,
                            const std::function<bool()>& stop = {},
                            const std::function<std::unique_ptr<Evaluator>()>& makeEvaluator = {});

}  // namespace reflector
