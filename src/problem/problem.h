#pragma once
// The problem file: the JSON input that `mesh`, `simulate`, `design`, `snapshot` and the viewer
// read. Lengths in mm, angles in degrees, flux in lm. Paths are relative to the problem file's
// directory. Unknown keys are errors naming them; missing required keys name what is missing;
// every message reads "FILE: key 'dotted.path': what".
//
// Keys (R = required; otherwise the default is shown):
//   name             string                      file name without extension
//   border        R  object, by "type":
//     rectangle        width_mm R (> 0, along x), depth_mm R (> 0, along y); centred on (0, 0)
//     circle           radius_mm R (> 0), segments 64 (3..4096 polygon vertices)
//     ellipse          rx_mm R, ry_mm R (> 0), segments 64
//     polygon          points_mm R: [[x, y], ...], >= 3 distinct points, simple, non-zero area
//                      (either orientation)
//   case_height_mm R number > 0: heights stay in [0, case_height_mm] (paper constraint 3)
//   max_slope_deg    number in [1, 89], absent: no limit. A manufacturing constraint: the
//                    surface simulated and written has no face steeper than this from the
//                    horizontal (geometry/slope_limit.h lowers heights until it holds)
//   grid             object: nx 2, ny 4 (>= 1: the start lattice), max_nx 16·nx, max_ny 16·ny
//                    (nx <= max_nx <= 1024: the resolution doubling stops there)
//   symmetry         "none" | "bilateral" (mirror y -> -y) | "biaxial" (x and y) |
//                    "rotational" (height depends on the distance from the lamp's vertical axis)
//   lamp          R  object: position_mm R [x, y, z] inside the case box (border bounding box
//                    × [0, case_height_mm], the sphere of radius_mm included), flux_lm 1000 (> 0),
//                    distribution "isotropic" | a .cgamma / .ies / .ldt path, radius_mm 0 (>= 0;
//                    > 0: a spherical extended source)
//   material         object, by "type" (default {"type": "mirror", "reflectance": 0.95}):
//     mirror           reflectance 0.95 in [0, 1]
//     phong            diffuse 0, specular 0.95 (each in [0, 1], diffuse + specular <= 1; the
//                      rest is absorbed), exponent 500 (> 0)
//   start            a shape (below); default {"shape": "plane", "height_mm": case_height_mm / 2}
//   target        R  either {"file": "t.cgamma" | "t.ies" | "t.ldt"} (a measured or desired
//                    distribution) or {"shape": SHAPE, "rays": 1000000, "seed": 1} (a reflector
//                    to simulate: the target is its far field)
//   target_grid      object: c_count 34 (1..3600), gamma_count 25 (2..1801), gamma_max_deg 90
//                    (0 < max <= 180): the paper's 34 C × 25 γ over the lower hemisphere
//   simulation       object: method "trace" | "fast", rays 200000 (>= 1), max_bounces 50
//                    (1..10000), fast_bounces 0 (0..1000: FastOptions::bounces; 0 is the
//                    paper's fast method, no visibility), seed 1 (>= 0), batches 10 (1..rays:
//                    independent batches for error bars)
//   optimizer        object (the inverse design, optimize/design.h; also kept as raw JSON):
//     algorithm              "paper" | "praxis" | "sbplx" | "bobyqa" | "annealing" | "cmaes" | "lbfgs" |
//                            "lm" | "continuation" (default "paper": Status-ordered brute force,
//                            paper 8.3; "lm": Levenberg–Marquardt on the far field's residuals,
//                            optimize/least_squares.h; "continuation": a smoothing schedule on
//                            every vertex of a level, optimize/design.h)
//     epsilon_mm             5 (> 0): the Status displacement ε of equation (2)
//     step_mm                2 (> 0): the brute-force step (also the alternatives' initial step)
//     max_steps              2 (1..10): k_max of the worst vertex (others get fewer, >= 1)
//     family_budget          243 (>= 1): candidates evaluated per pass at most (more: a seeded
//                            subsample plus the base and every axis move)
//     vertices_added         2 (>= 1): N, the worst exposed vertices whose neighbours are added
//     neighbours             2 (>= 1): m, neighbours added for each, largest coverage first
//     tolerance_relative     0.02 (>= 0): stop when Error_used <= this × the initial error
//     tolerance_absolute     0 (>= 0): stop when Error_used <= this (cd·sr^½)
//     max_evaluations        100000 (>= 1), max_rays 0 (0: unlimited), max_seconds 0 (0:
//                            unlimited): budgets
//     common_random_numbers  true: all candidates of a pass share one seed
//     seed                   simulation.seed: every random choice of the optimizer
//     rays                   object: start simulation.rays (rays of a first evaluation),
//                            growth 4 (2..64: × per filtering round), max 16 × start
//     max_passes_per_level   50 (>= 1): passes at one wrapper before vertices are added anyway
//     two_stage              false: a traced run designs with the fast method first (a quarter of
//                            max_seconds), then traces from that design (app/design_run.h)
//     trace_corrections      0 (0..1000): traced runs, > 0 implies two_stage: the traced stage
//                            is this many rounds of the fast search against the target minus
//                            the tracer's measure of the fast method's error at the current
//                            design (app/design_run.h)
//     smoothing_deg          0 (0..90): σ of the angular smoothing of the optimized Error_2 at
//                            the start lattice (photometry/smoothing.h); halved at every
//                            resolution doubling and, at the finest lattice, each time the
//                            wrapper has no vertex left to add; off below 1°; 0 (default): the
//                            paper's plain Error_2 throughout (continuation: 0 means 20°, and
//                            the schedule is its own, see optimize/design.h)
// Shapes, by "shape" (see geometry/shapes.h for the formulas):
//   plane       height_mm R
//   paraboloid  focus_mm R [x, y, z], focal_length_mm R (> 0)
//   sphere      centre_mm R [x, y, z], radius_mm R (> 0)
//   ellipsoid   centre_mm R [x, y, z], semi_axes_mm R [a, b, c] (each > 0)
//   trough      axis R "x" | "y", radius_mm R (> 0), axis_height_mm R, offset_mm 0
//   heights     file R: a heights CSV (geometry/heights_csv.h)
//   mesh        file R: an .obj, .ply or .stl reflector

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "geometry/border.h"
#include "geometry/lattice.h"
#include "geometry/shapes.h"
#include "geometry/symmetry_map.h"

