#include "app/design_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <ctime>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <unistd.h>

#include "core/error.h"
#include "core/file_io.h"
#include "core/rng.h"
#include "geometry/slope_limit.h"
#include "optimize/checkpoint_reader.h"
#include "simulation/optical_set.h"

namespace reflector {

namespace {
std::atomic<int> gStopSignal{0};
std::atomic<long long> gFirstSignalNs{0};
// Within this of the first, a signal is the same request delivered twice (GNU timeout sends
// its signal to the command and to its process group: one SIGTERM arrived twice).
constexpr long long kSecondSignalAfterNs = 500'000'000;
long long monotonicNs() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);  // (async-signal-safe)
  return static_cast<long long>(now.tv_sec) * 1'000'000'000LL + now.tv_nsec;
}
std::atomic<bool> gHoldForcedExit{false};  // the outputs are being renamed into place
extern "C" void onStopSignal(int signal) {
  const long long now = monotonicNs();
  // The first request's time before its signal (a different signal may interrupt this handler):
  // the first signal number is kept.
  long long unset = 0;
  gFirstSignalNs.compare_exchange_strong(unset, now);
  int none = 0;
  if (gStopSignal.compare_exchange_strong(none, signal)) return;
  if (now - gFirstSignalNs >= kSecondSignalAfterNs && !gHoldForcedExit) {
    // A second request: out now (only async-signal-safe calls here).
    constexpr char message[] = "\nreflector: interrupted again: stopping without writing the results\n";
    [[maybe_unused]] const auto written = ::write(2, message, sizeof message - 1);
    std::_Exit(128 + signal);
  }
}
}  // namespace

StopSignalGuard::StopSignalGuard() {
  gStopSignal = 0;
  gFirstSignalNs = 0;
  previousInt_ = std::signal(SIGINT, onStopSignal);
  previousTerm_ = std::signal(SIGTERM, onStopSignal);
}

StopSignalGuard::~StopSignalGuard() {
  std::signal(SIGINT, previousInt_);
  std::signal(SIGTERM, previousTerm_);
}

ForcedExitHold::ForcedExitHold() { gHoldForcedExit = true; }
ForcedExitHold::~ForcedExitHold() { gHoldForcedExit = false; }

bool stopSignalReceived() { return gStopSignal != 0; }
int stopSignalNumber() { return gStopSignal; }

namespace {
EvaluatorOptions evaluatorOptionsFor(const Problem& problem, SimulationMethod method, int threads) {
  EvaluatorOptions options;
  options.method = method;
  options.maxBounces = problem.simulation.maxBounces;
  options.batches = std::max(2, problem.simulation.batches);
  options.threads = threads;
  options.fast = fastOptionsFromProblem(problem);
  if (threads > 0) options.fast.threads = threads;  // (one evaluation at a time here, outside a designer's arena)
  options.maxSlopeDeg = problem.maxSlopeDeg;
  options.symmetry = problem.symmetry;
  options.symmetryAxis = Vec2(problem.lamp.positionMm.x, problem.lamp.positionMm.y);
  return options;
}

}  // namespace

