#pragma once
// The outer loop of the inverse design (paper 8.3, Fig. 16):
//
//   start at the problem's grid (nx × ny), the wrapper exposing every vertex;
//   repeat: a pass = Status of the exposed vertices (status.h), then one optimizer pass on the
//     wrapper parameters (the paper's brute force, brute_force.h, or an alternative,
//     alternatives.h); the pass is kept when it lowers Error_used (traced, the pass's result
//     and the base compared at one ray count: the one measured with fewer rays measured again
//     at the other's, when the budgets and the clock afford it); when the brute force's new
//     base lies on the family's edge (|k_j| = k_max_j on some axis) the step doubles, up to
//     4 × step_mm (a pattern-search expansion, not in the paper: large moves take fewer passes);
//   a pass that brings no improvement beyond the noise (old − new ≤ old bar + new bar, and at
//     least 0.1 % of old) first halves the brute-force step, down to step/4 (from a doubled
//     step that is up to four halvings in a row: a finer family around the same base); when
//     that no longer helps, or after
//     max_passes_per_level passes, vertices are added: the N exposed vertices with the worst
//     Status each bring their m non-exposed neighbours with the largest coverageArea; when no
//     vertex is left to add, the lattice doubles (resolution.h) up to max_nx × max_ny, the new
//     wrapper exposing the new vertices nearest to the old exposed ones (on this cell-centred
//     lattice four new points are equally near each old one: the +x, +y one of them); after
//     either change the
//     vertices the interpolation would put outside the case are exposed too (keepInsideCase);
//   graduated smoothing (not in the paper): the passes minimize Error_2 between angularly
//     smoothed distributions (photometry/smoothing.h), σ = smoothing_deg at the start lattice,
//     halved at every doubling; at the finest lattice with nothing left to add σ halves again
//     (the passes go on) until it drops below 1° and the plain Error_2 is minimized. Coarse
//     lattices cannot form a tight beam, and Error_2 between two beams that do not overlap is
//     flat in the shape: smoothed, it slopes towards the target. Error_used as reported,
//     checked against the tolerance and used to pick the best design is always the plain one;
//   continuation (algorithm "continuation", not in the paper): every vertex of a level is
//     exposed and each pass is one search at one stage of a smoothing schedule — with the fast
//     method Levenberg–Marquardt on the far field's residuals (least_squares.h; optimizer.fast_search
//     "lm", the default), else one IPOP-CMA-ES search (alternatives.h; 300 n + 1000 evaluations
//     either way; under max_seconds a Levenberg–Marquardt pass also ends at its share of the
//     time left from the pass's start, that divided by its stage and the later ones plus one) — σ0, σ0/2, … (σ0 = smoothing_deg, or 20° when that is
//     0) down to the plain Error_2, σ0 (mm) = 0.5 mm/° × σ at the level's first stage, 0.3 mm/° × σ
//     later, 0.15 × step_mm once plain; plain passes repeat while they improve, then the lattice
//     doubles and the schedule starts again at σ0; at the finest lattice it starts again from its
//     result as long as the previous round lowered the plain Error_used beyond the noise (traced,
//     or hop_mm 0), or hops (fast: hop() below, a schedule from 20° after each, ending at its
//     first plain pass; on levels of at most 32 parameters a scan, runScan below, comes first,
//     and after a conic start the first hop is a second start from the start shape, the later
//     ones alternating between the two chains, the second restarting from the start shape,
//     moved at random, when optimizer.restart_hops of its hops have not gained).
//     A blurred far field has one broad basin where
//     the plain one has many narrow ones (README: from the plane on a 4 × 8 target the paper's
//     search stops at 0.47 of the start's error, this at 0.01);
//   conic start (optimizer.conic_start, default with continuation and the fast method; not in the paper): before
//     the first pass, the biconic search of conic_start.h: its grid and heats on the finest
//     lattice with at most 64 parameters and 128 free vertices, each later stage on the next doubling up to the
//     problem's finest lattice (multiresolution; stages on the finest lattice after the first
//     refine: σ0 3, 1.5, 0.75, 1000 evaluations each); when it beats the start shape the passes
//     continue from it on its last stage's lattice (every vertex exposed, σ from 5°), otherwise
//     from the start shape; history events "conic start" / "conic start rejected";
//   mapped start (optimizer.mapped_start, default true; rotational symmetry, the fast method,
//     after a conic start that was not cut): the ray-mapping profiles of mapped_start.h on the conic start's last
//     lattice — four mappings × rims at 40–100 % of the border's radius in 1 % steps, then ten
//     corrections of the best four against the target plus half what each still misses — judged
//     plain by the problem's model; the best replaces the conic's winner when it is better
//     (history event "mapped start");
//   stop on tolerance (Error_used ≤ tolerance_absolute, or ≤ tolerance_relative × the initial
//     Error_used), on a budget (evaluations, rays, seconds), at the finest lattice with nothing
//     left to add and no smoothing left, or on a stop request.
//
// Designer runs it behind start / pause / resume / step / stop (from any thread) with a
// mutex-protected snapshot. Everything random derives from the optimizer seed and the pass
// number, so a run resumed from its checkpoint (written after every complete pass) ends where
// the uninterrupted run ends. A pass cut short by a stop request or by max_seconds is dropped,
// its evaluations uncounted (the state is the last complete pass's; with the fast method the
// best surface the cut pass evaluated is still this run's design when it beats the best, finish
// reason "time budget spent (in a pass: …)"), and so is a conic start
// (redone on resume; the snapshot still counts its evaluations; the best surface it had evaluated is still this run's design when it
// beats the best so far, finish reason "time budget spent (in the conic start: …)"); a pass that completes past max_seconds still makes the changes that follow
// it (step, vertices, level, σ) before the clock ends the run. Restoring a checkpoint that ended
// on the clock, a stop or an evaluation or ray budget continues it under the new run's budgets.

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "geometry/lattice.h"
#include "geometry/symmetry_map.h"
#include "geometry/wrapper.h"
#include "optimize/conic_start.h"
#include "optimize/objective.h"
#include "problem/problem.h"

