#include "optimize/design.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <string>

#include <tbb/task_group.h>

#include "core/error.h"
#include "core/file_io.h"
#include "core/rng.h"
#include "geometry/resolution.h"
#include "optimize/alternatives.h"
#include "optimize/brute_force.h"
#include "optimize/checkpoint_reader.h"
#include "optimize/conic_start.h"
#include "optimize/least_squares.h"
#include "optimize/mapped_start.h"
#include "optimize/status.h"
#include "simulation/optical_set.h"
#include "trace/light_tracer.h"

namespace reflector {

struct Designer::Level {
  std::unique_ptr<Lattice> lattice;
  std::unique_ptr<ParameterMap> map;
  std::unique_ptr<SurfaceWrapper> wrapper;
};

struct Designer::Helper {
  std::unique_ptr<Evaluator> evaluator;
  std::unique_ptr<SurfaceWrapper> wrapper;
};

namespace {
constexpr double kTracedDifferencePerStep = 1.0;  // lm traced: its difference step / the pass's step (0.25: 0.95 of the start on the test target, 1: 0.86)
constexpr int kStepHalvings = 2;      // step, step/2, step/4 before vertices are added
constexpr double kMaxExpansion = 4.0;  // the step grows up to 4 × step_mm while the base keeps reaching the family's edge
constexpr double kMinimumGain = 1e-3;  // a pass must gain this fraction to count as an improvement
constexpr double kSmoothingOffDeg = 1.0;  // σ below this: no smoothing
constexpr double kContinuationSmoothingDeg = 20.0;  // continuation's σ when smoothing_deg is 0
constexpr double kContinuationFirstStepPerDeg = 0.5;  // continuation's σ0 (mm) per degree of smoothing, first stage of a level
constexpr double kContinuationStepPerDeg = 0.3;       // … at the later stages
constexpr double kContinuationPlainStep = 0.15;       // … × step_mm once the smoothing is off
constexpr std::uint64_t kContinuationEvaluationsPerParameter = 300;  // a continuation pass: 300 n + 1000 evaluations
constexpr std::uint64_t kContinuationEvaluationsBase = 1000;
constexpr double kRestartMm = 8.0;  // a restart's σ about the start shape (optimizer.restart_hops)
constexpr double kFineHopSmoothingDeg = 5.0;  // a smooth hop's schedule (levels above kScanMaxParameters) starts here
constexpr double kHopSmoothingDeg = 20.0;  // a hop's schedule starts here (optimizer.hop_mm)
constexpr std::size_t kScanMaxParameters = 32;  // scans (optimizer.scan_mm) on levels with at most this many parameters
constexpr double kScanStepMm = 1.0;             // a scan's grid: each height over the case, each pair's offsets
constexpr std::size_t kScanBatch = 256;         // a scan's evaluations between two stop checks
constexpr std::size_t kConicLatticeParameters = 64;  // the conic start's lattice: the finest doubling with at most this many parameters
constexpr std::size_t kConicLatticeVertices = 128;   // … and at most this many free vertices (what an evaluation costs)
constexpr double kConicWarmSmoothingDeg = 5.0;      // σ the lattice search starts at after a conic start
// The mapped start (runMappedStart): rims from kMappedRimLow to 1 of the border's radius in
// kMappedRimSteps steps, then kMappedCorrectionRounds corrections of the best kMappedCorrected.
constexpr double kMappedRimLow = 0.4;
constexpr int kMappedRimSteps = 60;
constexpr std::size_t kMappedCorrected = 4;
constexpr int kMappedCorrectionRounds = 10;
constexpr double kMappedCorrectionGain = 0.5;
constexpr double kConicSigma0 = 10.0;               // the conic start's σ0 (ConicStartOptions)
constexpr double kConicRefineSigma0 = 3.0;          // … at its first refining stage on the finest lattice (then halved)
constexpr std::uint64_t kConicRefineEvaluations = 1000;  // … evaluations of each refining stage

// How a continuation run ends at its finest lattice when neither a hop, a scan nor another
// round of its schedule is left to gain.
constexpr const char* kConvergedReason = "converged at the finest lattice (its last schedule gained nothing)";
// … when the clock's shares cut that schedule's passes short: more time may gain (a traced run
// whose last passes had 1–31 evaluations each said "converged").
constexpr const char* kCutShortReason =
    "cut short by the clock (the last schedule gained nothing, its passes ended at their share of the time left)";

std::uint64_t passSeed(std::uint64_t seed, int pass) {
  return (seed * 0x2545F4914F6CDD1Dull + static_cast<std::uint64_t>(pass) * 0x9E3779B97F4A7C15ull) >> 1;
}
}  // namespace

EvaluatorOptions designEvaluatorOptions(const Problem& problem, const DesignSettings& settings, const Lamp& lamp) {
  EvaluatorOptions options;
  options.method = settings.method;
  options.maxBounces = problem.simulation.maxBounces;
  options.batches = std::max(2, problem.simulation.batches);
  options.threads = settings.threads;
  options.fast = fastOptionsFromProblem(problem);
  // --threads 1 keeps a fast evaluation on the caller's thread too (its triangles were spread
  // over every core: 6.6 s of CPU in a 4.1 s run). More threads share the caller's arena (0),
  // where the batches of evaluations already run on every core.
  if (settings.threads == 1) options.fast.threads = 1;
  options.maxSlopeDeg = problem.maxSlopeDeg;
  options.symmetry = problem.symmetry;
  options.symmetryAxis = Vec2(problem.lamp.positionMm.x, problem.lamp.positionMm.y);
  // simulation.fast_rotational_average: the search's fast evaluations follow one triangle per
  // orbit and compare C averages (FastOptions::rotationalSymmetry); the design is measured
  // afterwards in full. The problem file checked the luminaire's shape, this its lamp.
  if (problem.simulation.fastRotationalAverage) {
    if (!rotationallySymmetric(problem, lamp)) {
      throw errorAtKey(problem.source.string(), "simulation.fast_rotational_average",
                       "needs a lamp with the same intensity in every C plane");
    }
    options.fast.rotationalSymmetry = true;
  }
  return options;
}

DesignSettings designSettingsFromProblem(const Problem& problem) {
  DesignSettings settings;
  settings.optimizer = problem.optimizerSpec;
  settings.method = problem.simulation.method;
  return settings;
}

Designer::Designer(const Problem& problem, CGammaMatrix target, DesignSettings settings)
    : problem_(problem), settings_(std::move(settings)) {
  const Lamp lamp = lampFromProblem(problem);
  evaluator_ = std::make_unique<Evaluator>(lamp, materialFromProblem(problem), std::move(target), problem.caseHeightMm,
                                           designEvaluatorOptions(problem, settings_, lamp));
  stepMm_ = settings_.optimizer.stepMm;
  startTime_ = std::chrono::steady_clock::now();
}

Designer::~Designer() {
  stop();
  if (worker_.joinable()) worker_.join();
}

Objective Designer::objective() {
  return [this](const std::vector<double>& parameters, std::uint64_t rays, std::uint64_t seed) {
    Evaluation evaluation = evaluator_->evaluateParameters(*level_->wrapper, parameters, rays, seed);
    notePassBest(parameters, evaluation);
    return evaluation;
  };
}

void Designer::notePassBest(const std::vector<double>& parameters, const Evaluation& evaluation) {
  if (evaluator_->method() == SimulationMethod::Fast &&
      (passBestParameters_.empty() || evaluation.rawErrorUsed < passBestError_)) {
    passBestError_ = evaluation.rawErrorUsed;
    passBestParameters_ = parameters;  // (the wrapped heights cost an interpolation: made when needed)
  }
}

int Designer::threadCount() const {
  // (TBB's count follows the process's CPU affinity, which hardware_concurrency does not.)
  return settings_.threads > 0 ? settings_.threads : defaultThreadCount();
}

std::unique_ptr<Evaluator> Designer::makeEvaluator() const {
  const Lamp lamp = lampFromProblem(problem_);
  return std::make_unique<Evaluator>(lamp, materialFromProblem(problem_), evaluator_->target(), problem_.caseHeightMm,
                                     designEvaluatorOptions(problem_, settings_, lamp));
}

BatchObjective Designer::batchObjective() {
  const std::size_t slots = evaluator_->method() == SimulationMethod::Fast ? static_cast<std::size_t>(threadCount()) : 1;
  if (slots <= 1) return serialBatch(objective());
  return [this, slots](const std::vector<std::vector<double>>& points, std::uint64_t rays, std::uint64_t seed) {
    if (points.size() <= 1) return serialBatch(objective())(points, rays, seed);
    // The helpers follow the level (lattice), its wrapper (exposed set, interpolated heights),
    // the smoothing and the fast split; a fast evaluation depends on nothing else, so which
    // evaluator computes a point does not change its Evaluation.
    if (helpersGeneration_ != levelGeneration_) helpers_.clear();
    while (helpers_.size() + 1 < slots) {
      auto helper = std::make_unique<Helper>();
      helper->evaluator = makeEvaluator();
      helper->evaluator->setLattice(*level_->lattice);
      helpers_.push_back(std::move(helper));
    }
    helpersGeneration_ = levelGeneration_;
    const FastOptions& split = evaluator_->fastOptions();
    for (auto& helper : helpers_) {
      helper->wrapper = std::make_unique<SurfaceWrapper>(*level_->wrapper);
      if (helper->evaluator->smoothingDeg() != evaluator_->smoothingDeg()) helper->evaluator->setSmoothing(evaluator_->smoothingDeg());
      const FastOptions& own = helper->evaluator->fastOptions();
      if (own.subdivision != split.subdivision || own.footprintCells != split.footprintCells) {
        helper->evaluator->setFastSplit(split.subdivision, split.footprintCells);
      }
    }
    std::vector<Evaluation> evaluations(points.size());
    std::atomic<std::size_t> next{0};
    auto work = [&](std::size_t slot) {
      Evaluator& evaluator = slot == 0 ? *evaluator_ : *helpers_[slot - 1]->evaluator;
      SurfaceWrapper& wrapper = slot == 0 ? *level_->wrapper : *helpers_[slot - 1]->wrapper;
      for (std::size_t k = next++; k < points.size(); k = next++) {
        evaluations[k] = evaluator.evaluateParameters(wrapper, points[k], rays, seed);
      }
    };
    tbb::task_group tasks;
    for (std::size_t slot = 1; slot < slots; ++slot) tasks.run([&work, slot] { work(slot); });
    try {
      work(0);
    } catch (...) {
      next = points.size();
      tasks.wait();
      throw;
    }
    tasks.wait();
    // The helpers' evaluations count as evaluator_'s; the main wrapper ends at the last point.
    std::uint64_t evaluationCount = evaluator_->evaluations(), rayCount = evaluator_->raysTraced();
    for (auto& helper : helpers_) {
      evaluationCount += helper->evaluator->evaluations();
      rayCount += helper->evaluator->raysTraced();
      helper->evaluator->setCounters(0, 0);
    }
    evaluator_->setCounters(evaluationCount, rayCount);
    level_->wrapper->setParameters(points.back());
    for (std::size_t k = 0; k < points.size(); ++k) notePassBest(points[k], evaluations[k]);
    return evaluations;
  };
}

void Designer::buildLevel(const Lattice& lattice, std::vector<double> surfaceHeights, const std::vector<std::size_t>& exposed) {
  auto level = std::make_unique<Level>();
  level->lattice = std::make_unique<Lattice>(lattice);
  Vec2 axis(problem_.lamp.positionMm.x, problem_.lamp.positionMm.y);
  level->map = std::make_unique<ParameterMap>(*level->lattice, problem_.symmetry, axis);
  level->wrapper = std::make_unique<SurfaceWrapper>(*level->lattice, *level->map, std::move(surfaceHeights));
  level->wrapper->exposeVertices(exposed);
  level_ = std::move(level);
  ++levelGeneration_;
  status_.clear();  // (the last level's: measured again by the next pass)
  statusComplete_ = true;
  evaluator_->setLattice(*level_->lattice);
  parameters_ = level_->wrapper->parameters();
}

void Designer::keepInsideCase() {
  SurfaceWrapper& wrapper = *level_->wrapper;
  const double top = problem_.caseHeightMm;
  for (int round = 0; round < 8; ++round) {
    // Exposed values into the case, then expose the interpolated vertices that still leave it.
    std::vector<double> parameters = wrapper.parameters();
    for (double& value : parameters) value = std::clamp(value, 0.0, top);
    wrapper.setParameters(parameters);
    std::vector<double> heights = wrapper.wrappedHeights();
    std::set<std::size_t> outside;
    for (std::size_t index : level_->lattice->freeIndices()) {
      if (heights[index] >= 0.0 && heights[index] <= top) continue;
      long parameter = level_->map->parameterOfPoint(index);
      if (parameter >= 0 && !wrapper.isExposed(static_cast<std::size_t>(parameter))) {
        outside.insert(static_cast<std::size_t>(parameter));
      }
    }
    if (outside.empty()) break;
    wrapper.exposeVertices(std::vector<std::size_t>(outside.begin(), outside.end()));
  }
  parameters_ = wrapper.parameters();
  for (double& value : parameters_) value = std::clamp(value, 0.0, top);
  wrapper.setParameters(parameters_);
}

void Designer::initialize() {
  // The start shape on the start lattice, every wrapper vertex exposed (paper: 2 × 4, 4 under
  // bilateral symmetry).
  std::vector<std::string> warnings;
  std::optional<Lattice> startLattice = settings_.startLattice;
  std::vector<double> startHeights = settings_.startHeights;
  if (!startLattice) {
    ReflectorSurface start = surfaceFromShape(problem_, problem_.start, startLatticeSize(problem_), warnings);
    startLattice = start.lattice();
    startHeights = start.heights();
  } else if (startHeights.size() != startLattice->pointCount()) {
    throw std::invalid_argument("Designer: startHeights does not match startLattice");
  }
  const Lattice& lattice = *startLattice;
  ParameterMap map(lattice, problem_.symmetry, Vec2(problem_.lamp.positionMm.x, problem_.lamp.positionMm.y));
  std::vector<std::size_t> all(map.parameterCount());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  buildLevel(lattice, map.symmetrizeWithin(startHeights, 0.0, problem_.caseHeightMm), all);
  evaluator_->setSmoothing(settings_.startPlain ? 0.0 : initialSmoothingDeg());
  current_ = objective()(parameters_, settings_.optimizer.raysStart, passSeed(settings_.optimizer.seed, 0));
  initialError_ = current_.rawErrorUsed;
  initialBar_ = current_.rawBar;
  roundStartError_ = current_.rawErrorUsed;
  roundCutShort_ = false;
  roundStartBar_ = current_.rawBar;
  initialized_ = true;
  levels_.push_back({lattice.nx(), lattice.ny(), level_->wrapper->exposedVertices(), 0, current_.rawErrorUsed, current_.rawBar});
  recordBest();
  history_.push_back({0, lattice.nx(), lattice.ny(), parameters_.size(), current_.rawErrorUsed, current_.rawBar, stepMm_,
                      evaluator_->smoothingDeg(), 0, evaluator_->evaluations(), evaluator_->raysTraced(), 0.0, "initial"});
  // The clock is checked after the conic start (which polls it itself and, cut, runs again on
  // resume), so a run that is out of time here resumes the way the uninterrupted run goes on.
  checkTermination(false);
  if (!finished_ && !settings_.startLattice && conicStartEnabled(settings_.optimizer, settings_.method)) runConicStart();
  checkTermination();
}

void Designer::runConicStart() {
  const OptimizerSpec& spec = settings_.optimizer;
  const Vec2 axis(problem_.lamp.positionMm.x, problem_.lamp.positionMm.y);
  // The finest lattice the doublings reach with at most kConicLatticeParameters parameters and
  // kConicLatticeVertices free vertices. The biconic has 3–7 parameters whatever the lattice,
  // so what bounds its grid and heats is an evaluation's cost, the vertices: a rotational
  // 64 × 64 lattice has 33 parameters but 3 228 free vertices (its heats took 29 s there, on
  // 8 × 8 they take a fraction of a second).
  Lattice lattice = *level_->lattice;
  while (canDouble(lattice, problem_.grid.maxNx, problem_.grid.maxNy)) {
    Lattice next = lattice.withResolution(2 * lattice.nx(), 2 * lattice.ny());
    if (ParameterMap(next, problem_.symmetry, axis).parameterCount() > kConicLatticeParameters ||
        next.freeCount() > kConicLatticeVertices) {
      break;
    }
    lattice = next;
  }
  ParameterMap map(lattice, problem_.symmetry, axis);
  evaluator_->setLattice(lattice);
  ConicStartOptions options;
  // Multiresolution when the problem's lattice is finer: the grid and the heats run on the
  // conic lattice (where they are cheap), each later stage on the next doubling up to the
  // finest, where the target's far field came from (a coarse lattice's facets bend the fit).
  // The stages that double search as widely as the heats (σ0 10, 2500 evaluations); the
  // stages on the finest lattice after the last doubling refine what they found (σ0 3, then
  // halved each stage; 1000 each): for 32 × 64, 10° on 16 × 32 and 5° on 32 × 64 search, 2.5°
  // (σ0 3) and plain (σ0 1.5) refine.
  Lattice stageLattice = lattice;
  bool finer = false;
  double refineSigma0 = kConicRefineSigma0;
  for (std::size_t stage = 0; stage < options.schedule.size(); ++stage) {
    double sigma0 = kConicSigma0;
    std::uint64_t evaluations = options.evaluationsPerStage;
    if (stage > 0 && canDouble(stageLattice, problem_.grid.maxNx, problem_.grid.maxNy)) {
      stageLattice = stageLattice.withResolution(2 * stageLattice.nx(), 2 * stageLattice.ny());
      finer = true;
    } else if (stage > 0 && finer) {
      sigma0 = refineSigma0;
      refineSigma0 *= 0.5;
      evaluations = kConicRefineEvaluations;
    }
    options.stageLattices.push_back(stageLattice);
    options.stageSigma0.push_back(sigma0);
    options.stageEvaluations.push_back(evaluations);
  }
  if (!finer) {
    options.stageLattices.clear();
    options.stageSigma0.clear();
    options.stageEvaluations.clear();
  }
  options.rays = spec.raysStart;
  options.seed = passSeed(spec.seed, 0) ^ 3;
  if (activityListener_) {
    options.progress = [this](const ConicProgress& progress) {
      const double seconds = secondsBefore_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - startTime_).count();
      char sigma[32] = "plain";
      if (progress.smoothingDeg > 0) std::snprintf(sigma, sizeof sigma, "sigma %.3g deg", progress.smoothingDeg);
      char line[256];
      std::snprintf(line, sizeof line, "conic start: %s %zu/%zu on %dx%d, best %.4g (%s), %.1f s", progress.phase,
                    progress.done, progress.total, progress.nx, progress.ny, progress.best, sigma, seconds);
      activityListener_(line);
    };
  }
  options.caseHeightMm = problem_.caseHeightMm;
  options.axis = axis;
  options.goodEnough = std::max(spec.toleranceAbsolute, spec.toleranceRelative * initialError_);
  // The fast method's starts run two at a time (its evaluations are too small to share well);
  // the tracer parallelizes each evaluation instead.
  options.parallel = evaluator_->method() == SimulationMethod::Fast ? std::max(1, threadCount()) : 1;
  options.maxEvaluations = spec.maxEvaluations > evaluator_->evaluations() ? spec.maxEvaluations - evaluator_->evaluations() : 0;
  // With simulation.fast_bounces or fast_pole_disc the biconics are searched with the paper's
  // fast method: smooth conics cast little light between facets, and the bounces cost 4–5× an
  // evaluation (on the 64 × 64 circle they kept a 90 s run in its conic start; without them it
  // is done in 29 s); the pole disc about 3× there (with both keys that conic start took 67 s
  // with the disc, 17 s without, ending at 169 against 178, and the 90 s runs ended better
  // without: README). What the search found is evaluated again with the problem's model before
  // the lattice search goes on.
  const int bounces = evaluator_->fastOptions().bounces;
  const bool poleDisc = evaluator_->fastOptions().poleDisc;
  const bool paperModel = evaluator_->method() == SimulationMethod::Fast && (bounces > 0 || poleDisc);
  auto paper = [paperModel](Evaluator& evaluator) {
    if (!paperModel) return;
    evaluator.setFastBounces(0);
    evaluator.setFastPoleDisc(false);
  };
  paper(*evaluator_);
  auto makeEvaluator = [this, paper] {
    std::unique_ptr<Evaluator> made = this->makeEvaluator();
    paper(*made);
    return made;
  };
  // Polled from parallel runs too: then only the stop flag and the clock (the evaluation budget
  // is shared out between the runs; the fast method traces no rays); one at a time, every budget.
  const bool serial = options.parallel == 1;
  const std::uint64_t evaluationsBefore = evaluator_->evaluations(), raysBefore = evaluator_->raysTraced();
  conicPending_ = false;
  // (A cut best restored from a checkpoint stays while this conic start is cut again, unless it
  // finds better; done whole, it supersedes it.)
  cutConicEvaluations_ = cutConicRays_ = 0;
  // What a cut conic start did whole is skipped (a copy: conicState_ grows as this one goes), and
  // each phase this one ends is checkpointed as a cut conic start would be, so that a crash
  // loses at most the phase it was in.
  const ConicStartState resumeFrom = conicState_;
  if (!resumeFrom.empty()) options.resume = &resumeFrom;
  conicEvaluationsBefore_ = evaluationsBefore;
  conicRaysBefore_ = raysBefore;
  options.phaseDone = [this](const ConicStartState& state) {
    conicState_ = state;
    conicCheckpointing_ = true;
    try {
      writeCheckpoint();
    } catch (...) {
      conicCheckpointing_ = false;
      throw;
    }
    conicCheckpointing_ = false;
  };
  ConicStartResult found = conicStart(
      *evaluator_, map, options,
      [this, serial] { return stopRequested_.load() || timeExhausted() || (serial && budgetExhausted()); }, makeEvaluator);
  conicState_ = found.stopped && (stopRequested_ || timeExhausted()) ? found.state : ConicStartState{};
  const double seconds = secondsBefore_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - startTime_).count();
  const Lattice resultLattice = options.stageLattices.empty() ? lattice : options.stageLattices.back();
  if (paperModel) {
    evaluator_->setFastBounces(bounces);
    evaluator_->setFastPoleDisc(poleDisc);
    if (!found.evaluation.farField.values.empty()) {
      evaluator_->setLattice(resultLattice);
      evaluator_->setSmoothing(0.0);
      found.evaluation = evaluator_->evaluateHeights(found.heights, options.rays, options.seed);
    }
  }
  if (found.stopped && (stopRequested_ || timeExhausted())) {
    // Cut by a stop request or the clock: dropped like a cut pass (its evaluations uncounted,
    // the history and the checkpoint as before it), and a resumed run does it again from the
    // start. The best surface it had evaluated is still what this run hands out as its design
    // (heights(), bestErrorUsed()) when it beats the best so far: a run whose clock ends in
    // the conic start is not left with the start shape.
    const bool kept = !found.evaluation.farField.values.empty() &&
                      (bestHeights_.empty() || found.evaluation.rawErrorUsed < bestErrorUsed_) &&
                      (cutBestHeights_.empty() || found.evaluation.rawErrorUsed < cutBestError_);
    cutConicEvaluations_ = evaluator_->evaluations() - evaluationsBefore;
    cutConicRays_ = evaluator_->raysTraced() - raysBefore;
    if (kept) {
      cutBestError_ = found.evaluation.rawErrorUsed;
      cutBestNx_ = resultLattice.nx();
      cutBestNy_ = resultLattice.ny();
      cutBestHeights_ = found.heights;
    }
    evaluator_->setCounters(evaluationsBefore, raysBefore);
    evaluator_->setLattice(*level_->lattice);
    evaluator_->setSmoothing(initialSmoothingDeg());
    conicPending_ = true;
    if (!stopRequested_) {
      finished_ = true;
      // (Its best so far may be an earlier run's, restored, that this one did not beat.)
      // (A start left unchanged said only "time budget spent": under a slope limit no biconic
      // may beat the plane.)
      finishReason_ = cutBestBetter() ? cutConicReason()
                                      : "time budget spent (in the conic start: nothing it tried beats the start)";
    }
    return;
  }
  cutBestHeights_.clear();  // the conic start done whole supersedes a cut one's best (see recordPass)
  const bool mapped = runMappedStart(resultLattice, options.rays, options.seed, found);
  if (found.evaluation.rawErrorUsed >= current_.rawErrorUsed) {
    // No better than the start: the lattice search starts from the start shape.
    evaluator_->setLattice(*level_->lattice);
    evaluator_->setSmoothing(initialSmoothingDeg());
    history_.push_back({0, lattice.nx(), lattice.ny(), map.parameterCount(), current_.rawErrorUsed, current_.rawBar, stepMm_,
                        0.0, found.gridSize, evaluator_->evaluations(), evaluator_->raysTraced(), seconds, "conic start rejected"});
    checkTermination();
    return;
  }
  const ParameterMap resultMap(resultLattice, problem_.symmetry, axis);
  std::vector<std::size_t> all(resultMap.parameterCount());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  buildLevel(resultLattice, found.heights, all);
  if (problem_.symmetry == SymmetryKind::Rotational) {
    // A biconic clamped at 0 or at the case is a profile with kinks (symmetrizeWithin), which
    // the wrapper's least-squares fit reproduces to ~1e-8 mm only: the lattice search's own
    // surface is what is judged (class maps reproduce their heights as they are).
    const std::vector<double> wrapped = level_->wrapper->wrappedHeights();
    if (wrapped != found.heights) {
      evaluator_->setLattice(resultLattice);
      evaluator_->setSmoothing(0.0);
      found.evaluation = evaluator_->evaluateHeights(wrapped, options.rays, options.seed);
    }
  }
  current_ = found.evaluation;
  conicUsed_ = true;
  levels_.push_back({resultLattice.nx(), resultLattice.ny(), level_->wrapper->exposedVertices(), 0, current_.rawErrorUsed, current_.rawBar});
  recordBest();
  history_.push_back({0, resultLattice.nx(), resultLattice.ny(), parameters_.size(), current_.rawErrorUsed, current_.rawBar, stepMm_, 0.0,
                      found.gridSize, evaluator_->evaluations(), evaluator_->raysTraced(), seconds,
                      mapped ? "mapped start" : "conic start"});
  checkTermination();
  // (Finished there, nothing more is evaluated: report.json's evaluations are the last entry's.)
  if (finished_) return;
  // The lattice search goes on from the conic, under a mild smoothing (a fine-tuning schedule).
  evaluator_->setSmoothing(std::min(kConicWarmSmoothingDeg, initialSmoothingDeg()));
  current_ = objective()(parameters_, spec.raysStart, passSeed(spec.seed, 0) ^ 1);
  roundStartError_ = current_.rawErrorUsed;
  roundCutShort_ = false;
  roundStartBar_ = current_.rawBar;
}