void runDesignerToEnd(Designer& designer) {
  // Run on the worker; a signal only sets a flag, this watcher turns it into a stop request.
  designer.start();
  while (!designer.finished()) {
    if (gStopSignal != 0) designer.stop();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  designer.wait();
}

ReflectorSurface measuredStartSurface(const Problem& problem, std::vector<std::string>* warnings) {
  std::vector<std::string> ignored;
  ReflectorSurface start = surfaceFromShape(problem, problem.start, startLatticeSize(problem), warnings ? *warnings : ignored);
  const ParameterMap map(start.lattice(), problem.symmetry, Vec2(problem.lamp.positionMm.x, problem.lamp.positionMm.y));
  std::vector<double> heights = map.symmetrizeWithin(start.heights(), 0.0, problem.caseHeightMm);
  if (warnings) {
    double moved = 0.0;
    for (std::size_t i = 0; i < heights.size(); ++i) moved = std::max(moved, std::abs(heights[i] - start.heights()[i]));
    if (moved > kSymmetrizedNoteMm) warnings->push_back(symmetrizedShapeWarning(map, moved));
  }
  if (problem.maxSlopeDeg > 0.0) heights = limitSlopes(start, std::move(heights), problem.maxSlopeDeg, slopeSymmetry(map, start.lattice()));
  start.setHeights(heights);
  return start;
}

DesignMeasurement measureDesign(const Problem& problem, const CGammaMatrix& target, const Designer& designer,
                                const DesignSettings& settings) {
  const OptimizerSpec& spec = settings.optimizer;
  Lattice lattice = designer.lattice();
  std::vector<double> heights = designer.heights();
  for (double& h : heights) h = std::clamp(h, 0.0, problem.caseHeightMm);
  Evaluator measure(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm,
                    evaluatorOptionsFor(problem, settings.method, settings.threads));
  // (Within the seeds simulate --seed takes, [0, 2^63): report.json's final_seed repeats the
  // measurements; helper-84: optimizer.seed 2^63 - 808 gave one it refused.)
  const std::uint64_t finalSeed = (spec.seed + 1000003) & (~0ull >> 1);
  bool keptStart = false, tracedMoved = true;
  std::string source = designer.designSource();
  if (settings.startLattice && settings.startHeights.size() == settings.startLattice->pointCount()) {
    // A two-stage run: its traced stage searched with simulation.rays per evaluation and can
    // drift below that noise away from the fast stage's design. The better of the two at the
    // final accuracy is kept, chosen with another seed than the final measurement's — or the
    // problem's start shape when it measures better than both (a fast design cut short by the
    // clock, or one whose approximations the tracer does not bear out).
    const std::uint64_t selectionSeed = finalSeed + 1;
    measure.setLattice(*settings.startLattice);
    const double startError = measure.evaluateHeights(settings.startHeights, spec.raysMax, selectionSeed).errorUsed;
    measure.setLattice(lattice);
    const double designError = measure.evaluateHeights(heights, spec.raysMax, selectionSeed).errorUsed;
    // (Equal: the traced stage never moved from it — stopped in the fast stage, or no pass
    // gained — and the design is the fast stage's.)
    if (startError <= designError) {
      tracedMoved = startError < designError;
      lattice = *settings.startLattice;
      heights = settings.startHeights;
      keptStart = true;
      source = settings.startSource;
    }
    const ReflectorSurface shape = measuredStartSurface(problem);
    measure.setLattice(shape.lattice());
    if (measure.evaluateHeights(shape.heights(), spec.raysMax, selectionSeed).errorUsed < std::min(startError, designError)) {
      lattice = shape.lattice();
      heights = shape.heights();
      keptStart = false;
      source = "the start";
    }
  }
  measure.setLattice(lattice);
  Evaluation final = measure.evaluateHeights(heights, spec.raysMax, finalSeed);
  const ReflectorSurface start = measuredStartSurface(problem);
  measure.setLattice(start.lattice());
  Evaluation initial = measure.evaluateHeights(start.heights(), spec.raysMax, finalSeed);
  // Under max_slope_deg the design is the surface measured: its heights with the limit applied.
  if (problem.maxSlopeDeg > 0.0) {
    const ParameterMap map(lattice, problem.symmetry, Vec2(problem.lamp.positionMm.x, problem.lamp.positionMm.y));
    heights = limitSlopes(ReflectorSurface(lattice), std::move(heights), problem.maxSlopeDeg, slopeSymmetry(map, lattice));
  }
  return {std::move(lattice), std::move(heights), std::move(initial), std::move(final), keptStart, tracedMoved, std::move(source),
          finalSeed};
}

std::filesystem::path resolvedPath(const std::filesystem::path& path) {
  std::error_code error;
  const std::filesystem::path target = writeTarget(path);
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(target, error);
  return error ? std::filesystem::absolute(target, error) : canonical;
}

std::optional<std::string> problemInputAt(const Problem& problem, const std::filesystem::path& path) {
  const std::filesystem::path resolved = resolvedPath(path);
  if (!problem.source.empty() && resolvedPath(problem.source) == resolved) return "the problem file";
  for (const ProblemInput& input : problem.inputs)
    if (resolvedPath(input.path) == resolved) return "the problem's " + input.key;
  return std::nullopt;
}

void refuseProblemInputAsOutput(const Problem& problem, const std::filesystem::path& output, const std::string& command,
                                const std::string& option) {
  if (const std::optional<std::string> what = problemInputAt(problem, output)) {
    throw errorAtKey(command, option, "'" + output.string() + "' is " + *what + ": it would be overwritten; write elsewhere");
  }
}

std::optional<std::string> optimizerKeysNotActing(const nlohmann::json& block, const OptimizerSpec& spec, SimulationMethod method) {
  if (!block.is_object()) return std::nullopt;
  const bool fast = method == SimulationMethod::Fast;
  const std::string run = std::string("this ") + optimizerAlgorithmName(spec.algorithm) +
                          (fast ? " fast run" : spec.twoStage ? " traced run" : " one-stage traced run");
  std::vector<std::string> notes;
  auto group = [&](std::initializer_list<const char*> keys, bool acting, const std::string& where) {
    if (acting) return;
    std::vector<std::string> given;
    for (const char* key : keys)
      if (block.contains(key)) given.push_back(std::string("'optimizer.") + key + "'");
    if (given.empty()) return;
    std::string text = given.size() == 1 ? "key " : "keys ";
    for (std::size_t k = 0; k < given.size(); ++k) text += (k == 0 ? "" : k + 1 == given.size() ? " and " : ", ") + given[k];
    notes.push_back(text + (given.size() == 1 ? " acts " : " act ") + where + ": " + run + " ignores " +
                    (given.size() == 1 ? "it" : "them"));
  };
  group({"hop_mm", "scan_mm", "restart_hops", "fast_search"},
        spec.algorithm == OptimizerAlgorithm::Continuation && (fast || spec.twoStage),
        "in continuation's fast search only (a fast run, or a two-stage run's fast stage)");
  group({"max_steps", "family_budget", "common_random_numbers"}, spec.algorithm == OptimizerAlgorithm::Paper,
        "in the paper's brute-force passes only (algorithm \"paper\")");
  if (notes.empty()) return std::nullopt;
  std::string joined;
  for (std::size_t k = 0; k < notes.size(); ++k) joined += (k == 0 ? "" : "; ") + notes[k];
  return joined;
}

std::uint64_t correctionSeed(std::uint64_t runSeed, int round, CorrectionSeed kind) {
  const std::uint64_t stream = kind == CorrectionSeed::Trace ? 0x7472616365ull : 0x736561726368ull;  // "trace", "search"
  return splitMix64(splitMix64(runSeed ^ stream) + static_cast<std::uint64_t>(round));
}

CGammaMatrix correctedTarget(const CGammaMatrix& target, const CGammaMatrix& traced, const CGammaMatrix& modelled) {
  if (!traced.sameGrid(target) || !modelled.sameGrid(target)) {
    throw std::invalid_argument("correctedTarget: far fields on another grid than the target's");
  }
  CGammaMatrix corrected = target;
  for (std::size_t i = 0; i < corrected.values.size(); ++i) corrected.values[i] -= traced.values[i] - modelled.values[i];
  return corrected;
}

namespace {

// What a run's evaluation budget leaves after `used` of them, and at least one: the stage that
// follows measures its start.
std::uint64_t evaluationsLeft(std::uint64_t budget, std::uint64_t used) {
  return budget > used ? std::max<std::uint64_t>(budget - used, 1) : 1;
}

double secondsSince(std::chrono::steady_clock::time_point begin) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
}

// Counts in a stage checkpoint: at most 2^53, so that sums of a few stay far from wrapping round
// (a hand-edited 2^64 − 5 rays let the rounds trace past max_rays).
constexpr long long kLargestStageCount = 1LL << 53;

nlohmann::json correctionRoundJson(const CorrectionRound& round) {
  return {{"traced_before", round.tracedBefore}, {"bar_before", round.barBefore}, {"fast_after", round.fastAfter},
          {"traced_after", round.tracedAfter},   {"bar_after", round.barAfter},   {"kept", round.kept},
          {"evaluations", round.evaluations},    {"seconds", round.seconds}};
}

CorrectionRound correctionRoundFrom(const CheckpointReader& read, const nlohmann::json& j, const std::string& prefix) {
  CorrectionRound round;
  round.tracedBefore = read.number(j, prefix + ".traced_before", 0.0);
  round.barBefore = read.number(j, prefix + ".bar_before", 0.0);
  round.fastAfter = read.number(j, prefix + ".fast_after", -1e300);  // (against a corrected target: may be negative)
  round.tracedAfter = read.number(j, prefix + ".traced_after", 0.0);
  round.barAfter = read.number(j, prefix + ".bar_after", 0.0);
  round.kept = read.flag(j, prefix + ".kept");
  round.evaluations = static_cast<std::uint64_t>(read.integer(j, prefix + ".evaluations", 0, kLargestStageCount));
  round.seconds = read.seconds(j, prefix + ".seconds");
  return round;
}

// Heights of a stage checkpoint on the problem's border at nx × ny, checked (InputError naming key).
Lattice checkedStageLattice(const Problem& problem, const CheckpointReader& read, const nlohmann::json& j, const std::string& prefix,
                            std::vector<double>& heights) {
  const int nx = static_cast<int>(read.integer(j, prefix + ".nx", 1, 1024));
  const int ny = static_cast<int>(read.integer(j, prefix + ".ny", 1, 1024));
  Lattice lattice = problem.lattice(nx, ny);
  heights = read.numbers(j, prefix + ".heights");
  if (heights.size() != lattice.pointCount()) {
    throw read.error(prefix + ".heights", "holds " + std::to_string(heights.size()) + " heights for a " + std::to_string(nx) +
                                              " x " + std::to_string(ny) + " lattice of " +
                                              std::to_string(lattice.pointCount()) + " point(s)");
  }
  for (double h : heights) {
    if (!(h >= 0.0 && h <= problem.caseHeightMm)) {
      throw read.error(prefix + ".heights", "holds a height outside the case [0, " + std::to_string(problem.caseHeightMm) + "] mm");
    }
  }
  return lattice;
}

// The correction rounds of a two-stage run (FastStage in design_run.h), from the fast stage's
// design in settings.startLattice/Heights, which they replace by the best traced design; or,
// resumed (state: a "corrections" stage checkpoint's key corrections, already checked), from the
// rounds that checkpoint holds. write: called with the rounds' state after the start's trace
// and after each round no stop signal cut.
void runCorrectionRounds(const Problem& problem, DesignSettings& settings, const DesignSettings& fast,
                         const std::function<double()>& elapsed, FastStage& stage,
                         const std::function<void(const std::string&)>& activity, const nlohmann::json* state,
                         const std::string& source, const std::function<void(const nlohmann::json&)>& write,
                         const std::function<void(const nlohmann::json&)>& onRound) {
  const OptimizerSpec& spec = settings.optimizer;
  const int rounds = spec.traceCorrections;
  const CGammaMatrix grid = targetGridFromProblem(problem);
  // (Ctrl-C heard during the trace: it ran on to its end, seconds with a long target.rays; helper-80.)
  if (activity) {
    activity("correction rounds: tracing the target (" + std::to_string(problem.target.rays) + " rays) to correct the fast method against");
  }
  CGammaMatrix tracedOnce;
  try {
    tracedOnce = targetDistribution(problem, grid, settings.threads, SimulationMethod::Trace, nullptr,
                                [] { return stopSignalReceived(); });
  } catch (const Interrupted& stopped) {
    throw Interrupted(std::string("stopped while the correction rounds traced the target (") + stopped.what() +
                      "): nothing written; the checkpoint stays, --resume goes on from it");
  }
  const CGammaMatrix target = std::move(tracedOnce);
  stage.tracedTarget = target;
  const Lamp lamp = lampFromProblem(problem);
  const Material material = materialFromProblem(problem);
  Evaluator traced(lamp, material, target, problem.caseHeightMm,
                   evaluatorOptionsFor(problem, SimulationMethod::Trace, settings.threads));
  // F_fast(x) as the rounds' search computes it (with simulation.fast_rotational_average its C
  // averages: the corrected target then holds the C-averaged traced error at x).
  EvaluatorOptions modelOptions = designEvaluatorOptions(problem, fast, lamp);
  if (settings.threads > 0) modelOptions.fast.threads = settings.threads;  // (outside a designer's arena)
  Evaluator model(lamp, material, target, problem.caseHeightMm, modelOptions);
  Lattice bestLattice = *settings.startLattice;
  std::vector<double> bestHeights = settings.startHeights;
  auto roundSeed = [&](int round, CorrectionSeed kind) { return correctionSeed(spec.seed, round, kind); };
  // Under optimizer.max_rays every trace of the rounds (the start's and each round's closing
  // one, spec.raysMax rays each) must fit in what is left of it.
  auto raysLeft = [&] { return spec.maxRays == 0 || stage.correctionRays + spec.raysMax <= spec.maxRays; };
  Evaluation best;
  double traceSeconds = 0;  // what each round's closing trace takes
  int done = 0;
  if (state) {
    const CheckpointReader read(source);
    const std::string prefix = "corrections";
    done = static_cast<int>(read.integer(*state, prefix + ".done", 0, rounds));  // (more than this run's rounds: refused)
    const nlohmann::json& recorded = read.at(*state, prefix + ".rounds");
    if (!recorded.is_array() || recorded.size() != static_cast<std::size_t>(done)) {
      throw read.error("corrections.rounds", "must list the " + std::to_string(done) + " round(s) done");
    }
    for (std::size_t k = 0; k < recorded.size(); ++k) {
      stage.corrections.push_back(correctionRoundFrom(read, recorded[k], "corrections.rounds[" + std::to_string(k) + "]"));
    }
    stage.correctionRays = static_cast<std::uint64_t>(read.integer(*state, prefix + ".rays", 0, kLargestStageCount));
    traceSeconds = read.seconds(*state, prefix + ".trace_seconds");
    const nlohmann::json& b = read.at(*state, prefix + ".best");
    bestLattice = checkedStageLattice(problem, read, b, "corrections.best", bestHeights);
    best.errorUsed = read.number(b, "corrections.best.error_used", 0.0);
    best.bar = read.number(b, "corrections.best.bar", 0.0);
    best.farField = target;
    best.farField.values = read.numbers(b, "corrections.best.far_field");
    if (best.farField.values.size() != target.values.size()) {
      throw read.error("corrections.best.far_field", "holds " + std::to_string(best.farField.values.size()) +
                                                         " values, not the " + std::to_string(target.values.size()) +
                                                         " of the problem's target_grid");
    }
  } else {
    if (!raysLeft()) {
      stage.correctionsFinish = "ray budget spent after 0 of " + std::to_string(rounds) + " correction rounds";
      return;
    }
    traced.setLattice(bestLattice);
    const auto traceBegin = std::chrono::steady_clock::now();
    best = traced.evaluateHeights(bestHeights, spec.raysMax, roundSeed(0, CorrectionSeed::Trace));
    traceSeconds = secondsSince(traceBegin);
    stage.correctionRays += best.rays;
  }
  auto checkpoint = [&] {
    // (Every round that gets here is whole: a round whose search a stop cut ends the loop before.)
    if (!write) return;
    nlohmann::json j;
    j["done"] = done;
    j["rounds"] = nlohmann::json::array();
    for (const CorrectionRound& round : stage.corrections) j["rounds"].push_back(correctionRoundJson(round));
    j["rays"] = stage.correctionRays;
    j["trace_seconds"] = traceSeconds;
    j["best"] = {{"nx", bestLattice.nx()},     {"ny", bestLattice.ny()}, {"heights", bestHeights},
                 {"error_used", best.errorUsed}, {"bar", best.bar},       {"far_field", best.farField.values}};
    write(j);
  };
  if (!state) checkpoint();
  std::string why;
  for (int round = done + 1; round <= rounds; ++round) {
    if (stopSignalReceived()) {
      why = "stopped";
      break;
    }
    if (!raysLeft()) {
      why = "ray budget spent";
      break;
    }
    const auto roundBegin = std::chrono::steady_clock::now();
    double slice = 0;  // unlimited: each round's search ends by itself
    if (spec.maxSeconds > 0) {
      // An equal share of what is left, less the round's closing trace.
      slice = (spec.maxSeconds - elapsed()) / (rounds - round + 1) - traceSeconds;
      if (slice <= 0) {
        why = "time budget spent";
        break;
      }
    }
    std::uint64_t roundEvaluations = kUnlimitedEvaluations;
    if (spec.maxEvaluationsGiven && spec.maxEvaluations < kUnlimitedEvaluations) {
      // An equal share of what the fast stage and the rounds before left of the run's budget.
      // A round needs its start's measurement, a pass's Status ranking (one evaluation per
      // parameter) and one more: with less it would run no pass, at a trace's cost.
      const std::uint64_t used = stage.evaluations();
      const std::uint64_t left = spec.maxEvaluations > used ? spec.maxEvaluations - used : 0;
      roundEvaluations = left / static_cast<std::uint64_t>(rounds - round + 1);
      const std::uint64_t parameters =
          ParameterMap(bestLattice, problem.symmetry, Vec2(problem.lamp.positionMm.x, problem.lamp.positionMm.y)).parameterCount();
      if (roundEvaluations < parameters + 2) {
        why = "evaluation budget spent";
        break;
      }
    }
    // The corrected target: T − (F_trace(x) − F_fast(x)).
    model.setLattice(bestLattice);
    const Evaluation modelled = model.evaluateHeights(bestHeights, 0, 0);
    CGammaMatrix corrected = correctedTarget(target, best.farField, modelled.farField);
    DesignSettings roundSettings = fast;
    roundSettings.optimizer.maxSeconds = slice;
    roundSettings.optimizer.maxEvaluations = roundEvaluations;
    roundSettings.optimizer.seed = roundSeed(round, CorrectionSeed::Search);
    roundSettings.startLattice = bestLattice;
    roundSettings.startHeights = bestHeights;
    roundSettings.startPlain = true;
    Designer designer(problem, std::move(corrected), roundSettings);
    runDesignerToEnd(designer);
    if (stopSignalReceived()) {
      // A round the stop cut is neither traced nor counted: a resumed run redoes it.
      why = "stopped";
      break;
    }
    std::vector<double> heights = designer.heights();
    for (double& h : heights) h = std::clamp(h, 0.0, problem.caseHeightMm);
    const Lattice lattice = designer.lattice();
    traced.setLattice(lattice);
    Evaluation after = traced.evaluateHeights(heights, spec.raysMax, roundSeed(round, CorrectionSeed::Trace));
    stage.correctionRays += after.rays;
    CorrectionRound record;
    record.tracedBefore = best.errorUsed;
    record.barBefore = best.bar;
    record.fastAfter = designer.bestErrorUsed();
    record.tracedAfter = after.errorUsed;
    record.barAfter = after.bar;
    record.kept = after.errorUsed < best.errorUsed;
    record.evaluations = designer.snapshot().evaluations;
    record.seconds = secondsSince(roundBegin);
    stage.corrections.push_back(record);
    if (onRound) {
      nlohmann::json line = correctionRoundJson(record);
      line["kept_within_bars"] = record.keptWithinBars();
      line["round"] = round;
      line["rounds"] = rounds;
      onRound(line);
    }
    if (activity) {
      std::ostringstream line;
      line << std::setprecision(4) << "correction " << round << "/" << rounds << ": traced " << record.tracedBefore
           << " +- " << std::setprecision(2) << record.barBefore << std::setprecision(4) << " -> fast "
           << record.fastAfter << " -> traced " << record.tracedAfter << " +- " << std::setprecision(2)
           << record.barAfter << (!record.kept ? " (not kept)" : record.keptWithinBars() ? " (kept: within the bars)" : "") << ", "
           << record.evaluations
           << " evaluations, " << std::fixed << std::setprecision(1) << record.seconds << " s";
      activity(line.str());
    }
    if (record.kept) {
      best = std::move(after);
      bestLattice = lattice;
      bestHeights = std::move(heights);
    }
    ++done;
    checkpoint();
  }
  // (A stop in the last round's closing trace: that round is whole, and the run was still stopped.)
  if (why.empty() && stopSignalReceived()) why = "stopped";
  stage.correctionsFinish = why.empty() ? std::to_string(done) + " correction rounds done"
                                        : why + " after " + std::to_string(done) + " of " + std::to_string(rounds) +
                                              " correction rounds";
  settings.startLattice = bestLattice;
  settings.startHeights = bestHeights;
  // (No round kept: the best is the fast stage's design, and the report says so.)
  const bool roundKept = std::any_of(stage.corrections.begin(), stage.corrections.end(),
                                     [](const CorrectionRound& round) { return round.kept; });
  settings.startSource = roundKept ? "the correction rounds' best" : "the fast stage's design";
}

}  // namespace

