#include "app/design_run.h"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <string>
#include <thread>

#include "simulation/optical_set.h"

namespace reflector {

namespace {
std::atomic<bool> gStopSignal{false};
extern "C" void onStopSignal(int) { gStopSignal = true; }
}  // namespace

StopSignalGuard::StopSignalGuard() {
  gStopSignal = false;
  previousInt_ = std::signal(SIGINT, onStopSignal);
  previousTerm_ = std::signal(SIGTERM, onStopSignal);
}

StopSignalGuard::~StopSignalGuard() {
  std::signal(SIGINT, previousInt_);
  std::signal(SIGTERM, previousTerm_);
}

bool stopSignalReceived() { return gStopSignal; }

void runDesignerToEnd(Designer& designer) {
  // Run on the worker; a signal only sets a flag, this watcher turns it into a stop request.
  designer.start();
  while (!designer.finished()) {
    if (gStopSignal) designer.stop();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  designer.wait();
}

DesignMeasurement measureDesign(const Problem& problem, const CGammaMatrix& target, const Designer& designer,
                                const DesignSettings& settings) {
  const OptimizerSpec& spec = settings.optimizer;
  Lattice lattice = designer.lattice();
  std::vector<double> heights = designer.heights();
  for (double& h : heights) h = std::clamp(h, 0.0, problem.caseHeightMm);
  EvaluatorOptions evaluatorOptions;
  evaluatorOptions.method = settings.method;
  evaluatorOptions.maxBounces = problem.simulation.maxBounces;
  evaluatorOptions.batches = std::max(2, problem.simulation.batches);
  evaluatorOptions.threads = settings.threads;
  evaluatorOptions.fast = fastOptionsFromProblem(problem);
  Evaluator measure(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm, evaluatorOptions);
  const std::uint64_t finalSeed = spec.seed + 1000003;
  bool keptStart = false;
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
    if (startError < designError) {
      lattice = *settings.startLattice;
      heights = settings.startHeights;
      keptStart = true;
    }
    std::vector<std::string> warnings;
    ReflectorSurface shape = surfaceFromShape(problem, problem.start, startLatticeSize(problem), warnings);
    ParameterMap shapeMap(shape.lattice(), problem.symmetry, Vec2(problem.lamp.positionMm.x, problem.lamp.positionMm.y));
    measure.setLattice(shape.lattice());
    const std::vector<double> shapeHeights = shapeMap.symmetrizeWithin(shape.heights(), 0.0, problem.caseHeightMm);
    if (measure.evaluateHeights(shapeHeights, spec.raysMax, selectionSeed).errorUsed < std::min(startError, designError)) {
      lattice = shape.lattice();
      heights = shapeHeights;
      keptStart = false;
    }
  }
  measure.setLattice(lattice);
  Evaluation final = measure.evaluateHeights(heights, spec.raysMax, finalSeed);
  std::vector<std::string> warnings;
  ReflectorSurface start = surfaceFromShape(problem, problem.start, startLatticeSize(problem), warnings);
  ParameterMap startMap(start.lattice(), problem.symmetry, Vec2(problem.lamp.positionMm.x, problem.lamp.positionMm.y));
  measure.setLattice(start.lattice());
  Evaluation initial =
      measure.evaluateHeights(startMap.symmetrizeWithin(start.heights(), 0.0, problem.caseHeightMm), spec.raysMax, finalSeed);
  return {std::move(lattice), std::move(heights), std::move(initial), std::move(final), keptStart};
}

std::optional<FastStage> runFastStage(const Problem& problem, DesignSettings& settings,
                                      const std::function<void(const std::string&)>& activity) {
  if (!settings.optimizer.twoStage || settings.method != SimulationMethod::Trace) return std::nullopt;
  constexpr double kFastShare = 0.25;
  const auto begin = std::chrono::steady_clock::now();
  DesignSettings fast = settings;
  fast.method = SimulationMethod::Fast;
  fast.checkpointPath.clear();
  fast.optimizer.maxSeconds = settings.optimizer.maxSeconds * kFastShare;
  fast.optimizer.maxRays = 0;  // the fast method traces none
  CGammaMatrix target = targetDistribution(problem, targetGridFromProblem(problem), settings.threads, SimulationMethod::Fast);
  Designer designer(problem, std::move(target), fast);
  if (activity) designer.setActivityListener(activity);
  runDesignerToEnd(designer);
  FastStage stage{designer.snapshot(), 0.0, designer.bestErrorUsed()};
  stage.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  settings.startLattice = designer.lattice();
  settings.startHeights = designer.heights();
  for (double& h : settings.startHeights) h = std::clamp(h, 0.0, problem.caseHeightMm);
  settings.startPlain = true;
  if (settings.optimizer.maxSeconds > 0) {
    // What is left, and at least a moment for the traced stage to measure its start.
    settings.optimizer.maxSeconds = std::max(settings.optimizer.maxSeconds - stage.wallSeconds, 1e-3);
  }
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

}  // namespace reflector