bool Designer::runMappedStart(const Lattice& lattice, std::uint64_t rays, std::uint64_t seed, ConicStartResult& found) {
  // Fast evaluations only: the ~300 of them take a second or two on a 64 × 64 lattice, so the
  // step runs whole (no stop or clock polled inside it: a resumed run redoes nothing here).
  if (problem_.symmetry != SymmetryKind::Rotational || !settings_.optimizer.mappedStart.value_or(true)) return false;
  if (evaluator_->method() != SimulationMethod::Fast || found.evaluation.farField.values.empty()) return false;
  const Vec2 axis(problem_.lamp.positionMm.x, problem_.lamp.positionMm.y);
  const ParameterMap map(lattice, problem_.symmetry, axis);
  double borderRadius = 0.0;
  for (const Vec2& p : lattice.border().points()) borderRadius = std::max(borderRadius, std::hypot(p.x - axis.x, p.y - axis.y));
  const LampSampler lamp(evaluator_->lamp());
  const CGammaMatrix& target = evaluator_->target();
  // Each profile under the problem's own model, plain, as the conic start's winner was.
  evaluator_->setLattice(lattice);
  evaluator_->setSmoothing(0.0);
  const double conicError = found.evaluation.rawErrorUsed;
  const auto startTime = std::chrono::steady_clock::now();
  struct Tried {
    MappingChoice choice;
    Evaluation evaluation;
  };
  std::vector<Tried> tried;
  bool taken = false;
  std::size_t evaluated = 0;
  auto evaluate = [&](const MappedProfile& profile) {
    std::vector<double> heights = mappedHeights(lattice, map, profile, problem_.caseHeightMm);
    Evaluation evaluation = evaluator_->evaluateHeights(heights, rays, seed);
    ++evaluated;
    if (evaluation.rawErrorUsed < found.evaluation.rawErrorUsed) {
      found.evaluation = evaluation;
      found.heights = std::move(heights);
      taken = true;
    }
    return evaluation;
  };
  // 1. The scan: every mapping, rims from 40 % to 100 % of the border's radius.
  MappedStartOptions options{borderRadius};
  options.rimFractions.clear();
  for (int step = 0; step <= kMappedRimSteps; ++step) {
    options.rimFractions.push_back(kMappedRimLow + (1.0 - kMappedRimLow) * step / kMappedRimSteps);
  }
  for (const MappedProfile& profile : mappedProfiles(target, lamp, options)) {
    tried.push_back({{profile.rimRadiusMm, profile.acrossAxis, profile.reversed}, evaluate(profile)});
  }
  // 2. Corrections: what the mapping ignores (the lamp's size, light between the facets and
  // off the flat rim) shows as the difference between the target and what the profile sends;
  // the best few mappings are done again against the target plus that difference (clamped at
  // 0), round after round, each round's profile kept when it is better.
  std::sort(tried.begin(), tried.end(), [](const Tried& a, const Tried& b) { return a.evaluation.rawErrorUsed < b.evaluation.rawErrorUsed; });
  for (std::size_t k = 0; k < std::min<std::size_t>(kMappedCorrected, tried.size()); ++k) {
    CGammaMatrix corrected = target;
    Evaluation last = tried[k].evaluation;
    for (int round = 0; round < kMappedCorrectionRounds; ++round) {
      if (!last.farField.sameGrid(target)) break;
      for (std::size_t c = 0; c < corrected.values.size(); ++c) {
        corrected.values[c] = std::max(0.0, corrected.values[c] + kMappedCorrectionGain * (target.values[c] - last.farField.values[c]));
      }
      std::optional<MappedProfile> profile = mappedProfile(corrected, lamp, borderRadius, tried[k].choice);
      if (!profile) break;
      last = evaluate(*profile);
    }
  }
  if (activityListener_) {
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - startTime).count();
    char line[256];
    std::snprintf(line, sizeof line, "mapped start: %zu profiles, best %.4g against the conic start's %.4g (%s), %.1f s",
                  evaluated, found.evaluation.rawErrorUsed, conicError, taken ? "taken" : "not taken", seconds);
    activityListener_(line);
  }
  return taken;
}