bool isStageCheckpoint(const nlohmann::json& checkpoint) {
  return checkpoint.is_object() && checkpoint.contains("stage");
}

void checkStageCheckpoint(const nlohmann::json& checkpoint, const Problem& problem, const DesignSettings& settings,
                          const std::string& source) {
  const bool twoStage = settings.optimizer.twoStage && settings.method == SimulationMethod::Trace;
  const int rounds = settings.optimizer.traceCorrections;
  checkCheckpointProblem(checkpoint, problem, source);
  const CheckpointReader read(source);
  const std::string stage = read.text(checkpoint, "stage");
  if (stage != "fast" && stage != "corrections") {
    throw read.error("stage", "'" + stage + "' is not a stage of a design run (fast, corrections)");
  }
  const std::string what = stage == "fast" ? "fast stage" : "correction rounds";
  if (read.text(checkpoint, "method") != "trace") throw read.error("method", "must be 'trace' in a stage checkpoint");
  if (!twoStage) {
    throw read.error("stage", "was written in a two-stage traced run's " + what +
                                  ": resume it with the tracer and two stages (--method trace, optimizer.two_stage)");
  }
  // Its share of the budgets and what follows it depend on the rounds: the same ones, or refused.
  const long long written = read.integer(checkpoint, "trace_corrections", 0, 1000000);
  if (written != rounds) {
    throw read.error("trace_corrections", "is " + std::to_string(written) + " in the run this checkpoint continues, " +
                                              std::to_string(rounds) + " here: resume it with --trace-corrections " +
                                              std::to_string(written));
  }
  read.seconds(checkpoint, "wall_seconds");
}