namespace reflector {

struct BorderSpec {
  BorderKind kind = BorderKind::Rectangle;
  double widthMm = 0.0, depthMm = 0.0;  // rectangle
  double radiusMm = 0.0;                // circle
  double rxMm = 0.0, ryMm = 0.0;        // ellipse
  int segments = 64;                    // circle, ellipse
  std::vector<Vec2> pointsMm;           // polygon
};

struct GridSpec {
  int nx = 2, ny = 4;
  int maxNx = 32, maxNy = 64;
};

struct LampSpec {
  Vec3 positionMm{0.0};
  double fluxLm = 1000.0;
  bool isotropic = true;
  std::filesystem::path distributionFile;  // when not isotropic: resolved, existing
  double radiusMm = 0.0;
};

enum class MaterialKind { Mirror, Phong };
struct MaterialSpec {
  MaterialKind kind = MaterialKind::Mirror;
  double reflectance = 0.95;  // mirror
  double diffuse = 0.0;       // phong
  double specular = 0.95;     // phong
  double exponent = 500.0;    // phong
};

struct TargetSpec {
  bool fromFile = false;
  std::filesystem::path file;  // fromFile: resolved, existing
  ShapeSpec shape;             // !fromFile
  std::uint64_t rays = 1000000;
  std::uint64_t seed = 1;
};

struct TargetGridSpec {
  int cCount = 34;
  int gammaCount = 25;
  double gammaMaxDeg = 90.0;
};

enum class SimulationMethod { Trace, Fast };
struct SimulationSpec {
  SimulationMethod method = SimulationMethod::Trace;
  std::uint64_t rays = 200000;
  int maxBounces = 50;
  int fastBounces = 0;  // FastOptions::bounces
  bool fastPoleDisc = false;  // FastOptions::poleDisc
  bool fastRotationalAverage = false;  // FastOptions::rotationalSymmetry in the optimizer's evaluations
  std::uint64_t seed = 1;
  int batches = 10;
};

enum class OptimizerAlgorithm { Paper, Praxis, Sbplx, Bobyqa, Annealing, Cmaes, Lbfgs, Lm, Continuation };
const char* optimizerAlgorithmName(OptimizerAlgorithm algorithm);
// Returns false when name is not one of the algorithm names above.
bool parseOptimizerAlgorithm(const std::string& name, OptimizerAlgorithm& algorithm);

inline constexpr std::uint64_t kDefaultEvaluations = 100000;  // optimizer.max_evaluations without a time budget
inline constexpr std::uint64_t kUnlimitedEvaluations = ~0ull >> 1;

struct OptimizerSpec {
  OptimizerAlgorithm algorithm = OptimizerAlgorithm::Paper;
  double epsilonMm = 5.0;
  double stepMm = 2.0;
  int maxSteps = 2;
  std::uint64_t familyBudget = 243;
  int verticesAdded = 2;
  int neighbours = 2;
  double toleranceRelative = 0.02;
  double toleranceAbsolute = 0.0;
  // 100 000, or unlimited when a time budget is given without an evaluation budget
  // (max_seconds here, or the design command's --max-seconds): the clock then ends the run.
  std::uint64_t maxEvaluations = kDefaultEvaluations;
  bool maxEvaluationsGiven = false;  // optimizer.max_evaluations is in the problem
  std::uint64_t maxRays = 0;    // 0: unlimited
  double maxSeconds = 0.0;      // 0: unlimited
  bool commonRandomNumbers = true;
  std::uint64_t seed = 1;
  std::uint64_t raysStart = 200000;
  int raysGrowth = 4;
  std::uint64_t raysMax = 3200000;
  int maxPassesPerLevel = 50;
  double smoothingDeg = 0.0;
  // Continuation, fast method: when a schedule at the finest lattice gains nothing, start the
  // next one at 20° from the best design with the lattice points around a random exposed
  // vertex (its 3 × 3 neighbourhood) moved by this much × a normal deviate each (mm), instead
  // of stopping (basin hopping; optimize/design.h). 0: stop there.
  double hopMm = 6.0;
  // Continuation, fast method, levels with at most 32 parameters: before a hop, scan the best
  // design's heights one at a time over the case and neighbouring pairs offset within ±scan_mm
  // (a 1 mm grid; optimize/design.h). 0: no scans.
  double scanMm = 12.0;
  // Continuation after a conic start, fast method, levels with at most 32 parameters: when the
  // second chain's best has not gained for this many of its hops, that chain restarts from the
  // start shape with every parameter moved by 8 mm × a normal deviate (optimize/design.h).
  // 0: no restarts.
  int restartHops = 5;
  // Continuation, fast method: each pass's search — Levenberg–Marquardt on the far field's
  // residuals (optimize/least_squares.h; "lm", the default) or IPOP-CMA-ES ("cmaes").
  bool fastLeastSquares = true;
  std::optional<bool> mappedStart;  // under rotational symmetry, the ray-mapping profiles after the conic start (optimize/mapped_start.h); unset: true
  std::optional<bool> conicStart;  // start with the biconic search (optimize/conic_start.h); unset: with continuation
  bool twoStage = false;  // traced runs: the fast method first, the tracer from its design (app/design_run.h)
  // Traced runs (> 0 implies twoStage): the traced stage is this many rounds of the fast search against the target
  // corrected by the tracer's measure of the fast method's error at the current design
  // (app/design_run.h). 0: the traced stage searches with the tracer.
  int traceCorrections = 0;
};

// Sets max_seconds (0: unlimited). Unless the evaluation budget was given (maxEvaluationsGiven),
// it follows: unlimited under a time budget, so that the clock ends the run, else the default.
void setTimeBudget(OptimizerSpec& spec, double seconds);

struct Problem {
  std::filesystem::path source;     // the problem file
  std::filesystem::path directory;  // where its relative paths start
  std::string name;
  BorderSpec borderSpec;
  std::optional<Border> border;     // always set after parsing
  double caseHeightMm = 0.0;
  double maxSlopeDeg = 0.0;  // 0: no limit
  GridSpec grid;
  SymmetryKind symmetry = SymmetryKind::None;
  LampSpec lamp;
  MaterialSpec material;
  ShapeSpec start;
  TargetSpec target;
  TargetGridSpec targetGrid;
  SimulationSpec simulation;
  nlohmann::json optimizer = nlohmann::json::object();  // the block as written
  OptimizerSpec optimizerSpec;                          // the block parsed, defaults filled
  std::vector<std::string> warnings;  // accepted but doubtful (e.g. lamp outside the border)

  // The lattice at the grid's start resolution, or another one.
  Lattice lattice() const { return Lattice(*border, grid.nx, grid.ny); }
  Lattice lattice(int nx, int ny) const { return Lattice(*border, nx, ny); }
};

// Whether the problem's surfaces are round about the lamp's vertical: rotational symmetry and a
// circular border (a circle, or an ellipse with equal radii) whose points all lie at one
// distance from that vertical (to 1e-6 of it). The lamp's distribution is not looked at.
bool roundAboutLamp(const Problem& problem);

// Reads and validates a problem file. Throws InputError ("FILE: key 'a.b': what", or
// "FILE:LINE: invalid JSON ...") for anything wrong.
Problem loadProblem(const std::filesystem::path& path);
// The same from text; source names the file in messages, relative paths start at directory.
Problem parseProblem(const std::string& text, const std::filesystem::path& source, const std::filesystem::path& directory);

}  // namespace reflector