double Designer::elapsedSeconds() const {
  return secondsBefore_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - startTime_).count();
}

bool Designer::timeExhausted() const {
  const OptimizerSpec& spec = settings_.optimizer;
  if (spec.maxSeconds <= 0) return false;
  return elapsedSeconds() >= spec.maxSeconds;
}

bool Designer::budgetExhausted() const {
  const OptimizerSpec& spec = settings_.optimizer;
  if (evaluator_->evaluations() >= spec.maxEvaluations) return true;
  if (spec.maxRays > 0 && evaluator_->raysTraced() >= spec.maxRays) return true;
  return timeExhausted();
}

void Designer::checkTermination(bool clock) {
  if (finished_) return;
  const OptimizerSpec& spec = settings_.optimizer;
  if (current_.rawErrorUsed <= spec.toleranceAbsolute || current_.rawErrorUsed <= spec.toleranceRelative * initialError_) {
    finished_ = true;
    finishReason_ = "tolerance reached";
  } else if (evaluator_->evaluations() >= spec.maxEvaluations) {
    finished_ = true;
    finishReason_ = "evaluation budget spent";
  } else if (spec.maxRays > 0 && evaluator_->raysTraced() >= spec.maxRays) {
    finished_ = true;
    finishReason_ = "ray budget spent";
  } else if (clock && timeExhausted()) {
    finished_ = true;
    finishReason_ = "time budget spent";
  }
}

bool Designer::addVertices() {
  SurfaceWrapper& wrapper = *level_->wrapper;
  const std::vector<std::size_t>& exposed = wrapper.exposedVertices();
  if (exposed.size() >= wrapper.vertexCount()) return false;
  const OptimizerSpec& spec = settings_.optimizer;
  // The N worst exposed vertices by Status bring their m best-covering free neighbours.
  std::vector<std::size_t> order = rankByStatus(status_.size() == exposed.size() ? status_ : std::vector<double>(exposed.size(), 0.0));
  std::set<std::size_t> chosen;
  auto byCoverage = [&](std::vector<std::size_t> candidates, std::size_t count) {
    std::vector<std::pair<double, std::size_t>> ranked;
    for (std::size_t c : candidates) {
      if (!wrapper.isExposed(c) && !chosen.count(c)) ranked.emplace_back(-wrapper.coverageArea(c), c);
    }
    std::sort(ranked.begin(), ranked.end());
    for (std::size_t k = 0; k < std::min(count, ranked.size()); ++k) chosen.insert(ranked[k].second);
  };
  for (std::size_t r = 0; r < std::min<std::size_t>(static_cast<std::size_t>(spec.verticesAdded), order.size()); ++r) {
    byCoverage(wrapper.neighbours(exposed[order[r]]), static_cast<std::size_t>(spec.neighbours));
  }
  if (chosen.empty()) {
    // The worst vertices have no free neighbour left: take the best-covering free vertices.
    byCoverage(wrapper.freeVertices(), static_cast<std::size_t>(spec.verticesAdded * spec.neighbours));
  }
  if (chosen.empty()) return false;
  wrapper.exposeVertices(std::vector<std::size_t>(chosen.begin(), chosen.end()));
  keepInsideCase();
  // The Status measured before holds fewer vertices than are exposed now: a reader pairing
  // status[i] with exposedVertices[i] would misread it (the next pass measures it again).
  status_.clear();
  statusComplete_ = true;
  return true;
}

double Designer::initialSmoothingDeg() const {
  const OptimizerSpec& spec = settings_.optimizer;
  if (spec.smoothingDeg >= kSmoothingOffDeg) return spec.smoothingDeg;
  return spec.algorithm == OptimizerAlgorithm::Continuation ? kContinuationSmoothingDeg : 0.0;
}

bool Designer::reduceSmoothing() {
  const double sigma = evaluator_->smoothingDeg();
  if (sigma <= 0.0) return false;
  evaluator_->setSmoothing(sigma / 2.0 >= kSmoothingOffDeg ? sigma / 2.0 : 0.0);
  return true;
}

bool Designer::increaseResolution() {
  const Lattice& lattice = *level_->lattice;
  if (!canDouble(lattice, problem_.grid.maxNx, problem_.grid.maxNy)) return false;
  std::vector<double> heights = level_->wrapper->wrappedHeights();
  DoubledLattice doubled = doubleResolution(lattice, heights);
  // Akima can overshoot near the border: the new surface starts inside the case.
  for (double& h : doubled.heights) h = std::clamp(h, 0.0, problem_.caseHeightMm);
  // The new wrapper exposes the new vertices nearest to the old exposed ones.
  ParameterMap newMap(doubled.lattice, problem_.symmetry, Vec2(problem_.lamp.positionMm.x, problem_.lamp.positionMm.y));
  std::set<std::size_t> exposed;
  for (std::size_t vertex : level_->wrapper->exposedVertices()) {
    if (level_->map->kind() == SymmetryKind::Rotational) {
      double radius = level_->map->knotRadii()[vertex];
      const auto& knots = newMap.knotRadii();
      std::size_t nearest = 0;
      for (std::size_t k = 1; k < knots.size(); ++k) {
        if (std::abs(knots[k] - radius) < std::abs(knots[nearest] - radius)) nearest = k;
      }
      if (!knots.empty()) exposed.insert(nearest);
      continue;
    }
    for (std::size_t point : level_->map->members()[vertex]) {
      std::size_t index = doubled.lattice.nearestIndex(lattice.point(point));
      long parameter = newMap.parameterOfPoint(index);
      if (parameter >= 0) exposed.insert(static_cast<std::size_t>(parameter));
    }
  }
  // Continuation searches every vertex of a level at once (no progressive exposure).
  const bool continuation = settings_.optimizer.algorithm == OptimizerAlgorithm::Continuation;
  if (exposed.empty() || continuation) {
    for (std::size_t i = 0; i < newMap.parameterCount(); ++i) exposed.insert(i);
  }
  buildLevel(doubled.lattice, newMap.symmetrize(doubled.heights), std::vector<std::size_t>(exposed.begin(), exposed.end()));
  keepInsideCase();
  // Continuation starts its smoothing schedule again at every level; otherwise σ halves.
  if (continuation) {
    evaluator_->setSmoothing(initialSmoothingDeg());
  } else {
    reduceSmoothing();
  }
  return true;
}

// A pass cut by a stop request or the clock is not kept: the state stays at the last complete
// pass, so a resumed run redoes it exactly. (Evaluation and ray budgets are deterministic:
// a pass they cut is kept.)
bool Designer::dropCutPass(bool cut, std::uint64_t evaluationsBefore, std::uint64_t raysBefore) {
  if (!(stopRequested_ || (cut && timeExhausted()))) return false;
  // Its evaluations are not counted either: the counters are the kept passes'.
  evaluator_->setCounters(evaluationsBefore, raysBefore);
  // Its best surface is still what this run hands out (fast method: a least-squares pass
  // on a 32 × 64 lattice can be cut after a few Gauss–Newton steps that already gained).
  const bool kept = !passBestParameters_.empty() && passBestError_ < bestErrorUsed();
  if (kept) {
    cutBestError_ = passBestError_;
    cutBestNx_ = level_->lattice->nx();
    cutBestNy_ = level_->lattice->ny();
    level_->wrapper->setParameters(passBestParameters_);
    cutBestHeights_ = level_->wrapper->wrappedHeights();
  }
  level_->wrapper->setParameters(parameters_);
  if (!stopRequested_) {
    finished_ = true;
    // (Its best so far may be an earlier run's, restored, that this pass did not beat.)
    finishReason_ = cutBestBetter() ? "time budget spent (in a pass: its best so far is the design)" : "time budget spent";
  }
  return true;
}