namespace reflector {


struct DesignHistoryEntry {
  int pass = 0;          // 1-based; 0 is the initial evaluation
  int nx = 0, ny = 0;
  std::size_t exposed = 0;
  double errorUsed = 0, bar = 0;  // of the base after the pass (cd·sr^½), plain Error_used
  double stepMm = 0;
  double smoothingDeg = 0;        // σ the pass minimized under
  std::uint64_t familySize = 0, evaluations = 0, rays = 0;
  double seconds = 0;
  std::string event;  // "initial", "conic start", "mapped start", "conic start rejected", "improved", "no improvement", "step halved",
                      // "step doubled", "vertices added", "resolution doubled", "smoothing halved", "schedule restarted"
};

// What a two-stage run's fast stage left (its design, the traced stage's start, and its
// figures): kept in the traced stage's checkpoint, so that a resumed run compares that design
// with the traced stage's best and reports the stage as the run it continues did.
struct FastStageRecord {
  int nx = 0, ny = 0;             // the design's lattice (the problem's border)
  std::vector<double> heights;    // its heights, pointCount() of that lattice
  std::string finishReason;
  int passes = 0;
  std::uint64_t evaluations = 0;  // the fast stage's own (not its correction rounds')
  double wallSeconds = 0, initialFastError = 0, finalFastError = 0;
  double searchSeconds = 0;       // the fast designer's own clock (no target simulation, no rounds)
  std::vector<DesignHistoryEntry> history;  // the fast designer's (none in a checkpoint written before 2026-12-24)
};

// The fast_stage object of a checkpoint (Designer::fastStageIn reads it back).
nlohmann::json fastStageRecordJson(const FastStageRecord& record);
// A cut conic start's state as a checkpoint holds it ("conic_state"), and read back naming the
// key of a damaged value (checkpoint_reader.h).
nlohmann::json conicStateJson(const ConicStartState& state);
class CheckpointReader;
ConicStartState readConicState(const CheckpointReader& read, const nlohmann::json& j, SymmetryKind symmetry, double caseHeightMm,
                               bool traced);
// Records in a checkpoint the digests of the files the problem refers to (Problem::inputs):
// key inputs_digest, all of them as one hash, and input_digests, each file's by its key
// ({"target.file": ...}), which a refusal names the changed ones by.
void writeCheckpointInputs(nlohmann::json& checkpoint, const Problem& problem);
// Throws InputError naming source and the key unless checkpoint is a design checkpoint of
// problem (its format, problem name and digest, and the digest of the files it refers to when
// the checkpoint has one), as Designer::restore checks it.
void checkCheckpointProblem(const nlohmann::json& checkpoint, const Problem& problem, const std::string& source);

struct DesignSettings {
  OptimizerSpec optimizer;                            // the problem's, possibly overridden
  SimulationMethod method = SimulationMethod::Fast;
  int threads = 0;
  std::filesystem::path checkpointPath;               // empty: no checkpoint
  // When set, each checkpoint goes to it instead of checkpointPath (a two-stage run's fast
  // stage wraps its designer's checkpoint into the run's: design_run.h).
  std::function<void(const nlohmann::json&)> checkpointWriter;
  // A start that replaces the problem's start shape and lattice (a two-stage run's traced stage
  // starts from the fast stage's design): lattice heights, pointCount() of startLattice.
  // startPlain: the first level searches the plain Error_2 (no smoothing schedule there).
  std::optional<Lattice> startLattice;
  std::vector<double> startHeights;
  bool startPlain = false;
  // What startHeights is, as report.json's design_source names it when it is kept.
  std::string startSource = "the fast stage's design";
};
// Whether a run starts with the conic search (optimizer.conic_start; default: continuation with
// the fast method, which is also the first stage of a two-stage traced run; traced, it would
// cost some 61 000 evaluations of the tracer: the grid, 16 heats and 2 finals).
inline bool conicStartEnabled(const OptimizerSpec& spec, SimulationMethod method) {
  return spec.conicStart.value_or(spec.algorithm == OptimizerAlgorithm::Continuation && method == SimulationMethod::Fast);
}
// The problem's settings: its optimizer block and simulation method.
DesignSettings designSettingsFromProblem(const Problem& problem);
// The options of the evaluators a Designer runs with these settings: the problem's simulation,
// and with simulation.fast_rotational_average the fast method's one triangle per orbit and C
// averages (FastOptions::rotationalSymmetry; throws InputError for a lamp that is not the same
// in every C plane).
EvaluatorOptions designEvaluatorOptions(const Problem& problem, const DesignSettings& settings, const Lamp& lamp);

// How a checkpoint names the problem's cell split (key "tessellation"): "mirrored" or "paper".
// A checkpoint is resumed only on the split it was written with (one without the key: "paper").
inline const char* checkpointTessellation(const Problem& problem) { return problem.grid.mirroredCells ? "mirrored" : "paper"; }

struct DesignLevel {
  int nx = 0, ny = 0;
  std::vector<std::size_t> exposedVertices;  // the wrapper vertices exposed at the end of the level
  int passes = 0;
  double errorUsed = 0, bar = 0;
};

struct DesignSnapshot {
  enum class State { Idle, Running, Paused, Finished } state = State::Idle;
  std::string finishReason;
  int nx = 0, ny = 0;
  // The current level's wrapped lattice heights (mm), as the search holds them: the evaluator
  // simulates them clamped into the case and, under max_slope_deg, lowered by limitSlopes.
  std::vector<double> heights;
  std::vector<std::size_t> exposedVertices;  // wrapper vertices
  std::vector<std::size_t> freeVertices;     // not exposed
  std::vector<double> status;                // per exposed vertex, the latest pass's (cd²·sr); empty
                                             // before a level's first pass
  bool statusComplete = true;                // false: the latest pass's ranking was cut short (by the
                                             // clock or a stop), its unranked vertices at 0
  CGammaMatrix difference;                   // D of the latest pass (cd)
  CGammaMatrix farField;                     // of the current base (cd)
  double errorUsed = 0, bar = 0, initialError = 0, initialBar = 0;  // plain Error_used
  double searchError = 0, searchBar = 0;  // what the passes minimize (smoothed while smoothingDeg > 0)
  double stepMm = 0, smoothingDeg = 0;
  int pass = 0;
  std::uint64_t familySize = 0, evaluations = 0, rays = 0;
  double seconds = 0;
  std::vector<DesignHistoryEntry> history;
  std::vector<DesignLevel> levels;           // finished levels, then the current one
};

class Designer {
 public:
  // target: the desired distribution on the grid the far fields are tallied on.
  Designer(const Problem& problem, CGammaMatrix target, DesignSettings settings);
  ~Designer();
  Designer(const Designer&) = delete;
  Designer& operator=(const Designer&) = delete;

