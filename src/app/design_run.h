#pragma once
// One inverse design run and its final measurement, shared by `reflector design` and
// `reflector experiment`: the Designer run on its worker until it finishes or a stop flag is
// raised, then the start and the best design measured alike (raysMax rays, one seed), so the
// initial and final Error_used of a report are comparable. SIGINT/SIGTERM raise the flag while
// a StopSignalGuard lives.

#include <atomic>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "geometry/lattice.h"
#include "optimize/design.h"
#include "optimize/objective.h"
#include "problem/problem.h"
#include "trace/fast_method.h"

namespace reflector {

// Routes SIGINT and SIGTERM to stopSignalReceived() while it lives, then restores the handlers.
// A second signal under the guard, half a second or more after the first, ends the process at
// once (exit 128 + that second signal's number, nothing more written: the outputs are written
// atomically, so none is left half-written); sooner, it is the first one delivered twice.
class StopSignalGuard {
 public:
  StopSignalGuard();
  ~StopSignalGuard();
  StopSignalGuard(const StopSignalGuard&) = delete;
  StopSignalGuard& operator=(const StopSignalGuard&) = delete;

 private:
  void (*previousInt_)(int);
  void (*previousTerm_)(int);
};
// While one lives, a second signal does not end the process (the outputs are being renamed into
// place: ended there, some would be new and some old); the first request stands.
class ForcedExitHold {
 public:
  ForcedExitHold();
  ~ForcedExitHold();
  ForcedExitHold(const ForcedExitHold&) = delete;
  ForcedExitHold& operator=(const ForcedExitHold&) = delete;
};
// True once SIGINT or SIGTERM arrived under the current guard.
bool stopSignalReceived();
// The signal that stopped the last guarded run (SIGINT, SIGTERM: the first one), 0 for none: the command exits
// 128 + it once its outputs are written (130 after Ctrl-C), as shells report an interrupted
// program, so a script can tell a stopped run from a finished one.
int stopSignalNumber();

// Runs the designer on its worker to the end; a stop signal (stopSignalReceived) turns into a
// stop request. Rethrows what ended the run, if anything did.
void runDesignerToEnd(Designer& designer);

struct DesignMeasurement {
  Lattice lattice;              // of the best design
  std::vector<double> heights;  // of the best design, clamped into the case (mm), within max_slope_deg
  Evaluation initial;           // the start shape at the start lattice
  Evaluation final;             // the best design
  bool keptStart = false;       // settings' start design (a two-stage run's fast design) was better
  bool tracedMoved = true;      // the design searched differs from that start (false: kept as they measure alike)
  // Where the design comes from (Designer::designSource, or "the fast stage's design", or "the
  // start" when a two-stage run's start shape measured better than both stages' designs).
  std::string source;
  // The simulation seed of both measurements (optimizer.seed + 1000003, modulo 2^63): with the tracer,
  // `simulate --reflector DIR/heights.csv --method trace --rays RAYS --seed SEED` repeats them.
  std::uint64_t seed = 0;
};
// The problem's start shape as a design measures its initial error: sampled at the start
// lattice, symmetrized within the case and, under max_slope_deg, slope-limited. The shape's
// clamping warnings are appended to warnings when given.
ReflectorSurface measuredStartSurface(const Problem& problem, std::vector<std::string>* warnings = nullptr);

// Where a path leads: where a write to it lands (a symbolic link's file, a dangling one's too),
// made canonical as far as it exists.
std::filesystem::path resolvedPath(const std::filesystem::path& path);
// What of the problem's inputs a path leads to ("the problem file", "the problem's
// target.file", ...; through symbolic links too), or nothing: an output there would overwrite it.
std::optional<std::string> problemInputAt(const Problem& problem, const std::filesystem::path& path);
// Throws InputError naming command and option when output leads to one of the problem's inputs
// ("'t.cgamma' is the problem's target.file: it would be overwritten; write elsewhere").
void refuseProblemInputAsOutput(const Problem& problem, const std::filesystem::path& output, const std::string& command,
                                const std::string& option);

// The keys of the problem's optimizer block (as written) that the run's algorithm and method
// will not act on, as one note ("keys 'optimizer.hop_mm', … act with …: ignored by this …
// run"), or nothing: hop_mm, scan_mm, restart_hops and fast_search act in continuation's fast
// search only (a fast run, or a traced run's fast stage); max_steps, family_budget and
// common_random_numbers in the paper's brute force only. (They were ignored unsaid.)
std::optional<std::string> optimizerKeysNotActing(const nlohmann::json& block, const OptimizerSpec& spec, SimulationMethod method);

// The final accuracy: the start and the designer's best design measured with the problem's
// lamp and material against target at settings.optimizer.raysMax rays and one seed. With a
// start design in settings (startLattice: a two-stage run's traced stage), the better of it and
// the designer's best, measured at raysMax with another seed, is the design.
DesignMeasurement measureDesign(const Problem& problem, const CGammaMatrix& target, const Designer& designer,
                                const DesignSettings& settings);

// Two-stage runs (optimizer.two_stage with the tracer; the paper's section-11 idea): the fast
// method designs first, against the fast far field of the same target, with a quarter of
// max_seconds (unlimited when max_seconds is 0: it runs until it ends by itself) and the run's
// checkpoint (StageCheckpointing); the traced stage then starts from that design (settings.startLattice/Heights),
// its first level on the plain Error_2, with what is left of max_seconds. The initial error is
// still the problem's start shape's. A stop signal during the fast stage skips the traced one.
//
// With optimizer.trace_corrections K > 0 (which implies two_stage) the traced stage is K rounds
// of model correction (output space mapping); the fast stage has 1 − K/8 of max_seconds, at
// least a quarter: the tracer measures the current design x at rays.max rays (a seed per
// round, hashed from the run's seed), and the fast method searches again from x (a search seed
// per round likewise), for an equal share of what is left less
// one trace (unlimited: until it ends by itself; under max_rays the rounds stop where their next
// trace would pass it), against the corrected target
// T − (F_trace(x) − F_fast(x)): at x the fast error against it is the traced error (with
// simulation.fast_rotational_average its C average), so the fast search's gains are gains in
// what the tracer sees as far as the fast method's own error changes slowly with the shape. The
// round's design is traced in turn (the next round's measure) and kept when it traces better;
// the best traced design is the traced stage's start, which then only measures it.
//
// A correction round's seeds: its trace's (round 0: the start's) and its fast search's, hashed
// from the run's seed (optimizer.seed) and the round, so that runs with neighbouring seeds share
// none.
enum class CorrectionSeed { Trace, Search };
std::uint64_t correctionSeed(std::uint64_t runSeed, int round, CorrectionSeed kind);

// The corrected target of a round: target − (traced − modelled), cell by cell (values may be
// negative). Throws std::invalid_argument unless all three share one grid.
CGammaMatrix correctedTarget(const CGammaMatrix& target, const CGammaMatrix& traced, const CGammaMatrix& modelled);
struct CorrectionRound {
  double tracedBefore = 0, barBefore = 0;  // the round's start, traced (cd·sr^½)
  double fastAfter = 0;                    // its design against the corrected target (fast)
  double tracedAfter = 0, barAfter = 0;    // its design, traced
  bool kept = false;                       // traced better than the best before it
  std::uint64_t evaluations = 0;           // the round's fast evaluations
  double seconds = 0;                      // its traces and search
  // Kept by a gain smaller than the two traces' bars together (in quadrature): as good as the
  // best before it within the noise, not shown better (a round was kept at 31.94 against
  // 32.05 ± 0.75 without a word).
  bool keptWithinBars() const { return kept && tracedBefore - tracedAfter < std::hypot(barBefore, barAfter); }
};
struct FastStage {
  // Its design and figures (wallSeconds: its target simulation and run, and the correction
  // rounds; finalFastError: its design against the fast target, cd·sr^½); what a resumed run
  // reads back from the checkpoint.
  FastStageRecord record;
  std::vector<CorrectionRound> corrections;
  std::uint64_t correctionRays = 0;  // traced by the rounds
  std::string correctionsFinish;     // how the rounds ended ("2 correction rounds done", …); empty without
  // The traced target on the problem's target grid, as the rounds traced it (empty without
  // rounds): the traced stage measures against the same, instead of tracing it again.
  CGammaMatrix tracedTarget;