void Designer::runPass() {
  if (scanPending_) {
    runScan();
    return;
  }
  const OptimizerSpec& spec = settings_.optimizer;
  const int pass = pass_ + 1;
  const std::uint64_t seed = passSeed(spec.seed, pass);
  Objective evaluate = objective();
  const std::uint64_t evaluationsBefore = evaluator_->evaluations(), raysBefore = evaluator_->raysTraced();
  // The evaluation budget is a cap: a pass whose Status ranking alone (one evaluation per
  // parameter, and the base again when traced) would reach it is not begun (Status is not cut
  // short; a budget of 3 000 ended at 3 002 when a pass began 3 short of it).
  const std::uint64_t statusEvaluations = parameters_.size() + (evaluator_->method() == SimulationMethod::Trace ? 1 : 0);
  if (evaluationsBefore + statusEvaluations >= spec.maxEvaluations) {
    finished_ = true;
    finishReason_ = "evaluation budget spent";
    return;
  }
  auto stopCheck = [this] { return stopRequested_.load() || budgetExhausted(); };
  passBestParameters_.clear();
  // Continuation under a clock: a pass (its Status ranking and its search) gets at most its
  // share of the time left, shared between its smoothing stage, the later ones and what follows
  // them (hops, scans), so that a slow first pass (a 64 × 64 lattice with bounces) does not
  // spend the run at σ = 5°. Its Levenberg–Marquardt search ends at the deadline.
  double deadline = std::numeric_limits<double>::infinity();
  if (spec.algorithm == OptimizerAlgorithm::Continuation && spec.maxSeconds > 0) {
    int stages = 1;  // σ = 0
    for (double sigma = evaluator_->smoothingDeg(); sigma > 0.0; sigma = sigma / 2.0 >= kSmoothingOffDeg ? sigma / 2.0 : 0.0) ++stages;
    const double now = elapsedSeconds();
    deadline = now + (spec.maxSeconds - now) / (stages + 1);
  }

  // Status of the exposed vertices at the current base.
  // Traced, the base is measured again with the displaced surfaces' seed and rays, so Δ_i holds
  // the displacement's effect and not the noise between two seeds.
  CGammaMatrix baseFarField = evaluator_->method() == SimulationMethod::Trace
                                  ? evaluate(parameters_, spec.raysStart, seed).farField
                                  : current_.farField;
  // Status ranks by the error the passes minimize: with smoothing, on smoothed far fields.
  BatchObjective evaluateMany = batchObjective();
  BatchObjective statusObjective = evaluateMany;
  if (evaluator_->smoothingDeg() > 0.0) {
    statusObjective = [evaluateMany](const std::vector<std::vector<double>>& points, std::uint64_t rays, std::uint64_t s) {
      std::vector<Evaluation> evaluations = evaluateMany(points, rays, s);
      for (Evaluation& evaluation : evaluations) evaluation.farField = std::move(evaluation.searchFarField);
      return evaluations;
    };
    baseFarField = evaluator_->smoothed(baseFarField);
  }
  // A traced continuation pass's search does not use the ranking (Designer::snapshot() holds it): under
  // a clock it gets at most a quarter of the pass's share, as it is 1 024 traced evaluations on
  // 32 × 64 (paper-A --two-stage --max-seconds 8 on one thread ran 62 s, its pass then dropped).
  double statusDeadline = std::numeric_limits<double>::infinity();
  if (spec.algorithm == OptimizerAlgorithm::Continuation && evaluator_->method() == SimulationMethod::Trace &&
      std::isfinite(deadline)) {
    const double now = elapsedSeconds();
    statusDeadline = now + 0.25 * (deadline - now);
  }
  // (Other runs rank every vertex as before: the paper's search orders its moves by it.)
  std::function<bool()> statusStop;
  if (std::isfinite(statusDeadline)) statusStop = [&] { return stopCheck() || elapsedSeconds() >= statusDeadline; };
  StatusResult status = computeStatus(statusObjective, parameters_, baseFarField, evaluator_->searchTarget(), spec.epsilonMm,
                                      problem_.caseHeightMm, spec.raysStart, seed, statusStop);
  status_ = status.status;
  statusComplete_ = status.complete;
  difference_ = status.difference;

  // One optimizer pass.
  std::vector<double> parameters;
  Evaluation evaluation;
  std::uint64_t family = 0;
  bool cut = false, expandStep = false;
  if (spec.algorithm == OptimizerAlgorithm::Paper) {
    BruteForceOptions options;
    options.stepMm = stepMm_;
    options.maxSteps = spec.maxSteps;
    options.familyBudget = spec.familyBudget;
    options.raysStart = spec.raysStart;
    options.raysGrowth = spec.raysGrowth;
    options.raysMax = spec.raysMax;
    options.commonRandomNumbers = spec.commonRandomNumbers;
    options.seed = seed;
    std::vector<int> kMax = kMaxFromStatus(status_, spec.maxSteps);
    PassResult result = bruteForcePass(evaluate, parameters_, kMax, options, stopCheck);
    // A base that moved to the family's edge on some axis asks for longer steps next pass.
    for (std::size_t j = 0; j < kMax.size() && j < result.parameters.size(); ++j) {
      if (std::abs(result.parameters[j] - parameters_[j]) >= (kMax[j] - 1e-9) * stepMm_) expandStep = true;
    }
    parameters = std::move(result.parameters);
    evaluation = std::move(result.evaluation);
    family = result.familySize;
    cut = result.stopped;
  } else {
    SearchOptions options;
    options.stepMm = stepMm_;
    options.rays = spec.raysStart;
    options.seed = seed;
    options.caseHeightMm = problem_.caseHeightMm;
    options.maxEvaluations = 40 * parameters_.size() + 40;
    if (spec.algorithm == OptimizerAlgorithm::Continuation) {
      // σ0 follows the smoothing: wide while the distributions are blurred, fine once plain.
      const double sigma = evaluator_->smoothingDeg();
      options.stepMm = sigma <= 0.0                 ? kContinuationPlainStep * spec.stepMm
                       : sigma == initialSmoothingDeg() ? kContinuationFirstStepPerDeg * sigma
                                                       : kContinuationStepPerDeg * sigma;
      options.maxEvaluations = kContinuationEvaluationsPerParameter * parameters_.size() + kContinuationEvaluationsBase;
    }
    SearchResult result;
    const bool fast = evaluator_->method() == SimulationMethod::Fast;
    if (spec.algorithm == OptimizerAlgorithm::Lm ||
        (spec.algorithm == OptimizerAlgorithm::Continuation && spec.fastLeastSquares && fast)) {
      // The fast method is deterministic and its far field continuous in the heights: one
      // Gauss–Newton step from n + 1 evaluations does what CMA-ES needs hundreds for. Traced
      // (lm only), every evaluation of a pass has the pass's seed (common random numbers) and the
      // differences step by the pass's step (step_mm, halved as passes stall), so that they see
      // more than the noise.
      LeastSquaresOptions least;
      least.upperMm = problem_.caseHeightMm;
      if (!fast) least.differenceMm = kTracedDifferencePerStep * stepMm_;
      // (Within the run's evaluation budget too, so that a batched Jacobian stops where a serial one would.)
      least.maxEvaluations = std::min<std::uint64_t>(
          options.maxEvaluations,
          spec.maxEvaluations > evaluator_->evaluations() ? spec.maxEvaluations - evaluator_->evaluations() : 0);
      least.rays = options.rays;
      least.seed = options.seed;
      result = levenbergMarquardt(
          evaluate, [this](const Evaluation& measured) { return evaluator_->residuals(measured); }, parameters_,
          least, [&] { return stopCheck() || elapsedSeconds() >= deadline; }, evaluateMany);
    } else {
      // (Traced continuation's CMA-ES ends at the pass's deadline too: before, it ran on to the
      // run's clock, and a pass the clock cuts is dropped, so a 20 s run returned its start.)
      result = runAlternative(spec.algorithm, evaluate, parameters_, options,
                              [&] { return stopCheck() || elapsedSeconds() >= deadline; });
    }
    parameters = std::move(result.parameters);
    evaluation = std::move(result.evaluation);
    family = result.evaluations;
    cut = result.stopped;
    // Ended by its share of the clock (not by a stop, a budget or the run's clock, which drop or
    // end it): the schedule it belongs to did not run its course.
    if (cut && std::isfinite(deadline) && !stopCheck() && !timeExhausted() && elapsedSeconds() >= deadline) {
      roundCutShort_ = true;
    }
  }
  lastFamilySize_ = family;
  if (dropCutPass(cut, evaluationsBefore, raysBefore)) return;

  // Traced, the pass's result and the base it is judged against are compared at one accuracy:
  // Error_2 of a noisy estimate reads high at few rays, more than its bar says (coarse paper-A's
  // start 289–309 at 10 000 rays, 274 at 2.56 M), so a paper pass measured at rays.max against a
  // base measured at rays.start (the first, and after every vertex addition or doubling) counted
  // the bias as a gain and doubled its step, and a pass whose filter ended at rays.start lost
  // against a base at rays.max (helper-68). The one measured with fewer rays is measured again
  // at the other's count (one evaluation), when the budgets and the clock afford it: a run at
  // its end keeps to them (helper-70: a pass the evaluation budget cut ended 2 past it).
  if (evaluation.rays > 0 && current_.rays > 0 && evaluation.rays != current_.rays) {
    const std::uint64_t rays = std::max(evaluation.rays, current_.rays);
    bool affordable = !stopCheck() && !timeExhausted() && evaluator_->evaluations() < spec.maxEvaluations &&
                      (spec.maxRays == 0 || evaluator_->raysTraced() + rays <= spec.maxRays);
    if (affordable && spec.maxSeconds > 0 && evaluator_->raysTraced() > 0) {
      // The run's rays per second so far (the fast stage's time in it: an underestimate).
      const double now = elapsedSeconds();
      const double seconds = static_cast<double>(rays) * now / static_cast<double>(evaluator_->raysTraced());
      affordable = now + seconds <= spec.maxSeconds;
    }
    if (affordable) {
      const std::uint64_t compareSeed = passSeed(spec.seed, pass) ^ 2;
      if (current_.rays < rays) {
        current_ = evaluate(parameters_, rays, compareSeed);
      } else {
        evaluation = evaluate(parameters, rays, compareSeed);
      }
    }
  }

  // Keep the pass when it lowers the optimized error (Error_used, smoothed while σ > 0); judge
  // the improvement against the noise.
  const double old = current_.errorUsed, oldBar = current_.bar;
  bool improved = false;
  if (evaluation.errorUsed < old) {
    improved = old - evaluation.errorUsed > std::max(oldBar + evaluation.bar, kMinimumGain * old);
    parameters_ = std::move(parameters);
    current_ = std::move(evaluation);
  }
  level_->wrapper->setParameters(parameters_);
  pass_ = pass;
  ++passesAtLevel_;
  std::string event = improved ? "improved" : "no improvement";
  if (improved && expandStep && stepMm_ < kMaxExpansion * spec.stepMm) {
    stepMm_ = std::min(2.0 * stepMm_, kMaxExpansion * spec.stepMm);
    event = "step doubled";
  }
  // A pass the evaluation or ray budget ended is kept (the clock's are dropped): say so, as its
  // search did not run its course (`--max-evaluations 10` logged its pass as "no improvement"
  // after 10 of 225 evaluations).
  if (cut && (evaluator_->evaluations() >= spec.maxEvaluations ||
              (spec.maxRays > 0 && evaluator_->raysTraced() >= spec.maxRays))) {
    event += " (cut by the budget)";
  }
  checkTermination(false);

  const bool continuation = spec.algorithm == OptimizerAlgorithm::Continuation;
  if (!finished_ && continuation && evaluator_->smoothingDeg() > 0.0) {
    // Continuation: every pass under smoothing is one stage of the schedule σ, σ/2, … , 0.
    reduceSmoothing();
    event = "smoothing halved";
    passesAtLevel_ = 0;
    current_ = evaluate(parameters_, spec.raysStart, passSeed(spec.seed, pass) ^ 1);
    checkTermination(false);
  } else if (!finished_ && (!improved || passesAtLevel_ >= spec.maxPassesPerLevel || hopping_)) {
    // (A hop's schedule ends after its first plain pass: hops are for finding basins.)
    if (!continuation && !improved && stepMm_ > spec.stepMm / std::pow(2.0, kStepHalvings) * 1.5) {
      stepMm_ *= 0.5;
      event = "step halved";
    } else {
      stepMm_ = spec.stepMm;
      passesAtLevel_ = 0;
      bool changed = false;
      if (addVertices()) {
        event = "vertices added";
        changed = true;
      } else {
        DesignLevel& level = levels_.back();
        level.exposedVertices = level_->wrapper->exposedVertices();
        if (increaseResolution()) {
          event = "resolution doubled";
          changed = true;
          levels_.push_back({level_->lattice->nx(), level_->lattice->ny(), {}, 0, 0, 0});
        } else if (reduceSmoothing()) {
          event = "smoothing halved";
          changed = true;
        } else if (continuation && planScan()) {
          // Continuation at the finest lattice, fast method, few parameters: the next pass
          // scans the best design's heights one and two at a time (runScan).
          event = "scan next";
        } else if (continuation && hop(pass)) {
          // Continuation at the finest lattice, fast method: the next schedule starts near the
          // best design (basin hopping), until a budget or the tolerance ends the run.
          event = hopEvent_;
          changed = true;
        } else if (continuation && roundGained()) {
          // Continuation at the finest lattice otherwise: a schedule that still gained starts
          // again from its result (another basin may open under the blur); one that gained
          // nothing ends it.
          evaluator_->setSmoothing(initialSmoothingDeg());
          event = "schedule restarted";
          changed = true;
        } else {
          finished_ = true;
          // (Continuation exposes every vertex: "no vertex left to add", the paper's words, said
          // nothing of why it ended.)
          finishReason_ = !continuation ? "no vertex left to add at the finest lattice" : roundCutShort_ ? kCutShortReason : kConvergedReason;
        }
      }
      if (changed) {
        // The wrapped surface changed as the data grew: measure the new base.
        current_ = evaluate(parameters_, spec.raysStart, passSeed(spec.seed, pass) ^ 1);
        roundStartError_ = current_.rawErrorUsed;
        roundCutShort_ = false;
        roundStartBar_ = current_.rawBar;
        checkTermination(false);
      }
    }
  }
  recordPass(family, event);
}

void Designer::recordPass(std::uint64_t family, const std::string& event) {
  // A pass done whole supersedes a cut one's best (restored from the checkpoint of a run the
  // clock cut there): the resumed run then ends where the uninterrupted one does, whose design
  // never held that surface (a pass hands on its survivors' mean, not its best candidate).
  cutBestHeights_.clear();
  checkTermination();  // the clock, after the changes the uninterrupted run makes too
  DesignLevel& level = levels_.back();
  level.exposedVertices = level_->wrapper->exposedVertices();
  ++level.passes;
  level.errorUsed = current_.rawErrorUsed;
  level.bar = current_.rawBar;
  double seconds = secondsBefore_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - startTime_).count();
  recordBest();
  history_.push_back({pass_, level_->lattice->nx(), level_->lattice->ny(), parameters_.size(), current_.rawErrorUsed,
                      current_.rawBar, stepMm_, evaluator_->smoothingDeg(), family, evaluator_->evaluations(),
                      evaluator_->raysTraced(), seconds, event});
}

bool Designer::step() {
  if (settings_.threads <= 0) return stepInArena();
  bool more = false;
  runInThreadArena(settings_.threads, [&] { more = stepInArena(); });
  return more;
}

bool Designer::stepInArena() {
  if (finished_) return false;
  if (!initialized_) {
    initialize();
  } else if (timeExhausted()) {
    // Resumed with its clock already spent: it ends at once with what the checkpoint holds.
    // (Running a cut stage again until its first poll of the clock would hand out whatever its
    // parallel starts reached first: a design that changed from one resume to the next.)
    finished_ = true;
    if (!cutBestBetter()) {
      finishReason_ = "time budget spent";
    } else {
      finishReason_ = conicPending_ ? cutConicReason()
                                    : "time budget spent (in a pass: its best so far is the design)";
    }
  } else if (evaluator_->evaluations() >= settings_.optimizer.maxEvaluations ||
             (settings_.optimizer.maxRays > 0 && evaluator_->raysTraced() >= settings_.optimizer.maxRays)) {
    // Resumed with its evaluation or ray budget already spent: it ends at once, as it ended.
    checkTermination(false);
  } else if (conicPending_) {
    runConicStart();  // cut by the clock or a stop in an earlier run
    if (stopRequested_ && !finished_) {
      finished_ = true;
      finishReason_ = "stopped";
    }
  } else {
    runPass();
    if (stopRequested_ && !finished_) {
      finished_ = true;
      finishReason_ = "stopped";
    }
  }
  // (Also when stopped: a stop in the first step, the conic start, left no checkpoint to resume.)
  writeCheckpoint();
  publish();
  if (listener_) listener_(snapshot());
  return !finished_;
}

void Designer::run() {
  running_ = true;
  while (!finished_) {
    {
      std::unique_lock<std::mutex> lock(pauseMutex_);
      pauseCondition_.wait(lock, [this] { return !paused_ || stopRequested_; });
    }
    if (stopRequested_) {
      finished_ = true;
      finishReason_ = "stopped";
      break;
    }
    step();
  }
  running_ = false;
  publish();
}

void Designer::start() {
  if (worker_.joinable()) return;
  worker_ = std::thread([this] {
    try {
      run();
    } catch (...) {
      // Handed to wait(): a failed evaluation must not terminate the process.
      failure_ = std::current_exception();
      finished_ = true;
      finishReason_ = "failed";
      running_ = false;
      publish();
    }
  });
}