  // Runs passes on a worker thread until finished or stopped.
  void start();
  void pause();
  void resume();
  // Asks the run to end; the current pass ends early and is not kept. Safe from a signal
  // watcher or any thread.
  void stop();
  // Waits for the worker to end; rethrows what ended it, if anything did.
  void wait();
  // One pass on the calling thread (not while the worker runs). Returns false when finished.
  // With settings.threads N > 0 the pass runs in a task arena of N threads, so that everything
  // it spreads over threads (parallel fast evaluations, each one's triangle blocks, traces) uses
  // at most N (0: the machine's cores, as TBB counts them).
  bool step();
  // Runs to the end on the calling thread.
  void run();

  bool finished() const;
  DesignSnapshot snapshot() const;
  // Called on the running thread after every pass.
  void setPassListener(std::function<void(const DesignSnapshot&)> listener) { listener_ = std::move(listener); }
  // Called (on the running thread) while a long phase inside one step goes on — the conic start:
  // after its grid and after each group of runs, e.g. "conic start: heats 4/16 on 8x16, best
  // 5.87 (sigma 20 deg), 6.1 s".
  void setActivityListener(std::function<void(const std::string&)> listener) { activityListener_ = std::move(listener); }

  // The state after the last complete pass, and restoring it (throws InputError naming
  // source on a malformed checkpoint or one of another problem).
  nlohmann::json checkpoint() const;
  void restore(const nlohmann::json& checkpoint, const std::string& source);
  // The fast stage a checkpoint carries (key fast_stage; none before there was one), read and
  // checked against the problem's border as restore() checks the rest (InputError naming the key).
  static std::optional<FastStageRecord> fastStageIn(const nlohmann::json& checkpoint, const Problem& problem,
                                                    const std::string& source);
  // Written into every checkpoint from now on (a two-stage run's traced stage).
  void setFastStageRecord(std::optional<FastStageRecord> record) { fastStage_ = std::move(record); }