std::optional<FastStage> runFastStage(const Problem& problem, DesignSettings& settings,
                                      const std::function<void(const std::string&)>& activity,
                                      const StageCheckpointing& checkpointing,
                                      const std::function<void(const DesignSnapshot&, const OptimizerSpec&)>& onPass,
                                      const std::function<void(const nlohmann::json&)>& onRound) {
  const bool twoStage = settings.optimizer.twoStage && settings.method == SimulationMethod::Trace;
  const int rounds = settings.optimizer.traceCorrections;
  const bool corrections = rounds > 0;
  const std::string source = checkpointing.path.string();
  const nlohmann::json* resume = checkpointing.resume;
  std::string resumedStage;
  double wallBefore = 0;  // the stage's wall time in the runs it continues
  if (resume) {
    checkStageCheckpoint(*resume, problem, settings, source);  // (so these two are there)
    resumedStage = resume->at("stage").get<std::string>();
    wallBefore = resume->at("wall_seconds").get<double>();
  }
  if (!twoStage) return std::nullopt;
  // Without corrections the fast stage gets a quarter of the clock; with them each round an
  // eighth and the fast stage the rest, at least a quarter.
  const double fastShare = corrections ? std::max(0.25, 1.0 - 0.125 * rounds) : 0.25;
  const auto begin = std::chrono::steady_clock::now();
  const std::function<double()> elapsed = [&] { return wallBefore + secondsSince(begin); };
  // The run's checkpoint until the traced stage writes its own.
  auto writeStage = [&](const char* stageName, const nlohmann::json& fields) {
    nlohmann::json j;
    j["format"] = "reflector design checkpoint 2";
    j["problem"] = problem.name;
    j["problem_digest"] = problem.digest;
    writeCheckpointInputs(j, problem);
    j["tessellation"] = checkpointTessellation(problem);
    j["method"] = "trace";
    j["stage"] = stageName;
    j["trace_corrections"] = rounds;
    j["wall_seconds"] = elapsed();
    j.update(fields);
    writeFileAtomic(checkpointing.path, j.dump(1));
  };
  DesignSettings fast = settings;
  fast.method = SimulationMethod::Fast;
  fast.checkpointPath.clear();
  fast.checkpointWriter = nullptr;
  fast.optimizer.maxSeconds = settings.optimizer.maxSeconds * fastShare;
  fast.optimizer.maxRays = 0;  // the fast method traces none
  // The evaluation budget is the run's, split as the clock is: the fast stage its share, the
  // rounds and the traced stage what it leaves (each stage had the whole budget until
  // 2026-12-24, so a two-stage run spent twice what it was given).
  // (Only a budget the user gave: the default 100 000 is one stage's, and a quarter of it
  // starved a 4 × 8 conic start, 280.6 where it had reached 3.5.)
  const std::uint64_t budget = settings.optimizer.maxEvaluations;
  const bool limited = settings.optimizer.maxEvaluationsGiven && budget < kUnlimitedEvaluations;
  if (limited) {
    fast.optimizer.maxEvaluations =
        std::max<std::uint64_t>(1, static_cast<std::uint64_t>(static_cast<double>(budget) * fastShare));
  }
  FastStage stage;
  if (resumedStage == "corrections") {
    // The fast stage and the rounds the checkpoint holds are done: on from there.
    std::optional<FastStageRecord> record = Designer::fastStageIn(*resume, problem, source);
    if (!record) throw errorAtKey(source, "fast_stage", "is missing");
    stage.record = *record;
    settings.startLattice = problem.lattice(record->nx, record->ny);
    settings.startHeights = record->heights;
  } else {
    CGammaMatrix target = targetDistribution(problem, targetGridFromProblem(problem), settings.threads, SimulationMethod::Fast);
    DesignSettings fastDesigner = fast;
    if (!checkpointing.path.empty()) {
      fastDesigner.checkpointWriter = [&](const nlohmann::json& designer) { writeStage("fast", {{"fast_designer", designer}}); };
    }
    Designer designer(problem, std::move(target), fastDesigner);
    if (activity) designer.setActivityListener(activity);
    if (onPass) designer.setPassListener([&](const DesignSnapshot& snapshot) { onPass(snapshot, fast.optimizer); });
    if (resumedStage == "fast") {
      const CheckpointReader read(source);
      const nlohmann::json& saved = read.at(*resume, "fast_designer");
      if (!saved.is_object()) throw read.error("fast_designer", "must be an object (the fast designer's checkpoint)");
      try {
        designer.restore(saved, source);
      } catch (const InputError& error) {
        // Its keys are the fast designer's: named from the file's top ("fast_designer.method").
        std::string message = error.what();
        const std::string at = source + ": key '";
        if (message.rfind(at, 0) == 0) message.insert(at.size(), "fast_designer.");
        throw InputError(message);
      }
    }
    runDesignerToEnd(designer);
    const DesignSnapshot snapshot = designer.snapshot();
    stage.record.finishReason = snapshot.finishReason;
    stage.record.passes = snapshot.pass;
    stage.record.evaluations = snapshot.evaluations;
    stage.record.searchSeconds = snapshot.seconds;
    stage.record.history = snapshot.history;
    stage.record.initialFastError = snapshot.history.empty() ? 0.0 : snapshot.history.front().errorUsed;
    stage.record.finalFastError = designer.bestErrorUsed();
    settings.startLattice = designer.lattice();
    settings.startHeights = designer.heights();
    for (double& h : settings.startHeights) h = std::clamp(h, 0.0, problem.caseHeightMm);
    stage.record.nx = settings.startLattice->nx();
    stage.record.ny = settings.startLattice->ny();
    stage.record.heights = settings.startHeights;
    stage.record.wallSeconds = elapsed();  // (the fast stage's own, in the rounds' checkpoints)
  }
  settings.startPlain = true;
  if (corrections && stopSignalReceived()) {
    // (Said here: the traced stage, on its moment of clock, ended by the clock or the stop,
    // whichever it saw first.)
    stage.correctionsFinish = "stopped in the fast stage, before the " + std::to_string(rounds) + " correction rounds";
  }
  if (corrections && !stopSignalReceived()) {
    const FastStageRecord fastRecord = stage.record;  // (the rounds' checkpoints carry the fast stage's design)
    const nlohmann::json* state = nullptr;
    if (resumedStage == "corrections") {
      state = &CheckpointReader(source).at(*resume, "corrections");
    }
    std::function<void(const nlohmann::json&)> write;
    if (!checkpointing.path.empty()) {
      write = [&](const nlohmann::json& roundsState) {
        writeStage("corrections", {{"corrections", roundsState}, {"fast_stage", fastStageRecordJson(fastRecord)}});
      };
    }
    runCorrectionRounds(problem, settings, fast, elapsed, stage, activity, state, source, write, onRound);
  }
  stage.record.wallSeconds = elapsed();
  stage.record.nx = settings.startLattice->nx();
  stage.record.ny = settings.startLattice->ny();
  stage.record.heights = settings.startHeights;
  if (corrections) {
    // The rounds were the traced stage: it only measures its start.
    settings.optimizer.maxSeconds = 1e-3;
  } else if (settings.optimizer.maxSeconds > 0) {
    // What is left, and at least a moment for the traced stage to measure its start.
    settings.optimizer.maxSeconds = std::max(settings.optimizer.maxSeconds - stage.record.wallSeconds, 1e-3);
  }
  if (limited) settings.optimizer.maxEvaluations = evaluationsLeft(budget, stage.evaluations());
  return stage;
}