// The flags the worker waits on change under pauseMutex_, then the wait is woken: set outside
// it, a flag could change between the worker's check and its sleep, which then slept through
// the notification (a lost wake-up: a resumed run stayed parked, a paused one stopped and
// destroyed hung in ~Designer; helper-66 found it reading the code beside ThreadSanitizer).
void Designer::pause() {
  {
    std::lock_guard<std::mutex> flag(pauseMutex_);
    paused_ = true;
  }
  std::lock_guard<std::mutex> lock(snapshotMutex_);
  if (snapshot_.state == DesignSnapshot::State::Running) snapshot_.state = DesignSnapshot::State::Paused;
}

void Designer::resume() {
  {
    std::lock_guard<std::mutex> flag(pauseMutex_);
    paused_ = false;
  }
  pauseCondition_.notify_all();
  std::lock_guard<std::mutex> lock(snapshotMutex_);
  if (snapshot_.state == DesignSnapshot::State::Paused) snapshot_.state = DesignSnapshot::State::Running;
}

void Designer::stop() {
  {
    std::lock_guard<std::mutex> flag(pauseMutex_);
    stopRequested_ = true;
  }
  pauseCondition_.notify_all();
}

void Designer::wait() {
  if (worker_.joinable()) worker_.join();
  if (failure_) {
    std::exception_ptr failure = failure_;
    failure_ = nullptr;
    std::rethrow_exception(failure);
  }
}

bool Designer::finished() const {
  std::lock_guard<std::mutex> lock(snapshotMutex_);
  return snapshot_.state == DesignSnapshot::State::Finished;
}

void Designer::publish() {
  DesignSnapshot snapshot;
  snapshot.state = finished_ ? DesignSnapshot::State::Finished
                             : (paused_ ? DesignSnapshot::State::Paused
                                        : (running_ ? DesignSnapshot::State::Running : DesignSnapshot::State::Idle));
  snapshot.finishReason = finishReason_;
  if (level_) {
    snapshot.nx = level_->lattice->nx();
    snapshot.ny = level_->lattice->ny();
    snapshot.heights = level_->wrapper->wrappedHeights();
    snapshot.exposedVertices = level_->wrapper->exposedVertices();
    for (std::size_t v = 0; v < level_->wrapper->vertexCount(); ++v) {
      if (!level_->wrapper->isExposed(v)) snapshot.freeVertices.push_back(v);
    }
  }
  snapshot.status = status_;
  snapshot.statusComplete = statusComplete_;
  snapshot.difference = difference_;
  snapshot.farField = current_.farField;
  snapshot.errorUsed = current_.rawErrorUsed;
  snapshot.bar = current_.rawBar;
  snapshot.searchError = current_.errorUsed;
  snapshot.searchBar = current_.bar;
  snapshot.smoothingDeg = evaluator_->smoothingDeg();
  snapshot.initialError = initialError_;
  snapshot.initialBar = initialBar_;
  snapshot.stepMm = stepMm_;
  snapshot.pass = pass_;
  snapshot.familySize = lastFamilySize_;
  // A cut conic start's evaluations are not in the counters (nor the checkpoint), but this run made them.
  snapshot.evaluations = evaluator_->evaluations() + cutConicEvaluations_;
  snapshot.rays = evaluator_->raysTraced() + cutConicRays_;
  snapshot.seconds = secondsBefore_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - startTime_).count();
  snapshot.history = history_;
  snapshot.levels = levels_;
  std::lock_guard<std::mutex> lock(snapshotMutex_);
  snapshot_ = std::move(snapshot);
}

DesignSnapshot Designer::snapshot() const {
  std::lock_guard<std::mutex> lock(snapshotMutex_);
  return snapshot_;
}

void Designer::recordBest() {
  if (chainsStarted_ && (chainBestParameters_[chain_].empty() || current_.rawErrorUsed < chainBestError_[chain_])) {
    if (chainBestParameters_[chain_].empty() || current_.rawErrorUsed < (1.0 - kMinimumGain) * chainBestError_[chain_]) {
      hopsSinceBest_[chain_] = 0;
    }
    chainBestError_[chain_] = current_.rawErrorUsed;
    chainBestParameters_[chain_] = parameters_;
  }
  if (!bestHeights_.empty() && current_.rawErrorUsed >= bestErrorUsed_) return;
  bestErrorUsed_ = current_.rawErrorUsed;
  bestNx_ = level_->lattice->nx();
  bestNy_ = level_->lattice->ny();
  bestHeights_ = level_->wrapper->wrappedHeights();
  bestParameters_ = parameters_;
}

std::vector<double> Designer::searchBase() const {
  if (chainsStarted_ && chainBestParameters_[chain_].size() == parameters_.size()) return chainBestParameters_[chain_];
  return bestOnThisLevel() ? bestParameters_ : parameters_;
}

bool Designer::bestOnThisLevel() const {
  return bestNx_ == level_->lattice->nx() && bestNy_ == level_->lattice->ny() && bestParameters_.size() == parameters_.size();
}

bool Designer::neighbours(std::size_t a, std::size_t b) const {
  // Lattice offsets are integers: a distance of at most √2 (below 1.5, above the next, 2) is
  // one cell at most along each axis; a rotational profile's knots: a knot and its two neighbours.
  return latticeDistance(a, b) < 1.5;
}

double Designer::latticeDistance(std::size_t a, std::size_t b) const {
  const std::vector<std::size_t> exposed = level_->wrapper->exposedVertices();
  const auto& members = level_->map->members();
  const int nx = level_->lattice->nx();
  auto points = [&](std::size_t i) { return exposed[i] < members.size() ? &members[exposed[i]] : nullptr; };
  const std::vector<std::size_t>* pa = points(a);
  const std::vector<std::size_t>* pb = points(b);
  // A rotational profile's knots: their index distance (knots about one lattice spacing apart).
  if (!pa || !pb || pa->empty() || pb->empty()) return std::abs(static_cast<double>(a) - static_cast<double>(b));
  double nearest = std::numeric_limits<double>::infinity();
  for (std::size_t p : *pa) {
    for (std::size_t q : *pb) {
      const double dx = static_cast<double>(p % nx) - static_cast<double>(q % nx);
      const double dy = static_cast<double>(p / nx) - static_cast<double>(q / nx);
      nearest = std::min(nearest, std::hypot(dx, dy));
    }
  }
  return nearest;
}

bool Designer::roundGained() const {
  return roundStartError_ - current_.rawErrorUsed > std::max(roundStartBar_ + current_.rawBar, kMinimumGain * roundStartError_);
}

bool Designer::planScan() {
  const OptimizerSpec& spec = settings_.optimizer;
  if (!(spec.scanMm > 0.0) || evaluator_->method() != SimulationMethod::Fast || parameters_.size() > kScanMaxParameters) {
    return false;
  }
  recordBest();  // this pass's result may be the best
  // A scan that found nothing is not repeated until the best design has moved.
  const double base = chainsStarted_ ? chainBestError_[chain_] : bestErrorUsed_;
  if (scannedError_[chain_] > 0.0 && !(base < (1.0 - kMinimumGain) * scannedError_[chain_])) return false;
  scanPending_ = true;
  return true;
}

void Designer::runScan() {
  const OptimizerSpec& spec = settings_.optimizer;
  const int pass = pass_ + 1;
  const std::uint64_t evaluationsBefore = evaluator_->evaluations(), raysBefore = evaluator_->raysTraced();
  passBestParameters_.clear();
  Objective evaluate = objective();
  BatchObjective evaluateMany = batchObjective();
  const std::vector<double> base = searchBase();
  const double top = problem_.caseHeightMm;
  // The moves: each height to every grid value in [0, case height], then each pair of
  // neighbouring vertices (lattice points within one cell) offset together by ±1, ±2, … grid
  // steps up to scan_mm, alike (a + a) and opposite (a − a), clamped into the case. (The whole
  // square of pair offsets costs 12 times as many evaluations, time the hops then lack: 8 of 15
  // free-form 4 × 8 runs reached their target in 20 s with it, 13 of 15 with these.)
  struct Move {
    std::size_t a, b;  // b == a: one height
    double va, vb;     // mm: the new heights
  };
  std::vector<Move> moves;
  const int values = static_cast<int>(std::floor(top / kScanStepMm + 1e-9));
  for (std::size_t a = 0; a < base.size(); ++a) {
    for (int k = 0; k <= values; ++k) moves.push_back({a, a, k * kScanStepMm, k * kScanStepMm});
  }
  const int offsets = static_cast<int>(std::floor(spec.scanMm / kScanStepMm + 1e-9));
  for (std::size_t a = 0; a < base.size(); ++a) {
    for (std::size_t b = a + 1; b < base.size(); ++b) {
      if (!neighbours(a, b)) continue;
      for (int i = -offsets; i <= offsets; ++i) {
        if (i == 0) continue;
        const double d = i * kScanStepMm;
        for (double sign : {1.0, -1.0}) {
          moves.push_back({a, b, std::clamp(base[a] + d, 0.0, top), std::clamp(base[b] + sign * d, 0.0, top)});
        }
      }
    }
  }
  const std::uint64_t seed = passSeed(spec.seed, pass);
  Evaluation baseEvaluation = evaluateMany({base}, spec.raysStart, seed).front();
  Evaluation bestEvaluation = baseEvaluation;
  std::vector<double> bestPoint = base;
  std::size_t bestMove = moves.size();
  bool cut = false;
  for (std::size_t start = 0, end = 0; start < moves.size(); start = end) {
    if (stopRequested_ || budgetExhausted()) {
      cut = true;
      break;
    }
    // (Within the evaluation budget: a scan never passes it.)
    end = std::min({moves.size(), start + kScanBatch,
                    start + static_cast<std::size_t>(spec.maxEvaluations - evaluator_->evaluations())});
    std::vector<std::vector<double>> points;
    for (std::size_t m = start; m < end; ++m) {
      std::vector<double> point = base;
      point[moves[m].a] = moves[m].va;
      point[moves[m].b] = moves[m].vb;
      points.push_back(std::move(point));
    }
    std::vector<Evaluation> evaluations = evaluateMany(points, spec.raysStart, seed);
    for (std::size_t m = start; m < end; ++m) {
      if (evaluations[m - start].errorUsed < bestEvaluation.errorUsed) {
        bestEvaluation = std::move(evaluations[m - start]);
        bestPoint = std::move(points[m - start]);
        bestMove = m;
      }
    }
  }
  lastFamilySize_ = evaluator_->evaluations() - evaluationsBefore;
  // Cut by the clock or a stop, it is not kept (a resumed run scans again); cut by an evaluation
  // or ray budget, its best move so far is (and the budget ends the run).
  if (dropCutPass(cut, evaluationsBefore, raysBefore)) return;
  scanPending_ = false;
  pass_ = pass;
  ++passesAtLevel_;
  std::string event;
  if (bestMove < moves.size() &&
      baseEvaluation.errorUsed - bestEvaluation.errorUsed > kMinimumGain * baseEvaluation.errorUsed) {
    // The plain passes go on from the move (one, as after a hop), then the next scan.
    const Move& move = moves[bestMove];
    char text[160];
    const std::vector<std::size_t> exposed = level_->wrapper->exposedVertices();  // named as the snapshot names them
    if (move.a == move.b) {
      std::snprintf(text, sizeof text, "scan: vertex %zu %.1f -> %.1f mm", exposed[move.a], base[move.a], move.va);
    } else {
      std::snprintf(text, sizeof text, "scan: vertices %zu, %zu %+.1f, %+.1f mm", exposed[move.a], exposed[move.b],
                    move.va - base[move.a], move.vb - base[move.b]);
    }
    event = text;
    parameters_ = std::move(bestPoint);
    current_ = std::move(bestEvaluation);
    level_->wrapper->setParameters(parameters_);
    hopping_ = true;
  } else {
    // Nothing better one or two heights away: a hop (when on) from the best design.
    scannedError_[chain_] = baseEvaluation.errorUsed;
    level_->wrapper->setParameters(parameters_);
    event = "scan: nothing better";
    if (!cut && hop(pass)) {
      event += "; " + hopEvent_;
      current_ = evaluate(parameters_, spec.raysStart, passSeed(spec.seed, pass) ^ 1);
      roundStartError_ = current_.rawErrorUsed;
      roundCutShort_ = false;
      roundStartBar_ = current_.rawBar;
    } else if (!cut && roundGained()) {
      // Hops off: as after a round without a scan, a round that still gained starts its
      // schedule again from its result (it used to end the run here).
      evaluator_->setSmoothing(initialSmoothingDeg());
      event += "; schedule restarted";
      current_ = evaluate(parameters_, spec.raysStart, passSeed(spec.seed, pass) ^ 1);
      roundStartError_ = current_.rawErrorUsed;
      roundCutShort_ = false;
      roundStartBar_ = current_.rawBar;
    } else if (!cut) {
      finished_ = true;
      finishReason_ = roundCutShort_ ? kCutShortReason : kConvergedReason;
    }
  }
  checkTermination(false);
  recordPass(lastFamilySize_, event);
}

