#pragma once
// The optimizer's objective (paper sections 5.1 and 6):
//   Error_used(η) = Error_2(far field of surface(η), target) + constraint penalty,
// with the penalty A·Σ violation² over the free lattice heights outside [0, case height]
// (geometry/constraint_penalty.h). The surface that is simulated has its heights clamped into
// the case, so the lamp always stays under a valid height field; the penalty of the unclamped
// heights keeps the search inside.
//
// An Evaluator owns the reflector surface at one lattice resolution and its simulator: an Embree
// Scene refit by updatePositions (trace) or a FastSimulator (fast). Each evaluation returns
// Error_used with its bar: Error_2's standard error from the batches (trace; error2Estimate) or 0 (fast: the
// paper's fast method is deterministic).
//
// Smoothing (setSmoothing, photometry/smoothing.h): with σ > 0 the value the optimizer
// minimizes, errorUsed, is Error_2 between the angularly smoothed far field and the smoothed
// target (plus the penalty); rawErrorUsed always holds the plain Error_used of equation (1).

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "geometry/constraint_penalty.h"
#include "geometry/reflector_surface.h"
#include "geometry/slope_limit.h"
#include "geometry/wrapper.h"
#include "photometry/cgamma_matrix.h"
#include "photometry/smoothing.h"
#include "problem/problem.h"
#include "trace/fast_method.h"
#include "trace/lamp.h"
#include "trace/light_tracer.h"
#include "trace/material.h"
#include "trace/scene.h"

namespace reflector {

struct Evaluation {
  double errorUsed = 0;  // cd·sr^½: what the optimizer minimizes: Error_2 (smoothed when σ > 0) + penalty
  double bar = 0;        // cd·sr^½: its standard error (0 for the fast method)
  double rawErrorUsed = 0;  // cd·sr^½: Error_2 + penalty, never smoothed
  double rawBar = 0;        // cd·sr^½
  double error2 = 0;     // cd·sr^½, never smoothed
  double penalty = 0;    // cd·sr^½ (A·violation², A per mm²)
  std::uint64_t rays = 0;  // paths traced for it (0 for the fast method)
  CGammaMatrix farField;   // cd, on the target's grid
  CGammaMatrix searchFarField;  // cd: the smoothed far field errorUsed compares (empty when σ = 0)
};

// What an optimizer minimizes: η (mm, one value per wrapper parameter) at a ray count and seed.
using Objective = std::function<Evaluation(const std::vector<double>& parameters, std::uint64_t rays, std::uint64_t seed)>;
// Several η at one ray count and seed, evaluated one after another or at once: the Evaluations,
// in the points' order, are the Objective's on each point in turn (the designer shares them out
// between one evaluator per core for the deterministic fast method).
using BatchObjective = std::function<std::vector<Evaluation>(const std::vector<std::vector<double>>& points,
                                                             std::uint64_t rays, std::uint64_t seed)>;
// objective on one point after another.
BatchObjective serialBatch(Objective objective);

struct EvaluatorOptions {
  SimulationMethod method = SimulationMethod::Fast;
  int maxBounces = 50;
  int batches = 10;  // trace: batches for the bar (clamped into [2, rays])
  int threads = 0;   // trace: 0 = all cores
  PenaltyOptions penalty;
  FastOptions fast;
  // > 0: the surface simulated has no face steeper than this (degrees; problem.max_slope_deg):
  // the heights clamped into the case are lowered by limitSlopes (geometry/slope_limit.h).
  double maxSlopeDeg = 0;
  // … keeping the problem's symmetry (the lattice points it asks to share a height levelled at
  // their lowest; the axis: the lamp's x, y, for rotational symmetry).
  SymmetryKind symmetry = SymmetryKind::None;
  Vec2 symmetryAxis{0.0};
};

class Evaluator {
 public:
  // The target is on the grid the far fields are tallied on; its values may be negative (a
  // target corrected by a model's error, app/design_run.h). The lamp and material are copied.
  // With the fast method's rotationalSymmetry the far fields are C averages, and so is the
  // target kept (averagedOverC): Error_2 then vanishes at the target's own surface, which
  // against the target as given it would not (its C ripple).
  Evaluator(const Lamp& lamp, const Material& material, CGammaMatrix target, double caseHeightMm,
            const EvaluatorOptions& options = {});
  ~Evaluator();
  Evaluator(const Evaluator&) = delete;
  Evaluator& operator=(const Evaluator&) = delete;