FastStage resumeFastStage(const Problem& problem, DesignSettings& settings, const FastStageRecord& record) {
  // (A run with correction rounds resumes from the rounds' checkpoint instead: its traced stage writes none.)
  settings.startLattice = problem.lattice(record.nx, record.ny);
  settings.startHeights = record.heights;
  settings.startPlain = true;
  if (settings.optimizer.maxSeconds > 0) {
    settings.optimizer.maxSeconds = std::max(settings.optimizer.maxSeconds - record.wallSeconds, 1e-3);
  }
  if (settings.optimizer.maxEvaluationsGiven && settings.optimizer.maxEvaluations < kUnlimitedEvaluations) {
    settings.optimizer.maxEvaluations = evaluationsLeft(settings.optimizer.maxEvaluations, record.evaluations);
  }
  FastStage stage;
  stage.record = record;
  return stage;
}

DesignRun runMeasuredDesign(const Problem& problem, const DesignSettings& requested,
                            const std::function<void(const DesignSnapshot&)>& onPass) {
  DesignSettings settings = requested;
  std::optional<FastStage> fastStage = runFastStage(problem, settings);
  CGammaMatrix grid = targetGridFromProblem(problem);
  CGammaMatrix target = targetDistribution(problem, grid, settings.threads, settings.method);
  Designer designer(problem, target, settings);
  if (onPass) designer.setPassListener(onPass);
  runDesignerToEnd(designer);  // after a stop signal in the fast stage it ends at once on that design
  DesignSnapshot snapshot = designer.snapshot();
  return {std::move(snapshot), measureDesign(problem, target, designer, settings), std::move(fastStage)};
}