bool Designer::hop(int pass) {
  const OptimizerSpec& spec = settings_.optimizer;
  if (!(spec.hopMm > 0.0) || evaluator_->method() != SimulationMethod::Fast) return false;
  recordBest();  // this pass's result may be the best
  if (conicUsed_ && parameters_.size() <= kScanMaxParameters) {
    if (!chainsStarted_) {
      // The first hop after a conic start is a second start: the start shape on this lattice
      // under the schedule from kHopSmoothingDeg; from then on the hops alternate between the
      // two chains, each from its own best (a conic start can lead a free-form target into a
      // basin its hops do not leave; measured in the README).
      const bool bestHere = bestOnThisLevel();
      chainBestParameters_[0] = bestHere ? bestParameters_ : parameters_;
      chainBestError_[0] = bestHere ? bestErrorUsed_ : current_.rawErrorUsed;
      chainsStarted_ = true;
      chain_ = 1;
      fromStartShape(0.0, pass, "second start (the start shape)");
      return true;
    }
    chain_ = 1 - chain_;
    // A second chain whose best has not gained for restart_hops of its hops restarts: the start
    // shape, every parameter moved by kRestartMm × a normal deviate (on free-form 4 × 8 targets
    // the hops of a stuck chain rarely leave its basin; measured in the README).
    if (chain_ == 1 && spec.restartHops > 0 && ++hopsSinceBest_[1] > spec.restartHops) {
      chainBestParameters_[1].clear();
      chainBestError_[1] = 0.0;
      scannedError_[1] = 0.0;
      hopsSinceBest_[1] = 0;
      fromStartShape(kRestartMm, pass, "restart (chain 1)");
      return true;
    }
  }
  // From the best (of this chain) when it lies on this lattice with these exposed vertices, else from here.
  std::vector<double> base = searchBase();
  Rng random(passSeed(spec.seed, pass), 0x686f70);  // "hop"
  // Local moves: a design that is right but for one region (measured on free-form 4 × 8
  // targets: the corner row 7 mm off, the rest within 0.3 mm) loses what is right under a move
  // of every parameter; moving a neighbourhood keeps it.
  const std::size_t centre =
      std::min(base.size() - 1, static_cast<std::size_t>(random.uniform() * static_cast<double>(base.size())));
  if (base.size() > kScanMaxParameters) {
    // Fine levels: one smooth bump instead, hop_mm × a normal deviate at the centre, a Gaussian
    // in lattice units of a random width of ½, ¼ or ⅛ of the lattice's extent. Why (measured on
    // the 64 × 64 circle's smooth targets): a 3 × 3 neighbourhood there is a saw-tooth of
    // 2.5 mm-wide facets, and every such hop ended worse than the design it left, which
    // differed from the target smoothly (12–25 mm too high across the whole profile).
    const double amplitude = spec.hopMm * random.normal();
    const int scale = 1 + std::min(2, static_cast<int>(random.uniform() * 3.0));
    const double extent = std::max(level_->lattice->nx(), level_->lattice->ny());
    const double width = extent / static_cast<double>(1 << scale);
    for (std::size_t i = 0; i < base.size(); ++i) {
      const double d = latticeDistance(i, centre) / width;
      base[i] += amplitude * std::exp(-0.5 * d * d);
    }
  } else {
    for (std::size_t i = 0; i < base.size(); ++i) {
      const bool near = neighbours(i, centre);
      // A deviate drawn for every parameter, so the stream does not depend on the centre.
      const double deviate = random.normal();
      if (near) base[i] += spec.hopMm * deviate;
    }
  }
  for (double& value : base) value = std::clamp(value, 0.0, problem_.caseHeightMm);
  parameters_ = std::move(base);
  level_->wrapper->setParameters(parameters_);
  evaluator_->setSmoothing(parameters_.size() > kScanMaxParameters ? kFineHopSmoothingDeg : kHopSmoothingDeg);
  hopping_ = true;
  hopEvent_ = chainsStarted_ ? "hop (chain " + std::to_string(chain_) + ")" : "hop";
  return true;
}

void Designer::fromStartShape(double sigmaMm, int pass, const std::string& event) {
  std::vector<std::string> warnings;
  const ReflectorSurface start =
      surfaceFromShape(problem_, problem_.start, {level_->lattice->nx(), level_->lattice->ny()}, warnings);
  const std::vector<double> startParameters = level_->map->parametersFromHeights(start.heights());
  const std::vector<std::size_t> exposed = level_->wrapper->exposedVertices();
  Rng random(passSeed(settings_.optimizer.seed, pass), 0x72657374);  // "rest"
  for (std::size_t i = 0; i < parameters_.size(); ++i) {
    const double offset = sigmaMm > 0.0 ? sigmaMm * random.normal() : 0.0;
    parameters_[i] = std::clamp(startParameters[exposed[i]] + offset, 0.0, problem_.caseHeightMm);
  }
  level_->wrapper->setParameters(parameters_);
  evaluator_->setSmoothing(kHopSmoothingDeg);
  hopping_ = true;
  hopEvent_ = event;
}

bool Designer::cutBestBetter() const {
  return !cutBestHeights_.empty() && (bestHeights_.empty() || cutBestError_ < bestErrorUsed_);
}

double Designer::bestErrorUsed() const { return cutBestBetter() ? cutBestError_ : bestErrorUsed_; }

std::string Designer::cutConicReason() const {
  // (Its finals run whole whatever the tolerance, so that a fast run's result does not depend
  // on how many run at once: one a thread. A best already within the tolerance is said.)
  const OptimizerSpec& spec = settings_.optimizer;
  const bool within = cutBestError_ <= std::max(spec.toleranceAbsolute, spec.toleranceRelative * initialError_);
  return within ? "time budget spent (in the conic start: its best so far is the design, within the tolerance)"
                : "time budget spent (in the conic start: its best so far is the design)";
}

std::string Designer::designSource() const {
  if (cutBestBetter()) {
    // (A Ctrl-C's cut said "the clock cut" too.)
    const std::string by = stopRequested_ ? "a stop" : "the clock";
    return conicPending_ ? "the conic start " + by + " cut" : "a pass " + by + " cut";
  }
  return bestHeights_.empty() ? "the start" : "the best entry of the history";
}

Lattice Designer::lattice() const {
  if (cutBestBetter()) return problem_.lattice(cutBestNx_, cutBestNy_);
  if (!bestHeights_.empty()) return problem_.lattice(bestNx_, bestNy_);
  if (!level_ && settings_.startLattice) return *settings_.startLattice;
  if (!level_) return problem_.lattice(startLatticeSize(problem_).nx, startLatticeSize(problem_).ny);
  return *level_->lattice;
}

std::vector<double> Designer::heights() const {
  if (cutBestBetter()) return cutBestHeights_;
  if (!bestHeights_.empty()) return bestHeights_;
  if (!level_ && settings_.startLattice) {
    ParameterMap map(*settings_.startLattice, problem_.symmetry, Vec2(problem_.lamp.positionMm.x, problem_.lamp.positionMm.y));
    return map.symmetrizeWithin(settings_.startHeights, 0.0, problem_.caseHeightMm);
  }
  if (!level_) {
    // Stopped before the first evaluation: the start shape is the best so far.
    std::vector<std::string> warnings;
    ReflectorSurface start = surfaceFromShape(problem_, problem_.start, startLatticeSize(problem_), warnings);
    ParameterMap map(start.lattice(), problem_.symmetry, Vec2(problem_.lamp.positionMm.x, problem_.lamp.positionMm.y));
    return map.symmetrizeWithin(start.heights(), 0.0, problem_.caseHeightMm);
  }
  return level_->wrapper->wrappedHeights();
}

// ---- checkpoint -------------------------------------------------------------------------

namespace {
nlohmann::json historyJson(const DesignHistoryEntry& entry) {
  return {{"pass", entry.pass},          {"nx", entry.nx},         {"ny", entry.ny},
          {"exposed", entry.exposed},    {"error_used", entry.errorUsed}, {"bar", entry.bar},
          {"step_mm", entry.stepMm},     {"smoothing_deg", entry.smoothingDeg},
          {"family_size", entry.familySize}, {"evaluations", entry.evaluations},
          {"rays", entry.rays},          {"seconds", entry.seconds}, {"event", entry.event}};
}
constexpr long long kMaxCheckpointPasses = 1000000000;

DesignHistoryEntry historyFromJson(const CheckpointReader& read, const nlohmann::json& j, const std::string& key) {
  DesignHistoryEntry entry;
  entry.pass = static_cast<int>(read.integer(j, key + ".pass", 0, kMaxCheckpointPasses));
  entry.nx = static_cast<int>(read.integer(j, key + ".nx", 1, 1024));
  entry.ny = static_cast<int>(read.integer(j, key + ".ny", 1, 1024));
  entry.exposed = read.count(j, key + ".exposed");
  entry.errorUsed = read.number(j, key + ".error_used", 0.0);
  entry.bar = read.number(j, key + ".bar", 0.0);
  entry.stepMm = read.number(j, key + ".step_mm", 0.0);
  entry.smoothingDeg = read.number(j, key + ".smoothing_deg", 0.0);
  entry.familySize = read.count(j, key + ".family_size");
  entry.evaluations = read.count(j, key + ".evaluations");
  entry.rays = read.count(j, key + ".rays");
  entry.seconds = read.seconds(j, key + ".seconds");
  entry.event = read.text(j, key + ".event");
  return entry;
}
// A history counts what its run had done at each pass: its evaluations and rays never fall from
// entry to entry nor pass the run's totals (rays: unless not recorded). A damaged history was
// restored as it stood.
void checkHistoryCounts(const CheckpointReader& read, const std::vector<DesignHistoryEntry>& history, const std::string& key,
                        std::uint64_t evaluations, std::optional<std::uint64_t> rays) {
  for (std::size_t i = 0; i < history.size(); ++i) {
    const DesignHistoryEntry& entry = history[i];
    const std::string at = key + "[" + std::to_string(i) + "]";
    auto fewer = [&](const char* name, std::uint64_t value, std::uint64_t before) {
      if (i > 0 && value < before) {
        throw read.error(at + "." + name, "is " + std::to_string(value) + ", fewer than the entry before's " +
                                              std::to_string(before) + " (the counts never fall)");
      }
    };
    fewer("evaluations", entry.evaluations, i > 0 ? history[i - 1].evaluations : 0);
    fewer("rays", entry.rays, i > 0 ? history[i - 1].rays : 0);
    if (entry.evaluations > evaluations) {
      throw read.error(at + ".evaluations", "is " + std::to_string(entry.evaluations) + ", more than the run's " +
                                                std::to_string(evaluations));
    }
    if (rays && entry.rays > *rays) {
      throw read.error(at + ".rays", "is " + std::to_string(entry.rays) + ", more than the run's " + std::to_string(*rays));
    }
  }
}
}  // namespace

namespace {

// A checkpoint's format and problem: one of another version or another problem (of the same
// name: another digest) is refused before any of its other keys is read.
void checkCheckpointOf(const nlohmann::json& j, const Problem& problem, const CheckpointReader& read, const std::string& source) {
  if (!j.is_object()) throw errorInFile(source, "is not a reflector design checkpoint (not a JSON object)");
  const std::string format = read.text(j, "format");
  if (format.rfind("reflector design checkpoint ", 0) == 0 && format != "reflector design checkpoint 2") {
    throw read.error("format", quoteForMessage(format) + " was written by another version of reflector (this one reads version 2)");
  }
  if (format != "reflector design checkpoint 2") throw read.error("format", "is not a reflector design checkpoint");
  const std::string problemName = read.text(j, "problem");
  if (problemName != problem.name) {
    throw read.error("problem", "belongs to problem " + quoteForMessage(problemName) + ", not '" + problem.name + "'");
  }
  // The same file (budgets aside): another problem of the same name would mix two runs' histories.
  if (read.text(j, "problem_digest") != problem.digest) {
    throw read.error("problem_digest", "belongs to another version of problem '" + problem.name +
                                           "' (the file's content differs; only the optimizer's budgets may change between a run and its resume)");
  }
  // The files it refers to (a target, a lamp's distribution, a start shape): their content may
  // change under the same names. (Checkpoints written before the key existed are not checked.)
  if (read.has(j, "inputs_digest") && read.text(j, "inputs_digest") != problem.inputsDigest) {
    // Which ones, when the checkpoint has each file's digest (all of them when it cannot tell).
    const nlohmann::json* each =
        read.has(j, "input_digests") && j.at("input_digests").is_object() ? &j.at("input_digests") : nullptr;
    std::string changed, all;
    for (const ProblemInput& input : problem.inputs) {
      const std::string named = input.key + " " + quoteForMessage(input.written);
      all += (all.empty() ? "" : ", ") + named;
      const bool same = each && each->contains(input.key) && each->at(input.key) == input.digest;
      if (!same) changed += (changed.empty() ? "" : ", ") + named;
    }
    const std::string which = changed.empty() ? all : changed;
    throw read.error("inputs_digest", "a file the problem refers to changed since the run this checkpoint continues" +
                                          (which.empty() ? std::string() : " (" + which + ")") +
                                          ": its history holds errors against the old content; put the file back or start "
                                          "the run again without --resume");
  }
  // The mesh its heights were searched on (the problem's grid.tessellation; checkpoints from
  // before it existed have no key, and their cells were split as the paper's).
  const std::string split = checkpointTessellation(problem);
  const std::string written = read.has(j, "tessellation") ? read.text(j, "tessellation") : std::string("paper");
  if (written != split) {
    throw read.error("tessellation", (read.has(j, "tessellation") ? "is " + quoteForMessage(written)
                                                                  : std::string("is missing (a checkpoint from before cells could be mirrored)")) +
                                         ", but this problem's cells are split '" + split +
                                         "' (grid.tessellation): its heights were searched on another mesh; start the run again without "
                                         "--resume");
  }
}

}  // namespace

void writeCheckpointInputs(nlohmann::json& j, const Problem& problem) {
  j["inputs_digest"] = problem.inputsDigest;
  j["input_digests"] = nlohmann::json::object();
  for (const ProblemInput& input : problem.inputs) j["input_digests"][input.key] = input.digest;
}

namespace {

nlohmann::json conicRunJson(const ConicStartRun& run) {
  return {{"parameters", run.parameters}, {"closed", run.closed},           {"value", run.value},
          {"plain", run.plain},           {"evaluations", run.evaluations}, {"rays", run.rays}};
}

nlohmann::json conicPointsJson(const std::vector<ConicStartGridPoint>& points) {
  nlohmann::json out = nlohmann::json::array();
  for (const ConicStartGridPoint& point : points) out.push_back({{"value", point.value}, {"parameters", point.parameters}});
  return out;
}

}  // namespace

nlohmann::json conicStateJson(const ConicStartState& state) {
  auto runs = [](const std::vector<ConicStartRun>& list) {
    nlohmann::json out = nlohmann::json::array();
    for (const ConicStartRun& run : list) out.push_back(conicRunJson(run));
    return out;
  };
  return {{"grid",
           {{"done", state.gridDone},
            {"size", state.gridSize},
            {"best", conicPointsJson(state.gridBest)},
            {"evaluations", state.gridEvaluations},
            {"rays", state.gridRays}}},
          {"heats", runs(state.heats)},
          {"finals", runs(state.finals)},
          {"closed_grid",
           {{"done", state.closedGridDone},
            {"best", conicPointsJson(state.closedGridBest)},
            {"evaluations", state.closedGridEvaluations},
            {"rays", state.closedGridRays}}},
          {"closed_runs", runs(state.closedRuns)}};
}

