#pragma once
// The problem file: the JSON input that `mesh`, `simulate`, `design` and `experiment unseen
// --problem` read (`demo` writes one). Lengths in mm, angles in degrees, flux in lm. Paths are
// relative to the problem file's directory. Unknown keys are errors naming them; missing
// required keys name what is missing; every message reads "FILE: key 'dotted.path': what".
//
// Every key with its type, default and range is listed once, in the README's "The problem
// file" table (with the shapes below it); problem_test.cpp checks the refusals. The structs
// below hold the values parsed, defaults filled (the camelCase of each key).

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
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
  // grid.tessellation "mirrored" (bilateral and biaxial symmetry only): the cells split mirrored
  // about the symmetry's axes (CellSplit, lattice.h); "paper" (false, the default): each along
  // one diagonal, as the paper's Fig. 10.
  bool mirroredCells = false;
};

struct LampSpec {
  Vec3 positionMm{0.0};
  double fluxLm = 1000.0;  // 0: a measured distribution's own flux (flux_lm absent: its candela as measured)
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
  double fastSubtriangleDeg = 0.0;  // FastOptions::maxSubtriangleDeg (0: the paper's fixed split)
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
// The tracer's batches × the cells of its grid: each batch keeps a far field of its own in every
// trace (simulation.batches and target_grid, or simulate's --grid, are refused beyond it).
inline constexpr std::uint64_t kMaxBatchCells = std::uint64_t{1} << 24;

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
  bool twoStageGiven = false;  // two_stage (or trace_corrections > 0) in the problem: not the algorithm's default
  // Traced runs (> 0 implies twoStage): the traced stage is this many rounds of the fast search against the target
  // corrected by the tracer's measure of the fast method's error at the current design
  // (app/design_run.h). 0: the traced stage searches with the tracer.
  int traceCorrections = 0;
};

// The algorithm a run uses (the problem's, or --optimizer's), with the defaults that follow it:
// two_stage true with continuation, false otherwise, unless the problem gave it.
void chooseAlgorithm(OptimizerSpec& spec, OptimizerAlgorithm algorithm);

// Sets max_seconds (0: unlimited). Unless the evaluation budget was given (maxEvaluationsGiven),
// it follows: unlimited under a time budget, so that the clock ends the run, else the default.
void setTimeBudget(OptimizerSpec& spec, double seconds);

// A file the problem refers to: lamp.distribution, start.file, target.file or
// target.shape.file.
struct ProblemInput {
  std::string key;             // its dotted key ("target.file")
  std::string written;         // the path as the problem gives it
  std::filesystem::path path;  // resolved
  std::string digest;          // its bytes as a 16-hex-digit hash, "unreadable" when they cannot be read
};

struct Problem {
  std::filesystem::path source;     // the problem file
  nlohmann::json input;             // the problem file's JSON as read
  std::filesystem::path directory;  // where its relative paths start
  std::string name;
  // The file's content as a 16-hex-digit hash (keys sorted; optimizer.max_seconds,
  // max_evaluations and max_rays left out): a design checkpoint names the problem it belongs to.
  std::string digest;
  // The files it refers to, in the order it names them, and their keys, paths as written and
  // digests as one 16-hex-digit hash (read when the problem is): a checkpoint is resumed only
  // with the same files, which the digest above does not see (a target file replaced by
  // another under its name mixed errors against two targets in one history).
  std::vector<ProblemInput> inputs;
  std::string inputsDigest;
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
  Lattice lattice() const { return Lattice(*border, grid.nx, grid.ny, cellSplit()); }
  Lattice lattice(int nx, int ny) const { return Lattice(*border, nx, ny, cellSplit()); }
  // How the lattices' cells are split: mirrored about the symmetry's axes when grid.tessellation
  // asks (bilateral: the x axis; biaxial: both), else the paper's one diagonal.
  CellSplit cellSplit() const {
    if (!grid.mirroredCells) return CellSplit::Paper;
    return symmetry == SymmetryKind::Biaxial ? CellSplit::MirroredXY : CellSplit::MirroredY;
  }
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

// The InputError for JSON text that does not parse, as problem files report it: "SOURCE:LINE:
// invalid JSON: syntax error ..." (the line of nlohmann's byte offset), for other JSON inputs
// (a design's checkpoint).
InputError jsonParseError(const nlohmann::json::parse_error& error, const std::string& text, const std::string& source);

// A callback for nlohmann::json::parse that refuses what JSON lets through silently: an object
// holding one key twice ("SOURCE: key 'a.b': appears twice in one object"; JSON keeps the
// last), and values nested deeper than maxDepth levels ("SOURCE: is nested deeper than N levels
// of objects and arrays: " + tooDeep). Problem files and a design's checkpoints are read with it.
nlohmann::json::parser_callback_t strictJsonCallback(const std::string& source, int maxDepth, const std::string& tooDeep);

}  // namespace reflector
