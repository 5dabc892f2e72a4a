#include "optimize/objective.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "geometry/slope_limit.h"
#include "geometry/symmetry_map.h"
#include "simulation/optical_set.h"

namespace reflector {

Evaluator::Evaluator(const Lamp& lamp, const Material& material, CGammaMatrix target, double caseHeightMm,
                     const EvaluatorOptions& options)
    : lamp_(lamp),
      material_(material),
      target_(options.method == SimulationMethod::Fast && options.fast.rotationalSymmetry ? averagedOverC(std::move(target))
                                                                                             : std::move(target)),
      grid_(target_),
      solidAngles_(cellSolidAngles(target_)),
      caseHeightMm_(caseHeightMm),
      options_(options) {
  // The simulators tally on the target's cells; its values need not be intensities (a
  // corrected target can dip below 0), so they get the grid without them.
  std::fill(grid_.values.begin(), grid_.values.end(), 0.0);
}

void Evaluator::rebuildFast() {
  fast_.reset();
  fast_ = std::make_unique<FastSimulator>(meshView(surface_->mesh()), lamp_, fastReflectance(material_), grid_, options_.fast);
}

Evaluator::~Evaluator() = default;

BatchObjective serialBatch(Objective objective) {
  return [objective = std::move(objective)](const std::vector<std::vector<double>>& points, std::uint64_t rays,
                                            std::uint64_t seed) {
    std::vector<Evaluation> evaluations;
    evaluations.reserve(points.size());
    for (const std::vector<double>& point : points) evaluations.push_back(objective(point, rays, seed));
    return evaluations;
  };
}

void Evaluator::setFastSplit(int subdivision, double footprintCells) {
  if (subdivision < 1 || !(footprintCells >= 0.0)) throw std::invalid_argument("Evaluator::setFastSplit: a split of at least 1, a footprint >= 0");
  if (subdivision == options_.fast.subdivision && footprintCells == options_.fast.footprintCells) return;
  options_.fast.subdivision = subdivision;
  options_.fast.footprintCells = footprintCells;
  if (options_.method != SimulationMethod::Fast || !surface_) return;
  rebuildFast();
}

void Evaluator::setFastBounces(int bounces) {
  if (bounces < 0) throw std::invalid_argument("Evaluator::setFastBounces: bounces >= 0");
  if (bounces == options_.fast.bounces) return;
  options_.fast.bounces = bounces;
  if (options_.method != SimulationMethod::Fast || !surface_) return;
  rebuildFast();
}

void Evaluator::setFastPoleDisc(bool poleDisc) {
  if (poleDisc == options_.fast.poleDisc) return;
  options_.fast.poleDisc = poleDisc;
  if (options_.method != SimulationMethod::Fast || !surface_) return;
  rebuildFast();
}

void Evaluator::setSmoothing(double sigmaDeg) {
  if (sigmaDeg == smoother_.sigmaDeg()) return;
  // The next smoother first (taken from the kept ones, or built: a bad σ throws here, naming the
  // key, with nothing changed), then the current one kept.
  CachedSmoother next;
  const auto cached = std::find_if(smootherCache_.begin(), smootherCache_.end(),
                                   [&](const CachedSmoother& c) { return c.smoother.sigmaDeg() == sigmaDeg; });
  if (cached != smootherCache_.end()) {
    next = std::move(*cached);
    smootherCache_.erase(cached);
  } else {
    next.smoother = AngularSmoother(target_, sigmaDeg);
    next.smoothTarget = next.smoother.apply(target_);  // the target itself at σ 0, as before the cache
  }
  if (!smoother_.identity()) {
    smootherCache_.reserve(smootherCache_.size() + 1);  // (may throw: before anything is moved)
    smootherCache_.push_back({std::move(smoother_), std::move(smoothTarget_)});
  }
  smoother_ = std::move(next.smoother);
  smoothTarget_ = std::move(next.smoothTarget);
  // The oldest go first once the kept ones hold more than the bound.
  std::size_t held = 0;
  for (const CachedSmoother& c : smootherCache_) held += c.smoother.bytes();
  while (!smootherCache_.empty() && held > kSmootherCacheBytes) {
    held -= smootherCache_.front().smoother.bytes();
    smootherCache_.erase(smootherCache_.begin());
  }
}

void Evaluator::setLattice(const Lattice& lattice) {
  // Destroy in dependency order: the tracer refers to the scene and the sampler.
  tracer_.reset();
  scene_.reset();
  fast_.reset();
  surface_ = std::make_unique<ReflectorSurface>(lattice);
  slopeSymmetry_ = {};
  if (options_.maxSlopeDeg > 0.0 && options_.symmetry != SymmetryKind::None)
    slopeSymmetry_ = slopeSymmetry(ParameterMap(lattice, options_.symmetry, options_.symmetryAxis), lattice);
  TriangleMeshView mesh = meshView(surface_->mesh());
  if (options_.method == SimulationMethod::Fast) {
    fast_ = std::make_unique<FastSimulator>(mesh, lamp_, fastReflectance(material_), grid_, options_.fast);
  } else {
    scene_ = std::make_unique<Scene>(mesh, SceneOptions{true});
    if (!sampler_) sampler_ = std::make_unique<LampSampler>(lamp_);
    tracer_ = std::make_unique<LightTracer>(*scene_, *sampler_, material_);
  }
}

const Lattice& Evaluator::lattice() const {
  if (!surface_) throw std::logic_error("Evaluator: setLattice was never called");
  return surface_->lattice();
}

Evaluation Evaluator::evaluateHeights(const std::vector<double>& heights, std::uint64_t rays, std::uint64_t seed) {
  if (!surface_) throw std::logic_error("Evaluator: setLattice was never called");
  const Lattice& lattice = surface_->lattice();
  Evaluation evaluation;
  evaluation.penalty = constraintPenalty(lattice, heights, caseHeightMm_, options_.penalty);

  // Simulate the surface clamped into the case; the penalty keeps the search there.
  std::vector<double> clamped = heights;
  for (double& h : clamped) h = std::clamp(h, 0.0, caseHeightMm_);
  if (options_.maxSlopeDeg > 0.0) clamped = limitSlopes(*surface_, std::move(clamped), options_.maxSlopeDeg, slopeSymmetry_);
  surface_->setHeights(clamped);
  std::vector<float> positions = surface_->vertexPositions();

  double searchError = 0.0, searchBar = 0.0;
  if (fast_) {
    fast_->updatePositions(positions);
    evaluation.farField = fast_->evaluate().farField;
    evaluation.error2 = error2(evaluation.farField, target_);
    evaluation.rawBar = 0;
    if (smoother_.identity()) {
      searchError = evaluation.error2;
    } else {
      evaluation.searchFarField = smoother_.apply(evaluation.farField);
      searchError = error2(evaluation.searchFarField, smoothTarget_);
    }
  } else {
    scene_->updatePositions(positions);
    TraceOptions trace;
    trace.rays = std::max<std::uint64_t>(rays, 2);
    trace.seed = seed;
    trace.maxBounces = options_.maxBounces;
    trace.batches = static_cast<int>(std::clamp<std::uint64_t>(static_cast<std::uint64_t>(options_.batches), 2, trace.rays));
    trace.threads = options_.threads;
    trace.grid = grid_;
    TraceResult result = tracer_->trace(trace);
    Error2WithBar estimate = error2Estimate(result, target_);
    evaluation.error2 = estimate.error2;
    evaluation.rawBar = estimate.error2Bar;
    if (smoother_.identity()) {
      searchError = estimate.error2;
      searchBar = estimate.error2Bar;
    } else {
      // The smoothed mean and its bar from the smoothed batches; the far field kept is the raw one.
      TraceResult smoothed;
      smoothed.farField = smoother_.apply(result.farField);
      smoothed.batchFarFields.reserve(result.batchFarFields.size());
      for (const CGammaMatrix& batch : result.batchFarFields) smoothed.batchFarFields.push_back(smoother_.apply(batch));
      Error2WithBar estimateSmoothed = error2Estimate(smoothed, smoothTarget_);
      searchError = estimateSmoothed.error2;
      searchBar = estimateSmoothed.error2Bar;
      evaluation.searchFarField = std::move(smoothed.farField);
    }
    evaluation.farField = std::move(result.farField);
    evaluation.rays = result.paths;
    raysTraced_ += result.paths;
  }
  evaluation.rawErrorUsed = evaluation.error2 + evaluation.penalty;
  evaluation.errorUsed = searchError + evaluation.penalty;
  evaluation.bar = searchBar;
  ++evaluations_;
  return evaluation;
}

std::vector<double> Evaluator::residuals(const Evaluation& evaluation) const {
  const bool smoothed = !evaluation.searchFarField.values.empty();
  const CGammaMatrix& farField = smoothed ? evaluation.searchFarField : evaluation.farField;
  const CGammaMatrix& target = smoothed ? smoothTarget_ : target_;
  if (!farField.sameGrid(target)) throw std::invalid_argument("Evaluator::residuals: a far field on another grid than the target's");
  std::vector<double> r(target.values.size());
  for (std::size_t k = 0; k < r.size(); ++k) r[k] = std::sqrt(solidAngles_[k]) * (farField.values[k] - target.values[k]);
  return r;
}

Evaluation Evaluator::evaluateParameters(SurfaceWrapper& wrapper, const std::vector<double>& parameters,
                                         std::uint64_t rays, std::uint64_t seed) {
  wrapper.setParameters(parameters);
  return evaluateHeights(wrapper.wrappedHeights(), rays, seed);
}

}  // namespace reflector