ConicStartState readConicState(const CheckpointReader& read, const nlohmann::json& j, SymmetryKind symmetry, double caseHeightMm,
                               bool traced) {
  // Bounded by the designer's conic start (ConicStartOptions' defaults): a hand-edited list
  // longer than the runs it has, or parameters of another family, would index past them; values
  // no run writes are refused as the rest of a checkpoint's are (helper-85: parameters of 1e300
  // won on their recorded error, counts of 2^64 - 1 wrapped the budget).
  const ConicStartOptions limits;
  ConicStartState state;
  const double parameterBound = 100.0 * caseHeightMm;
  auto parameters = [&](const nlohmann::json& holder, const std::string& key, bool closed) {
    std::vector<double> values = read.numbers(holder, key);
    const std::size_t expected = biconicParameterCount(symmetry, closed);
    if (values.size() != expected) {
      throw read.error(key, "holds " + std::to_string(values.size()) + " values where a" + (closed ? " closed" : "n open") +
                                " biconic under this symmetry has " + std::to_string(expected));
    }
    for (std::size_t k = 0; k < values.size(); ++k) {
      if (std::abs(values[k]) > parameterBound) {
        char text[160];
        std::snprintf(text, sizeof text, "is %g, beyond any biconic a conic start searches (at most 100 case heights, %g)", values[k],
                      parameterBound);
        throw read.error(key + "[" + std::to_string(k) + "]", text);
      }
    }
    return values;
  };
  // A run's or phase's evaluations and rays: no conic start makes 10^12 evaluations or traces
  // 10^15 rays in one (and their sums stay far from wrapping); the fast method traces none.
  auto evaluationsAt = [&](const nlohmann::json& holder, const std::string& key) {
    return static_cast<std::uint64_t>(read.integer(holder, key, 0, 1000000000000LL));
  };
  auto raysAt = [&](const nlohmann::json& holder, const std::string& key) {
    const std::uint64_t rays = static_cast<std::uint64_t>(read.integer(holder, key, 0, 1000000000000000LL));
    if (!traced && rays > 0) throw read.error(key, "must be 0: the fast method traces no rays");
    return rays;
  };
  // The objects of the array at key, at most `most` (`what` they are), each with its own key.
  auto objects = [&](const nlohmann::json& holder, const std::string& key, std::size_t most, const char* what) {
    const nlohmann::json& list = read.at(holder, key);
    if (!list.is_array()) throw read.error(key, "must be an array");
    if (list.size() > most) {
      throw read.error(key, "holds " + std::to_string(list.size()) + " " + what + ", more than the " + std::to_string(most) +
                                " the conic start keeps");
    }
    std::vector<std::pair<std::string, const nlohmann::json*>> out;
    for (std::size_t k = 0; k < list.size(); ++k) {
      std::string at = key + "[" + std::to_string(k) + "]";
      if (!list[k].is_object()) throw read.error(at, "must be an object");
      out.emplace_back(std::move(at), &list[k]);
    }
    return out;
  };
  auto points = [&](const nlohmann::json& holder, const std::string& key, bool closed, std::size_t most) {
    std::vector<ConicStartGridPoint> out;
    for (const auto& [at, point] : objects(holder, key, most, "points")) {
      out.push_back({read.number(*point, at + ".value", 0.0), parameters(*point, at + ".parameters", closed)});
    }
    return out;
  };
  auto runs = [&](const std::string& key, std::size_t most, bool closed) {
    std::vector<ConicStartRun> out;
    for (const auto& [at, entry] : objects(j, key, most, "runs")) {
      ConicStartRun run;
      run.closed = read.flag(*entry, at + ".closed");
      if (run.closed != closed) throw read.error(at + ".closed", closed ? "must be true here" : "must be false here");
      run.parameters = parameters(*entry, at + ".parameters", run.closed);
      run.value = read.number(*entry, at + ".value", 0.0);
      run.plain = read.flag(*entry, at + ".plain");
      run.evaluations = evaluationsAt(*entry, at + ".evaluations");
      run.rays = raysAt(*entry, at + ".rays");
      out.push_back(std::move(run));
    }
    return out;
  };
  const nlohmann::json& grid = read.at(j, "conic_state.grid");
  state.gridDone = read.flag(grid, "conic_state.grid.done");
  state.gridSize = static_cast<std::size_t>(read.integer(grid, "conic_state.grid.size", 0, symmetry == SymmetryKind::Rotational ? 60 : 900));
  state.gridBest = points(grid, "conic_state.grid.best", false, static_cast<std::size_t>(std::max(1, limits.gridSeeds)));
  state.gridEvaluations = evaluationsAt(grid, "conic_state.grid.evaluations");
  state.gridRays = raysAt(grid, "conic_state.grid.rays");
  state.heats = runs("conic_state.heats", static_cast<std::size_t>(std::max(1, limits.starts)), false);
  // (Finals are heats run on; closed runs closed biconics.)
  state.finals = runs("conic_state.finals", static_cast<std::size_t>(std::max(1, limits.finalists)), false);
  const nlohmann::json& closedGrid = read.at(j, "conic_state.closed_grid");
  state.closedGridDone = read.flag(closedGrid, "conic_state.closed_grid.done");
  state.closedGridBest = points(closedGrid, "conic_state.closed_grid.best", true, static_cast<std::size_t>(std::max(0, limits.closedRuns)));
  state.closedGridEvaluations = evaluationsAt(closedGrid, "conic_state.closed_grid.evaluations");
  state.closedGridRays = raysAt(closedGrid, "conic_state.closed_grid.rays");
  state.closedRuns = runs("conic_state.closed_runs", static_cast<std::size_t>(std::max(0, limits.closedRuns)), true);
  if (state.gridDone && (state.gridBest.empty() || state.gridSize < state.gridBest.size())) {
    throw read.error("conic_state.grid", "is done but keeps " + std::to_string(state.gridBest.size()) + " of its " +
                                             std::to_string(state.gridSize) + " points");
  }
  if (!state.gridDone && (!state.heats.empty() || !state.finals.empty() || state.closedGridDone || !state.closedRuns.empty())) {
    throw read.error("conic_state.grid.done", "is false, but later phases are recorded");
  }
  if (!state.finals.empty() && state.heats.empty()) throw read.error("conic_state.finals", "are recorded without the heats");
  if (!state.closedRuns.empty() && !state.closedGridDone) throw read.error("conic_state.closed_runs", "are recorded without the closed grid");
  // (A closed grid done with no heats or finals is one an evaluation budget cut: the heats and
  // finals break when it cannot give each two evaluations, and the closed grid ends at once.)
  return state;
}

nlohmann::json Designer::checkpoint() const {
  nlohmann::json j;
  j["format"] = "reflector design checkpoint 2";
  j["problem"] = problem_.name;
  j["problem_digest"] = problem_.digest;
  writeCheckpointInputs(j, problem_);
  j["tessellation"] = checkpointTessellation(problem_);
  j["method"] = settings_.method == SimulationMethod::Fast ? "fast" : "trace";
  j["algorithm"] = optimizerAlgorithmName(settings_.optimizer.algorithm);
  j["initialized"] = initialized_;
  // A stopped run can be resumed: its checkpoint says where it was, not that it ended.
  const bool stopped = finished_ && finishReason_ == "stopped";
  j["finished"] = finished_ && !stopped;
  j["finish_reason"] = stopped ? std::string() : finishReason_;
  if (level_) {
    j["nx"] = level_->lattice->nx();
    j["ny"] = level_->lattice->ny();
    j["surface_heights"] = level_->wrapper->surfaceHeights();
    j["exposed"] = level_->wrapper->exposedVertices();
  }
  j["parameters"] = parameters_;
  j["best"] = {{"nx", bestNx_},
               {"ny", bestNy_},
               {"heights", bestHeights_},
               {"error_used", bestErrorUsed_},
               {"parameters", bestParameters_}};
  // The best surface of a pass or conic start the clock cut (a finished run's design when it
  // beats the best kept: resumed, the run hands out the same design).
  j["cut_best"] = {{"nx", cutBestNx_},
                   {"ny", cutBestNy_},
                   {"heights", cutBestHeights_},
                   {"error_used", cutBestError_},
                   {"conic_evaluations", cutConicEvaluations_},
                   {"conic_rays", cutConicRays_}};
  j["hopping"] = hopping_;
  j["scan_pending"] = scanPending_;
  j["scanned_error"] = {scannedError_[0], scannedError_[1]};
  j["conic_used"] = conicUsed_;
  j["chains"] = {{"started", chainsStarted_},
                 {"current", chain_},
                 {"hops_since_best", {hopsSinceBest_[0], hopsSinceBest_[1]}},
                 {"best_error", {chainBestError_[0], chainBestError_[1]}},
                 {"best_parameters", {chainBestParameters_[0], chainBestParameters_[1]}}};
  j["error_used"] = current_.errorUsed;
  j["bar"] = current_.bar;
  j["raw_error_used"] = current_.rawErrorUsed;
  j["raw_bar"] = current_.rawBar;
  j["rays_used"] = current_.rays;  // its accuracy, which the next pass's comparison reads
  j["smoothing_deg"] = evaluator_->smoothingDeg();
  j["far_field"] = current_.farField.values;
  j["initial_error"] = initialError_;
  j["round_start_error"] = roundStartError_;
  j["round_start_bar"] = roundStartBar_;
  j["round_cut_short"] = roundCutShort_;
  // The clock it ran under (0: none): a run that ended cut short by its shares, resumed under
  // the same clock, ends as it ended.
  j["max_seconds"] = settings_.optimizer.maxSeconds;
  j["conic_pending"] = conicPending_ || conicCheckpointing_;
  if ((conicPending_ || conicCheckpointing_) && !conicState_.empty()) j["conic_state"] = conicStateJson(conicState_);
  if (conicCheckpointing_) {
    // Written while the conic start runs: as its cut would leave the run (runConicStart).
    j["smoothing_deg"] = initialSmoothingDeg();
  }
  j["initial_bar"] = initialBar_;
  j["step_mm"] = stepMm_;
  j["pass"] = pass_;
  j["passes_at_level"] = passesAtLevel_;
  j["evaluations"] = conicCheckpointing_ ? conicEvaluationsBefore_ : evaluator_->evaluations();
  j["rays"] = conicCheckpointing_ ? conicRaysBefore_ : evaluator_->raysTraced();
  j["seconds"] = secondsBefore_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - startTime_).count();
  j["history"] = nlohmann::json::array();
  for (const auto& entry : history_) j["history"].push_back(historyJson(entry));
  j["levels"] = nlohmann::json::array();
  for (const auto& level : levels_) {
    j["levels"].push_back({{"nx", level.nx}, {"ny", level.ny}, {"exposed", level.exposedVertices}, {"passes", level.passes},
                           {"error_used", level.errorUsed}, {"bar", level.bar}});
  }
  if (fastStage_) j["fast_stage"] = fastStageRecordJson(*fastStage_);
  return j;
}

nlohmann::json fastStageRecordJson(const FastStageRecord& f) {
  return {{"nx", f.nx},
          {"ny", f.ny},
          {"heights", f.heights},
          {"finish_reason", f.finishReason},
          {"passes", f.passes},
          {"evaluations", f.evaluations},
          {"wall_seconds", f.wallSeconds},
          {"initial_fast_error", f.initialFastError},
          {"final_fast_error", f.finalFastError},
          {"search_seconds", f.searchSeconds},
          {"history", [&] {
             nlohmann::json history = nlohmann::json::array();
             for (const auto& entry : f.history) history.push_back(historyJson(entry));
             return history;
           }()}};
}

void checkCheckpointProblem(const nlohmann::json& checkpoint, const Problem& problem, const std::string& source) {
  const CheckpointReader read(source);
  try {
    checkCheckpointOf(checkpoint, problem, read, source);
  } catch (const nlohmann::json::exception& e) {
    throw errorInFile(source, std::string("malformed checkpoint: ") + e.what());
  }
}

std::optional<FastStageRecord> Designer::fastStageIn(const nlohmann::json& j, const Problem& problem, const std::string& source) {
  const CheckpointReader read(source);
  try {
    checkCheckpointOf(j, problem, read, source);
    if (!read.has(j, "fast_stage")) return std::nullopt;
    const nlohmann::json& f = read.at(j, "fast_stage");
    FastStageRecord record;
    record.nx = static_cast<int>(read.integer(f, "fast_stage.nx", 1, 1024));
    record.ny = static_cast<int>(read.integer(f, "fast_stage.ny", 1, 1024));
    record.heights = read.numbers(f, "fast_stage.heights");
    const std::size_t points = problem.lattice(record.nx, record.ny).pointCount();
    if (record.heights.size() != points) {
      throw read.error("fast_stage.heights", "holds " + std::to_string(record.heights.size()) + " heights for a " +
                                                 std::to_string(record.nx) + " x " + std::to_string(record.ny) + " lattice of " +
                                                 std::to_string(points) + " point(s)");
    }
    for (double h : record.heights) {
      if (!(h >= 0.0 && h <= problem.caseHeightMm)) {
        throw read.error("fast_stage.heights", "holds a height outside the case [0, " + std::to_string(problem.caseHeightMm) + "] mm");
      }
    }
    record.finishReason = read.text(f, "fast_stage.finish_reason");
    record.passes = static_cast<int>(read.integer(f, "fast_stage.passes", 0, kMaxCheckpointPasses));
    record.evaluations = read.count(f, "fast_stage.evaluations");
    record.wallSeconds = read.seconds(f, "fast_stage.wall_seconds");
    record.initialFastError = read.number(f, "fast_stage.initial_fast_error", 0.0);
    record.finalFastError = read.number(f, "fast_stage.final_fast_error", 0.0);
    record.searchSeconds = read.seconds(f, "fast_stage.search_seconds");
    if (read.has(f, "history")) {
      const nlohmann::json& history = read.at(f, "fast_stage.history");
      if (!history.is_array()) throw read.error("fast_stage.history", "must be an array");
      for (std::size_t k = 0; k < history.size(); ++k) {
        record.history.push_back(historyFromJson(read, history[k], "fast_stage.history[" + std::to_string(k) + "]"));
      }
      checkHistoryCounts(read, record.history, "fast_stage.history", record.evaluations, std::nullopt);
    }
    return record;
  } catch (const nlohmann::json::exception& e) {
    throw errorInFile(source, std::string("malformed checkpoint: ") + e.what());
  }
}