  // The lattice and heights of the best design so far: the lowest Error_used of any level (a
  // new level can start worse than the last one ended), as measured when it was reached.
  Lattice lattice() const;
  std::vector<double> heights() const;
  double bestErrorUsed() const;
  // Where that design comes from: "the best entry of the history" (the initial entry when
  // nothing beat the start), "a pass the clock cut" or "the conic start the clock cut" (work
  // the history and the checkpoint leave out, as a resumed run redoes it), or "the start"
  // (before the first evaluation).
  std::string designSource() const;

 private:
  struct Level;
  void initialize();
  // The conic start (conic_start.h) from the finest lattice with at most 64 parameters up to
  // the problem's finest; the lattice search continues from the conic when it beats the start shape.
  void runConicStart();
  // After the conic start, under rotational symmetry: the ray-mapping profiles
  // (mapped_start.h) on lattice; the best replaces found when it beats it. Returns whether it did.
  bool runMappedStart(const Lattice& lattice, std::uint64_t rays, std::uint64_t seed, ConicStartResult& found);
  void buildLevel(const Lattice& lattice, std::vector<double> surfaceHeights, const std::vector<std::size_t>& exposed);
  void runPass();
  bool addVertices();
  // After vertices were added or the lattice doubled: exposed values clamped into the case, and
  // interpolated vertices the wrapper would put outside it exposed too (clamped), a few rounds.
  void keepInsideCase();
  void recordBest();
  bool increaseResolution();
  // Halves σ (off below 1°); false when it was already off.
  bool reduceSmoothing();
  // Basin hopping (continuation, fast method): the best design with the exposed vertices whose
  // lattice points lie in the 3 × 3 neighbourhood of a random exposed vertex's points moved by
  // optimizer.hop_mm × a normal deviate each (seeded by the pass; on levels of more than
  // kScanMaxParameters parameters one smooth Gaussian bump about that vertex instead), the schedule from
  // kHopSmoothingDeg. Returns false when hops are off. After a conic start on a level of at most
  // kScanMaxParameters parameters, the first hop is a second start instead (the start shape on
  // this lattice, the schedule from kHopSmoothingDeg), and later hops alternate between the two
  // chains, each from its own best; the second chain's turn after restart_hops of its hops
  // without a gain of kMinimumGain restarts it instead (the start shape, every parameter moved
  // by kRestartMm × a normal deviate, its best forgotten). hopEvent_ names what it did.
  bool hop(int pass);
  // A chain's (re)start for hop(): the start shape on this lattice, every parameter moved by
  // sigmaMm × a normal deviate (seeded by the pass; 0: unmoved), the schedule from
  // kHopSmoothingDeg, hopEvent_ = event.
  void fromStartShape(double sigmaMm, int pass, const std::string& event);
  // Scans (continuation, fast method, at most kScanMaxParameters parameters): planScan, at the
  // end of a schedule at the finest lattice, makes the next pass a scan unless the last scan
  // found nothing and the best design has not moved since; runScan evaluates the best design
  // with each height set to every value of a 1 mm grid over the case, then with each pair of
  // neighbouring vertices offset together by every pair of nonzero grid values within
  // ±optimizer.scan_mm, and goes on from the best move when it gains (one plain pass, then the
  // next scan) — else hops (hops off: restarts the schedule when the round still gained, else
  // ends the run). A free-form 4 × 8 design stuck with one or two vertices 5–12 mm off
  // (a narrow valley each) is found this way where a random hop rarely lands.
  bool planScan();
  // The round since the last level change, hop or restart gained more than both bars and
  // kMinimumGain of its start (continuation at the finest lattice restarts its schedule then).
  bool roundGained() const;
  void runScan();
  // The current chain's best once there are two chains (hop()); before, the best design's
  // parameters when it lies on this level's lattice with these exposed vertices, else the current ones.
  std::vector<double> searchBase() const;
  // Whether the best design lies on this level's lattice with its exposed vertices.
  bool bestOnThisLevel() const;
  // Whether two parameters' lattice points lie within one cell of each other (3 × 3).
  bool neighbours(std::size_t a, std::size_t b) const;
  // The distance in lattice spacings between the nearest lattice points of two parameters
  // (a rotational profile's knots, which have no lattice points: their index distance).
  double latticeDistance(std::size_t a, std::size_t b) const;
  // Drops a pass cut by a stop request or the clock (returns true): counters restored, its
  // best surface kept as the design when it beats the best (fast method).
  bool dropCutPass(bool cut, std::uint64_t evaluationsBefore, std::uint64_t raysBefore);
  // The end of every kept pass: the clock, the level's record, the best, the history entry.
  void recordPass(std::uint64_t family, const std::string& event);
  double initialSmoothingDeg() const;
  // clock false: the deterministic ends only (tolerance, evaluation and ray budgets); a pass
  // that completes past max_seconds still makes its step, vertex, level and σ changes, as the
  // uninterrupted run does, and the clock is checked after them.
  void checkTermination(bool clock = true);
  bool budgetExhausted() const;
  bool timeExhausted() const;
  double elapsedSeconds() const;  // this run's wall time, resumed runs' included
  void publish();
  void writeCheckpoint() const;
  Objective objective();
  // objective() over several points: with the fast method and more than one thread, shared
  // out between evaluator_ and one helper evaluator per further thread (each with a copy of the
  // level's wrapper); the same Evaluations, counters and pass best as objective() in turn.
  BatchObjective batchObjective();
  void notePassBest(const std::vector<double>& parameters, const Evaluation& evaluation);
  int threadCount() const;
  std::unique_ptr<Evaluator> makeEvaluator() const;
  struct Helper;
  std::vector<std::unique_ptr<Helper>> helpers_;
  // Levels built so far (buildLevel), and the one the helpers' lattices are for: a count, not
  // the level's address, which a new level can reuse.
  std::uint64_t levelGeneration_ = 0, helpersGeneration_ = 0;
  // The best plain Error_used among the evaluations since the last reset (fast method only:
  // traced single evaluations are noisy) and its wrapper parameters; objective() keeps it.
  double passBestError_ = 0;
  std::vector<double> passBestParameters_;

