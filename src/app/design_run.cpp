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
  Evaluator measure(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm, evaluatorOptions);
  const std::uint64_t finalSeed = spec.seed + 1000003;
  measure.setLattice(lattice);
  Evaluation final = measure.evaluateHeights(heights, spec.raysMax, finalSeed);
  std::vector<std::string> warnings;
  ReflectorSurface start = surfaceFromShape(problem, problem.start, startLatticeSize(problem), warnings);
  ParameterMap startMap(start.lattice(), problem.symmetry, Vec2(problem.lamp.positionMm.x, problem.lamp.positionMm.y));
  measure.setLattice(start.lattice());
  Evaluation initial = measure.evaluateHeights(startMap.symmetrize(start.heights()), spec.raysMax, finalSeed);
  return {std::move(lattice), std::move(heights), std::move(initial), std::move(final)};
}

DesignRun runMeasuredDesign(const Problem& problem, const DesignSettings& settings,
                            const std::function<void(const DesignSnapshot&)>& onPass) {
  CGammaMatrix grid = targetGridFromProblem(problem);
  CGammaMatrix target = targetDistribution(problem, grid, settings.threads, settings.method);
  Designer designer(problem, target, settings);
  if (onPass) designer.setPassListener(onPass);
  runDesignerToEnd(designer);
  DesignSnapshot snapshot = designer.snapshot();
  return {std::move(snapshot), measureDesign(problem, target, designer, settings)};
}

}  // namespace reflector
