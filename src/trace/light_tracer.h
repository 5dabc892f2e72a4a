#pragma once
// Monte Carlo light tracing of a reflector and a lamp into the far-field C-γ matrix (the
// paper's section 7).
//
// Every path starts at the lamp carrying Φ / N lumens, is traced with Embree, scattered by
// the material, continued by Russian roulette from rouletteStartBounce scatterings on
// (survival probability = the path's throughput) and cut after maxBounces scatterings. A
// path that escapes deposits its flux in the cell of its direction alone (the far-field
// approximation, as Blinn and Newell's environment maps); interreflections and visibility
// are exact.
//
// Noise: the N rays form `batches` contiguous, independent batches; each batch alone is a
// full estimate, and the spread of the batch estimates gives the standard error of every
// cell (batch means) and, through Error_2's first two moments, of Error_2 (error2Estimate).
//
// Determinism: ray k draws its random numbers from Rng(seed, k) only; rays are traced in
// fixed chunks of chunkRays, each chunk into its own tally, and chunk tallies are added in
// chunk order. The output is bit-identical for any thread count. Within a chunk the paths
// are traced as a wavefront: every live path's next ray is cast in one loop of Embree calls,
// then all are shaded.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "photometry/cgamma_matrix.h"
#include "trace/lamp.h"
#include "trace/material.h"
#include "trace/scene.h"

namespace reflector {

struct TraceOptions {
  std::uint64_t rays = 1'000'000;  // paths traced
  int maxBounces = 16;             // scatterings before a path is cut
  std::uint64_t seed = 1;
  int batches = 16;                // independent batches for the error bars, ≥ 2
  int threads = 0;                 // 0: all cores
  int rouletteStartBounce = 3;     // scatterings before Russian roulette starts
  std::size_t recordPaths = 0;     // the first this many paths are recorded for the viewer
  CGammaMatrix grid = makeGridMatrix(36, 37);  // output cells (values ignored)
  // Asked between waves of chunks (a few hundred thousand paths): true ends the trace, which
  // throws Interrupted (core/error.h). Empty: the trace runs to its end.
  std::function<bool()> stopRequested;
};

// Throws InputError (prefixed by source) for rays = 0, batches < 2 or > rays, threads < 0,
// maxBounces < 0, rouletteStartBounce < 1 or an invalid grid.
void validateTraceOptions(const TraceOptions& options, const std::string& source);

// Where the emitted flux went (lm). emitted = escapedDownward + escapedUpward + absorbed +
// cutAtMaxBounces + rouletteNet exactly; rouletteNet (flux of paths killed by Russian
// roulette minus the boost of the survivors) is zero in expectation. For Phong, `absorbed`
// is an unbiased estimate (the per-event weight may exceed 1).
struct FluxBalance {
  double emitted = 0, escapedDownward = 0, escapedUpward = 0, absorbed = 0, cutAtMaxBounces = 0, rouletteNet = 0;
  double escaped() const { return escapedDownward + escapedUpward; }
  // emitted − (everything else): zero up to rounding.
  double residual() const { return emitted - escaped() - absorbed - cutAtMaxBounces - rouletteNet; }
  FluxBalance& operator+=(const FluxBalance& other);
  std::string toString() const;
};

// A recorded light path: the lamp point, every scattering point (mm), and how it ended.
struct RecordedPath {
  std::vector<Vec3> pointsMm;
  Vec3 escapeDirection{0.0};  // unit when escaped, else zero
  int bounces = 0;
  double fluxLm = 0;  // flux when it ended
  bool escaped = false;
};

struct TraceResult {
  CGammaMatrix farField;       // cd, on the options' grid
  CGammaMatrix standardError;  // cd, per cell, from batch means
  std::vector<CGammaMatrix> batchFarFields;  // each batch's own estimate (cd)
  FluxBalance balance;
  std::uint64_t paths = 0, raysCast = 0;
  double wallSeconds = 0;
  std::vector<RecordedPath> recordedPaths;
};

struct Error2WithBar {
  double error2 = 0, error2Bar = 0;      // cd·sr^½: equation (1) of the mean and its standard error
  double relative = 0, relativeBar = 0;  // error2 / ‖target‖, dimensionless
};
// Error_2 of the result against target with its standard error: the standard deviation of
// Error_2 over seeds, estimated from the batches' covariance (light_tracer.cpp says how).
Error2WithBar error2Estimate(const TraceResult& result, const CGammaMatrix& target);

// The number of threads `threads = 0` means here.
int defaultThreadCount();

// Runs work in a task arena of `threads` ≥ 1 threads, so that whatever it spreads over threads
// uses at most that many; more than the machine's cores when asked (TBB's own limit, the cores,
// is raised for the call, as the determinism tests ask for 4 threads on 2 cores).
void runInThreadArena(int threads, const std::function<void()>& work);

// Paths every LightTracer::trace of this process has traced so far (a run's whole tracing work:
// what `design` reports as rays_traced_all, passes dropped at the clock and measurements included).
std::uint64_t pathsTracedInProcess();

class LightTracer {
 public:
  // Keeps references: scene, lamp and material must outlive the tracer.
  LightTracer(const Scene& scene, const LampSampler& lamp, const Material& material);
  TraceResult trace(const TraceOptions& options) const;

  // A ray as the tracer hands it to Embree: origin (mm) and unit direction, t from 0 to ∞.
  struct CastRay {
    float originMm[3], direction[3];
  };
  // The rays trace(options) casts, in the order it casts them (trace's chunks in order,
  // single-threaded; within a chunk wave by wave: every live path's first ray, then every
  // live path's second, …), up to maxRays of them: raw Embree can then be timed on exactly
  // the tracer's rays.
  std::vector<CastRay> castRays(const TraceOptions& options, std::size_t maxRays) const;

  static constexpr std::uint64_t chunkRays = 4096;

 private:
  struct ChunkTally;
  void traceChunk(std::uint64_t begin, std::uint64_t end, const TraceOptions& options, double fluxPerRay,
                  ChunkTally& tally) const;
  // Traces rays [begin, end); kRecord keeps their paths; observer(origin, direction) sees every cast.
  template <bool kRecord, class CastObserver>
  void tracePaths(std::uint64_t begin, std::uint64_t end, const TraceOptions& options, double fluxPerRay,
                  ChunkTally& tally, CastObserver& observer) const;

  const Scene& scene_;
  const LampSampler& lamp_;
  const Material& material_;
};

// One-off: builds a static scene and traces it.
TraceResult traceFarField(const TriangleMeshView& mesh, const Lamp& lamp, const Material& material,
                          const TraceOptions& options = {});

}  // namespace reflector