  Problem problem_;
  DesignSettings settings_;
  std::unique_ptr<Evaluator> evaluator_;
  bool stepInArena();  // step()'s work, in the arena of settings.threads
  std::unique_ptr<Level> level_;

  // The run's state (checkpointed).
  bool initialized_ = false, finished_ = false;
  std::string finishReason_;
  std::optional<FastStageRecord> fastStage_;  // written into every checkpoint (setFastStageRecord)
  std::vector<double> parameters_;
  Evaluation current_;
  double initialError_ = 0, initialBar_ = 0;
  bool conicPending_ = false;  // the conic start was cut by the clock or a stop: run it next
  // What the cut (or running) conic start did whole: a resumed run skips it (conic_start.h). While
  // the conic start runs, each phase it ends is checkpointed as a cut conic start would be: the
  // counters as before it, conic_pending, and this state.
  ConicStartState conicState_;
  bool conicCheckpointing_ = false;
  std::uint64_t conicEvaluationsBefore_ = 0, conicRaysBefore_ = 0;
  double roundStartError_ = 0, roundStartBar_ = 0;  // plain Error_used when the level or the schedule (continuation) began
  bool roundCutShort_ = false;  // a pass of this schedule ended at its share of the clock (continuation)
  double stepMm_ = 0;
  int pass_ = 0, passesAtLevel_ = 0;
  double secondsBefore_ = 0;  // elapsed in earlier runs (resumed)
  std::vector<DesignHistoryEntry> history_;
  std::vector<DesignLevel> levels_;
  std::vector<double> status_;
  bool statusComplete_ = true;  // the latest ranking reached every exposed vertex
  CGammaMatrix difference_;
  std::uint64_t lastFamilySize_ = 0;
  int bestNx_ = 0, bestNy_ = 0;
  std::vector<double> bestHeights_;
  double bestErrorUsed_ = 0;
  std::vector<double> bestParameters_;  // the wrapper's parameters of the best (its lattice: bestNx_ × bestNy_)
  bool hopping_ = false;  // continuation at the finest lattice has started hopping (basin hopping)
  bool scanPending_ = false;  // the next pass is a scan (planScan)
  std::array<double, 2> scannedError_{0.0, 0.0};  // per chain: the base's Error_used at the last scan that found nothing (0: none)
  bool conicUsed_ = false;  // the lattice search went on from a conic start
  // Two chains of hops (hop()): 0 from the conic start, 1 from the start shape; each one's best
  // (parameters on the finest lattice, plain Error_used).
  bool chainsStarted_ = false;
  int chain_ = 0;
  std::array<double, 2> chainBestError_{0.0, 0.0};
  std::array<std::vector<double>, 2> chainBestParameters_;
  std::array<int, 2> hopsSinceBest_{0, 0};  // per chain: its hops since its best last gained kMinimumGain (restarts)
  std::string hopEvent_;  // the history event of the last hop
  // A conic start, or a fast-method pass, cut by the clock or a stop: the best surface it
  // evaluated (plain Error_used), handed out as the design while it beats the best (not
  // checkpointed: a resumed run redoes the cut step).
  bool cutBestBetter() const;
  std::string cutConicReason() const;  // the finish reason of a run the clock ended in its conic start
  std::vector<double> cutBestHeights_;
  int cutBestNx_ = 0, cutBestNy_ = 0;
  double cutBestError_ = 0;
  std::function<void(const std::string&)> activityListener_;
  std::uint64_t cutConicEvaluations_ = 0, cutConicRays_ = 0;  // what it spent (in the snapshot, not the counters)

  std::chrono::steady_clock::time_point startTime_;
  std::atomic<bool> stopRequested_{false}, paused_{false}, running_{false};
  mutable std::mutex snapshotMutex_;
  DesignSnapshot snapshot_;
  std::mutex pauseMutex_;
  std::condition_variable pauseCondition_;
  std::thread worker_;
  std::exception_ptr failure_;
  std::function<void(const DesignSnapshot&)> listener_;
};

}  // namespace reflector