  // (Re)builds the surface and simulator for a lattice (after a resolution change).
  void setLattice(const Lattice& lattice);
  const Lattice& lattice() const;

  // Error_used of lattice heights (mm, pointCount() values) at rays paths with seed (trace).
  Evaluation evaluateHeights(const std::vector<double>& heights, std::uint64_t rays, std::uint64_t seed);
  // Error_used of wrapper parameters: the wrapper is set to them, its wrapped heights evaluated.
  Evaluation evaluateParameters(SurfaceWrapper& wrapper, const std::vector<double>& parameters, std::uint64_t rays,
                                std::uint64_t seed);

  // The fast method's split of each triangle (FastOptions::subdivision ≥ 1, footprintCells ≥ 0);
  // rebuilds the simulator on the current surface when it changes. No effect with the tracer.
  void setFastSplit(int subdivision, double footprintCells);
  const FastOptions& fastOptions() const { return options_.fast; }
  // The fast method's further reflections (FastOptions::bounces ≥ 0); rebuilds the simulator on
  // the current surface when they change. No effect with the tracer.
  void setFastBounces(int bounces);
  // The fast method's round disc at a pole (FastOptions::poleDisc); rebuilds the simulator on
  // the current surface when it changes. No effect with the tracer.
  void setFastPoleDisc(bool poleDisc);

  // The angular smoothing of the optimized Error_2 (σ degrees; 0: none, the default). The
  // smoothers of earlier σ are kept (up to kSmootherCacheBytes) and taken back when a schedule
  // returns to them: every hop runs the same σ schedule, and on fine grids a smoother's build
  // is most of a hop's set-up (360 × 181 at σ 20°: 0.26 s).
  void setSmoothing(double sigmaDeg);
  static constexpr std::size_t kSmootherCacheBytes = std::size_t{256} << 20;
  double smoothingDeg() const { return smoother_.sigmaDeg(); }
  // A far field and the target as the optimized error sees them (smoothed when σ > 0).
  CGammaMatrix smoothed(const CGammaMatrix& farField) const { return smoother_.apply(farField); }
  const CGammaMatrix& searchTarget() const { return smoother_.identity() ? target_ : smoothTarget_; }
  // The residuals of the optimized Error_2: √ω_k (I_k − T_k) over the target's cells, I and T
  // smoothed when the evaluation was (Evaluation::searchFarField), so Σ r² = (errorUsed − penalty)².
  std::vector<double> residuals(const Evaluation& evaluation) const;

  const CGammaMatrix& target() const { return target_; }
  const Lamp& lamp() const { return lamp_; }
  double caseHeightMm() const { return caseHeightMm_; }
  SimulationMethod method() const { return options_.method; }
  std::uint64_t evaluations() const { return evaluations_; }
  std::uint64_t raysTraced() const { return raysTraced_; }
  // Restores the counters (resuming a checkpoint).
  void setCounters(std::uint64_t evaluations, std::uint64_t raysTraced) {
    evaluations_ = evaluations;
    raysTraced_ = raysTraced;
  }

 private:
  Lamp lamp_;
  Material material_;
  CGammaMatrix target_;
  CGammaMatrix grid_;  // the target's angles, values 0: what the simulators tally on
  AngularSmoother smoother_;
  CGammaMatrix smoothTarget_;
  struct CachedSmoother {
    AngularSmoother smoother;
    CGammaMatrix smoothTarget;
  };
  std::vector<CachedSmoother> smootherCache_;  // earlier σ, oldest first, not the current one
  std::vector<double> solidAngles_;  // sr, per target cell
  double caseHeightMm_;
  EvaluatorOptions options_;
  std::unique_ptr<ReflectorSurface> surface_;
  SlopeSymmetry slopeSymmetry_;  // under maxSlopeDeg: what the limit keeps of the symmetry
  std::unique_ptr<Scene> scene_;
  std::unique_ptr<LampSampler> sampler_;
  std::unique_ptr<LightTracer> tracer_;
  std::unique_ptr<FastSimulator> fast_;
  std::uint64_t evaluations_ = 0, raysTraced_ = 0;

  void rebuildFast();  // the fast simulator on the current surface and options
};

}  // namespace reflector