nlohmann::ordered_json fastSplitCheckJson(const FastSplitCheck& check) {
  nlohmann::ordered_json figures = {
      {"checked", check.checked}, {"widest_piece_deg", check.widestDeg}, {"gamma_spacing_deg", check.spacingDeg}};
  if (!check.checked) {
    figures["skipped"] = check.skipped;
    return figures;
  }
  figures["finer_piece_deg"] = check.finerWidestDeg;
  figures["relative_change"] = check.relativeChange;
  // (None when no cell holds a tenth of the peak and is as wide as the finer pieces asked for.)
  figures["worst_cell"] = nullptr;
  if (check.worstFinerCd > 0.0) {
    figures["worst_cell"] = {{"c_deg", check.worstC}, {"gamma_deg", check.worstGamma}, {"cd", check.worstCd}, {"finer_cd", check.worstFinerCd}};
  }
  figures["seconds"] = check.seconds;
  return figures;
}

std::string fastSplitMoved(const FastSplitCheck& check) {
  char text[160];
  std::snprintf(text, sizeof text, "%.0f %%", 100.0 * check.relativeChange);
  std::string moved = text;
  if (check.worstFinerCd > 0.0) {
    const double worst = std::abs(check.worstCd - check.worstFinerCd) / check.worstFinerCd;
    if (worst > check.relativeChange) {
      std::snprintf(text, sizeof text, " (%.0f %% at C %g, gamma %g)", 100.0 * worst, check.worstC, check.worstGamma);
      moved += text;
    }
  }
  return moved;
}