void Designer::restore(const nlohmann::json& j, const std::string& source) {
  const CheckpointReader read(source);
  try {
    // The same problem, then the same method: a fast run resuming a traced one would mix two runs' histories.
    checkCheckpointOf(j, problem_, read, source);
    const std::string method = read.text(j, "method");
    const std::string thisMethod = settings_.method == SimulationMethod::Fast ? "fast" : "trace";
    if (method != thisMethod) {
      throw read.error("method", "was written by a " + quoteForMessage(method) + " run, not a '" + thisMethod + "' one");
    }
    const std::string algorithm = read.text(j, "algorithm");
    if (algorithm != optimizerAlgorithmName(settings_.optimizer.algorithm)) {
      throw read.error("algorithm", "was written by optimizer " + quoteForMessage(algorithm));
    }
    // The lattices a checkpoint names are the problem's border's, at most 1024 a side (the
    // problem's own limit on max_nx, max_ny).
    auto side = [&](const nlohmann::json& object, const std::string& key) {
      return static_cast<int>(read.integer(object, key, 1, 1024));
    };
    initialized_ = read.flag(j, "initialized");
    finished_ = read.flag(j, "finished");
    finishReason_ = read.text(j, "finish_reason");
    // A run cut short by the clock's shares ended with time left on its clock: under the same
    // clock (or a shorter one) it ends at once, as it ended (each resume added a pass); under a
    // longer one, or none, it goes on. (A checkpoint without max_seconds goes on.)
    auto longerClock = [&] {
      if (!j.contains("max_seconds")) return true;
      const double before = read.number(j, "max_seconds", 0.0), now = settings_.optimizer.maxSeconds;
      return before > 0 && (now <= 0 || now > before);
    };
    if (finishReason_.rfind("time budget spent", 0) == 0 || (finishReason_ == kCutShortReason && longerClock()) ||
        finishReason_ == "stopped" || finishReason_ == "evaluation budget spent" || finishReason_ == "ray budget spent") {
      // Continue: the budgets are checked again with this run's settings (a run that ended on
      // its evaluation budget, resumed with a larger one, read "evaluation budget spent" at
      // 201 of 2000 evaluations and did nothing).
      finished_ = false;
      finishReason_.clear();
    }
    if (initialized_) {
      const int nx = side(j, "nx"), ny = side(j, "ny");
      Lattice lattice = problem_.lattice(nx, ny);
      std::vector<double> surface = read.heights(j, "surface_heights", problem_.caseHeightMm);
      if (surface.size() != lattice.pointCount()) {
        throw read.error("surface_heights", "holds " + std::to_string(surface.size()) + " heights for a " + std::to_string(nx) +
                                                " x " + std::to_string(ny) + " lattice of " +
                                                std::to_string(lattice.pointCount()) + " point(s)");
      }
      const std::vector<std::size_t> exposed = read.indices(j, "exposed");
      const std::size_t parameterCount =
          ParameterMap(lattice, problem_.symmetry, Vec2(problem_.lamp.positionMm.x, problem_.lamp.positionMm.y)).parameterCount();
      for (std::size_t index : exposed) {
        if (index >= parameterCount) {
          throw read.error("exposed", "names vertex " + std::to_string(index) + " of a lattice with " +
                                          std::to_string(parameterCount) + " vertices under the problem's symmetry");
        }
      }
      buildLevel(lattice, surface, exposed);
      parameters_ = read.heights(j, "parameters", problem_.caseHeightMm);
      if (parameters_.size() != level_->wrapper->exposedVertices().size()) {
        throw read.error("parameters", "holds " + std::to_string(parameters_.size()) + " values for " +
                                           std::to_string(level_->wrapper->exposedVertices().size()) + " exposed vertices");
      }
      level_->wrapper->setParameters(parameters_);
    }
    // Heights of a lattice the checkpoint names: empty, or one per point of the problem's border's nx × ny lattice.
    auto checkHeights = [&](const std::string& key, int nx, int ny, const std::vector<double>& heights) {
      if (heights.empty()) return;
      if (heights.size() != problem_.lattice(nx, ny).pointCount()) {
        throw read.error(key + ".heights", "holds " + std::to_string(heights.size()) + " heights for a " + std::to_string(nx) +
                                               " x " + std::to_string(ny) + " lattice");
      }
    };
    const nlohmann::json& best = read.at(j, "best");
    bestHeights_ = read.heights(best, "best.heights", problem_.caseHeightMm);
    bestNx_ = bestHeights_.empty() ? static_cast<int>(read.integer(best, "best.nx", 0, 1024)) : side(best, "best.nx");
    bestNy_ = bestHeights_.empty() ? static_cast<int>(read.integer(best, "best.ny", 0, 1024)) : side(best, "best.ny");
    bestErrorUsed_ = read.number(best, "best.error_used", 0.0);
    bestParameters_ =
        read.has(best, "parameters") ? read.heights(best, "best.parameters", problem_.caseHeightMm) : std::vector<double>{};
    checkHeights("best", bestNx_, bestNy_, bestHeights_);
    cutBestHeights_.clear();
    cutBestNx_ = cutBestNy_ = 0;
    cutBestError_ = 0.0;
    cutConicEvaluations_ = cutConicRays_ = 0;
    if (read.has(j, "cut_best")) {
      const nlohmann::json& cut = read.at(j, "cut_best");
      cutBestHeights_ = read.heights(cut, "cut_best.heights", problem_.caseHeightMm);
      cutBestNx_ = cutBestHeights_.empty() ? static_cast<int>(read.integer(cut, "cut_best.nx", 0, 1024)) : side(cut, "cut_best.nx");
      cutBestNy_ = cutBestHeights_.empty() ? static_cast<int>(read.integer(cut, "cut_best.ny", 0, 1024)) : side(cut, "cut_best.ny");
      cutBestError_ = read.number(cut, "cut_best.error_used", 0.0);
      cutConicEvaluations_ = read.count(cut, "cut_best.conic_evaluations");
      cutConicRays_ = read.count(cut, "cut_best.conic_rays");
      checkHeights("cut_best", cutBestNx_, cutBestNy_, cutBestHeights_);
    }
    hopping_ = read.has(j, "hopping") && read.flag(j, "hopping");
    scanPending_ = read.has(j, "scan_pending") && read.flag(j, "scan_pending");
    const std::vector<double> scanned = read.has(j, "scanned_error") ? read.numbers(j, "scanned_error") : std::vector<double>{0.0, 0.0};
    if (scanned.size() != 2) throw read.error("scanned_error", "must hold two values");
    scannedError_ = {scanned[0], scanned[1]};
    conicUsed_ = read.has(j, "conic_used") && read.flag(j, "conic_used");
    if (read.has(j, "chains")) {
      const nlohmann::json& chains = read.at(j, "chains");
      chainsStarted_ = read.flag(chains, "chains.started");
      chain_ = static_cast<int>(read.integer(chains, "chains.current", 0, 1));
      const std::vector<double> errors = read.numbers(chains, "chains.best_error");
      if (errors.size() != 2) throw read.error("chains.best_error", "must hold two values");
      const nlohmann::json& parameters = read.at(chains, "chains.best_parameters");
      if (!parameters.is_array() || parameters.size() != 2) throw read.error("chains.best_parameters", "must hold two arrays");
      chainBestError_ = {errors[0], errors[1]};
      for (std::size_t c = 0; c < 2; ++c) {
        const std::string key = "chains.best_parameters[" + std::to_string(c) + "]";
        if (!parameters[c].is_array()) throw read.error(key, "must be an array of numbers");
        chainBestParameters_[c].clear();
        for (std::size_t i = 0; i < parameters[c].size(); ++i) {
          const std::string element = key + "[" + std::to_string(i) + "]";
          const nlohmann::json holder = {{element.substr(element.rfind('.') + 1), parameters[c][i]}};
          chainBestParameters_[c].push_back(read.number(holder, element));
        }
        read.checkInCase(chainBestParameters_[c], key, problem_.caseHeightMm);
      }
      hopsSinceBest_ = {0, 0};
      if (read.has(chains, "hops_since_best")) {
        const std::vector<double> hops = read.numbers(chains, "chains.hops_since_best", 0.0);
        if (hops.size() != 2) throw read.error("chains.hops_since_best", "must hold two values");
        hopsSinceBest_ = {static_cast<int>(std::min(hops[0], 1e9)), static_cast<int>(std::min(hops[1], 1e9))};
      }
    }
    current_ = Evaluation{};
    current_.errorUsed = read.number(j, "error_used", 0.0);
    current_.bar = read.number(j, "bar", 0.0);
    current_.rawErrorUsed = read.number(j, "raw_error_used", 0.0);
    current_.rawBar = read.number(j, "raw_bar", 0.0);
    // (Absent from checkpoints before 2026-12-25: 0, and the next pass compares as it then did.)
    current_.rays = read.has(j, "rays_used") ? read.count(j, "rays_used") : 0;
    evaluator_->setSmoothing(read.number(j, "smoothing_deg", 0.0));
    current_.farField = evaluator_->target();
    current_.farField.values = read.numbers(j, "far_field", 0.0);  // (candela: -1e9 was carried on; helper-72)
    if (current_.farField.values.size() != evaluator_->target().values.size()) {
      throw read.error("far_field", "holds " + std::to_string(current_.farField.values.size()) + " values for a target grid of " +
                                        std::to_string(evaluator_->target().values.size()));
    }
    initialError_ = read.number(j, "initial_error", 0.0);
    roundStartError_ = read.has(j, "round_start_error") ? read.number(j, "round_start_error", 0.0) : initialError_;
    roundStartBar_ = read.has(j, "round_start_bar") ? read.number(j, "round_start_bar", 0.0) : 0.0;
    roundCutShort_ = read.has(j, "round_cut_short") && read.flag(j, "round_cut_short");
    conicPending_ = read.has(j, "conic_pending") && read.flag(j, "conic_pending");
    conicState_ = conicPending_ && read.has(j, "conic_state")
                      ? readConicState(read, read.at(j, "conic_state"), problem_.symmetry, problem_.caseHeightMm,
                                       settings_.method == SimulationMethod::Trace)
                      : ConicStartState{};
    initialBar_ = read.number(j, "initial_bar", 0.0);
    stepMm_ = read.number(j, "step_mm");
    if (stepMm_ <= 0.0) throw read.error("step_mm", "must be > 0");
    // (At most 10^9 passes: a count a run could reach, with room to count on.)
    pass_ = static_cast<int>(read.integer(j, "pass", 0, kMaxCheckpointPasses));
    passesAtLevel_ = static_cast<int>(read.integer(j, "passes_at_level", 0, kMaxCheckpointPasses));
    const std::uint64_t evaluations = read.count(j, "evaluations"), rays = read.count(j, "rays");
    // Every traced evaluation traces at least 2 rays (the fast method none).
    if (settings_.method == SimulationMethod::Trace && rays < evaluations) {
      throw read.error("rays", "is " + std::to_string(rays) + ", fewer than the " + std::to_string(evaluations) +
                                   " evaluations of a traced run (each traces at least 2)");
    }
    evaluator_->setCounters(evaluations, rays);
    secondsBefore_ = read.seconds(j, "seconds");
    startTime_ = std::chrono::steady_clock::now();
    const nlohmann::json& history = read.at(j, "history");
    if (!history.is_array()) throw read.error("history", "must be an array");
    if (initialized_ && history.empty()) throw read.error("history", "is empty, but the run was initialized (its first entry is the start's)");
    history_.clear();
    for (std::size_t i = 0; i < history.size(); ++i) history_.push_back(historyFromJson(read, history[i], "history[" + std::to_string(i) + "]"));
    checkHistoryCounts(read, history_, "history", evaluations, rays);
    const nlohmann::json& levels = read.at(j, "levels");
    if (!levels.is_array()) throw read.error("levels", "must be an array");
    if (initialized_ && levels.empty()) throw read.error("levels", "is empty, but the run was initialized (it holds its first level)");
    levels_.clear();
    for (std::size_t i = 0; i < levels.size(); ++i) {
      const std::string key = "levels[" + std::to_string(i) + "]";
      const nlohmann::json& level = levels[i];
      const int levelNx = side(level, key + ".nx"), levelNy = side(level, key + ".ny");
      const std::vector<std::size_t> levelExposed = read.indices(level, key + ".exposed");
      const std::size_t levelParameters = ParameterMap(problem_.lattice(levelNx, levelNy), problem_.symmetry,
                                                       Vec2(problem_.lamp.positionMm.x, problem_.lamp.positionMm.y))
                                              .parameterCount();
      for (std::size_t index : levelExposed) {
        if (index >= levelParameters) {
          throw read.error(key + ".exposed", "names vertex " + std::to_string(index) + " of a lattice with " +
                                                 std::to_string(levelParameters) + " vertices under the problem's symmetry");
        }
      }
      levels_.push_back({levelNx, levelNy, levelExposed,
                         static_cast<int>(read.integer(level, key + ".passes", 0, kMaxCheckpointPasses)),
                         read.number(level, key + ".error_used", 0.0), read.number(level, key + ".bar", 0.0)});
    }
    fastStage_ = fastStageIn(j, problem_, source);
  } catch (const nlohmann::json::exception& e) {
    throw errorInFile(source, std::string("malformed checkpoint: ") + e.what());
  } catch (const std::out_of_range& e) {
    throw errorInFile(source, std::string("malformed checkpoint: ") + e.what());
  }
  publish();
}

void Designer::writeCheckpoint() const {
  if (settings_.checkpointWriter) {
    settings_.checkpointWriter(checkpoint());
    return;
  }
  if (settings_.checkpointPath.empty()) return;
  writeFileAtomic(settings_.checkpointPath, checkpoint().dump(1));
}

}  // namespace reflector