  // The fast evaluations of the stage and its rounds.
  std::uint64_t evaluations() const {
    std::uint64_t total = record.evaluations;
    for (const CorrectionRound& round : corrections) total += round.evaluations;
    return total;
  }
};
// The run's checkpoint before its traced stage (DIR/checkpoint.json of a two-stage traced run),
// told apart by its key "stage" (with format, problem, problem_digest, inputs_digest and
// input_digests, method "trace" and wall_seconds, the stage's wall time so far):
// - "fast" while the fast stage runs: its designer's own checkpoint (key fast_designer), written
//   after each of its passes;
// - "corrections" once the correction rounds traced their start, and after each round no stop
//   signal cut: the fast stage (key fast_stage, its design) and the rounds' state (key
//   corrections: done, rounds, rays, trace_seconds, and best: the best traced design's lattice,
//   heights, error_used, bar and far_field).
// Without correction rounds the traced stage's checkpoint (the designer's, with fast_stage)
// replaces it after its first step; with them the traced stage only measures and writes none.
// A resumed run continues the fast designer or the rounds from there (a round a stop cut is
// redone; a round its share of the clock ended is not); under an evaluation budget it ends
// where the uninterrupted run ends.
struct StageCheckpointing {
  std::filesystem::path path;              // empty: none written
  const nlohmann::json* resume = nullptr;  // a stage checkpoint (isStageCheckpoint) read from path
};
bool isStageCheckpoint(const nlohmann::json& checkpoint);

// A fast far field's split checked against a finer one (checkFastSplit), as simulate --method fast
// and a fast design say it. With the fast method a reflector whose triangles the split leaves in
// pieces wider than the grid's γ spacing seen from the lamp is sampled coarsely: each piece's
// light is one square footprint about its centre's reflection (a 200 mm plane mirror of 4 × 4
// cells 30 mm over the lamp: no reflected light in the 5° grid's nadir cap, 47 % short there and
// 40 % over at γ 40°, where the tracer and the image lamp agree; helper-79).
// The figures as the key fast_split_check holds them (checked, the pieces, relative_change,
// worst_cell or null, seconds; skipped when it was not checked).
nlohmann::ordered_json fastSplitCheckJson(const FastSplitCheck& check);
// The warning when it is significant (FastSplitCheck::significant), else empty.
std::string fastSplitWarning(const FastSplitCheck& check);
// The note when it was skipped (FastSplitCheck::skipped), else empty.
std::string fastSplitNote(const FastSplitCheck& check);
// How far it moves, short: "27 %" or "5 % (21 % at C 0, gamma 0)" when a cell moves more.
std::string fastSplitMoved(const FastSplitCheck& check);
// Throws InputError naming source and the key unless checkpoint is a stage checkpoint of problem
// that settings continue (two stages with the tracer; correction rounds for a "corrections" one).
void checkStageCheckpoint(const nlohmann::json& checkpoint, const Problem& problem, const DesignSettings& settings,
                          const std::string& source);

// Runs the fast stage (and correction rounds) when settings ask for two stages and trace, and
// points settings at its design (start, and max_seconds reduced by the stage's wall time).
// Otherwise returns nothing. activity: the fast designer's activity lines
// (Designer::setActivityListener), if any; onPass: called after each of its steps with its
// snapshot and its own budgets (the fast stage's share), as Designer::setPassListener; onRound:
// after each correction round, with its figures as report.json's corrections.rounds entries
// hold them plus its "round" (1-based) and "rounds".
// checkpointing.resume: InputError naming the file and key when it is malformed, of another
// problem, or of a stage these settings do not run.
std::optional<FastStage> runFastStage(const Problem& problem, DesignSettings& settings,
                                      const std::function<void(const std::string&)>& activity = {},
                                      const StageCheckpointing& checkpointing = {},
                                      const std::function<void(const DesignSnapshot&, const OptimizerSpec&)>& onPass = {},
                                      const std::function<void(const nlohmann::json&)>& onRound = {});
// A resumed two-stage run: points settings at the fast stage its checkpoint recorded, as
// runFastStage did for the run it continues (start, and max_seconds reduced by the stage's time).
FastStage resumeFastStage(const Problem& problem, DesignSettings& settings, const FastStageRecord& record);

struct DesignRun {
  DesignSnapshot snapshot;  // at the end of the run
  DesignMeasurement measurement;
  std::optional<FastStage> fastStage;  // two-stage runs
};
// A whole run for a problem without checkpoint or resume: the target simulated with the
// settings' method (targetDistribution), the designer run to the end (onPass called on the
// running thread after every pass), the result measured.
DesignRun runMeasuredDesign(const Problem& problem, const DesignSettings& settings,
                            const std::function<void(const DesignSnapshot&)>& onPass = {});

}  // namespace reflector