std::string fastSplitWarning(const FastSplitCheck& check) {
  if (!check.significant()) return "";
  char worst[160] = "";
  if (check.worstFinerCd > 0.0) {
    std::snprintf(worst, sizeof worst, ", and by %.0f %% at C %g, gamma %g (%.4g cd against %.4g),",
                  100.0 * std::abs(check.worstCd - check.worstFinerCd) / check.worstFinerCd, check.worstC, check.worstGamma,
                  check.worstCd, check.worstFinerCd);
  }
  // (The lamp's blur or the 64-a-side limit may keep the widest pieces as they were.)
  char widest[160];
  if (check.finerWidestDeg >= 0.99 * check.widestDeg) {
    std::snprintf(widest, sizeof widest, "though the widest stay %.3g deg across seen from the lamp", check.widestDeg);
  } else {
    std::snprintf(widest, sizeof widest, "the widest %.3g deg across seen from the lamp instead of %.3g", check.finerWidestDeg,
                  check.widestDeg);
  }
  char text[760];
  std::snprintf(text, sizeof text,
                "the fast far field moves by %.0f %% (solid-angle-weighted l2)%s when the reflector's triangles are split "
                "finer (%.3g x the pieces, %s; the grid's gamma spacing is %.3g deg): each piece's light is one square "
                "footprint, so this reflector is sampled coarsely; simulation.fast_subtriangle_deg %.3g gives the finer far "
                "field (nearer the tracer's where the fast method's hypotheses hold: a mirror, one bounce), --method trace "
                "follows the light exactly",
                100.0 * check.relativeChange, worst, check.finerPieceRatio, widest, check.spacingDeg,
                std::max(0.1, 0.5 * check.spacingDeg));
  return text;
}

std::string fastSplitNote(const FastSplitCheck& check) {
  if (check.checked || check.skipped.empty()) return "";
  char text[480];
  std::snprintf(text, sizeof text,
                "the fast method's pieces are up to %.3g deg across seen from the lamp, wider than the grid's %.3g deg gamma "
                "spacing, so its far field may be coarser than the grid: %s",
                check.widestDeg, check.spacingDeg, check.skipped.c_str());
  return text;
}

}  // namespace reflector
