#include "trace/light_tracer.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <thread>
#include <type_traits>

#include "core/error.h"
#include "trace/far_field.h"

namespace reflector {

namespace {

// Chunks traced concurrently before their tallies are reduced; fixed so that memory stays
// bounded and the reduction order never depends on the thread count.
constexpr std::size_t kWaveChunks = 64;
constexpr std::size_t kWaveTallyCells = std::size_t{1} << 23;  // (64 MB of doubles)

struct Chunk {
  std::uint64_t begin, end;
  std::size_t batch;
};

// The fixed chunks of LightTracer::chunkRays paths, none crossing a batch boundary (trace and
// castRays alike, so castRays casts in trace's order).
std::vector<Chunk> chunksOf(const TraceOptions& options) {
  const std::size_t batches = static_cast<std::size_t>(options.batches);
  std::vector<Chunk> chunks;
  for (std::size_t b = 0; b < batches; ++b) {
    const std::uint64_t begin = options.rays * b / batches, end = options.rays * (b + 1) / batches;
    for (std::uint64_t at = begin; at < end; at += LightTracer::chunkRays) {
      chunks.push_back({at, std::min(end, at + LightTracer::chunkRays), b});
    }
  }
  return chunks;
}

}  // namespace

struct LightTracer::ChunkTally {
  const CellLocator* locator = nullptr;  // shared, read-only
  std::vector<double> cellFlux;  // lm per output cell
  FluxBalance balance;
  std::uint64_t raysCast = 0;
  std::vector<RecordedPath> paths;
  void reset(std::size_t cells) {
    cellFlux.assign(cells, 0.0);
    balance = {};
    raysCast = 0;
    paths.clear();
  }
};

FluxBalance& FluxBalance::operator+=(const FluxBalance& o) {
  emitted += o.emitted;
  escapedDownward += o.escapedDownward;
  escapedUpward += o.escapedUpward;
  absorbed += o.absorbed;
  cutAtMaxBounces += o.cutAtMaxBounces;
  rouletteNet += o.rouletteNet;
  return *this;
}

std::string FluxBalance::toString() const {
  std::ostringstream out;
  out.precision(6);
  out << "emitted " << emitted << " lm = escaped down " << escapedDownward << " + up " << escapedUpward
      << " + absorbed " << absorbed << " + cut at max bounces " << cutAtMaxBounces << " + roulette (net) "
      << rouletteNet;
  return out.str();
}

void validateTraceOptions(const TraceOptions& o, const std::string& source) {
  if (o.rays == 0) throw errorAtKey(source, "rays", "must be > 0");
  if (o.batches < 2) throw errorAtKey(source, "batches", "must be >= 2 (the error bars need two batches)");
  if (static_cast<std::uint64_t>(o.batches) > o.rays) throw errorAtKey(source, "batches", "must not exceed the rays");
  if (o.threads < 0) throw errorAtKey(source, "threads", "must be >= 0");
  if (o.maxBounces < 0) throw errorAtKey(source, "max_bounces", "must be >= 0");
  if (o.rouletteStartBounce < 1) throw errorAtKey(source, "roulette_start_bounce", "must be >= 1");
  validateMatrix(o.grid, source);
}

namespace {
std::atomic<std::uint64_t> tracedPaths{0};
}  // namespace

std::uint64_t pathsTracedInProcess() { return tracedPaths.load(); }

int defaultThreadCount() {
  // The machine's concurrency, not the current arena's (which may be a 1-thread arena).
  return std::max(1, tbb::info::default_concurrency());
}

void runInThreadArena(int threads, const std::function<void()>& work) {
  const int count = std::max(1, threads);
  tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism,
                                  static_cast<std::size_t>(std::max(count, defaultThreadCount())));
  tbb::task_arena arena(count);
  arena.execute(work);
}

LightTracer::LightTracer(const Scene& scene, const LampSampler& lamp, const Material& material)
    : scene_(scene), lamp_(lamp), material_(material) {
  validateMaterial(material_, "material");
}

void LightTracer::traceChunk(std::uint64_t begin, std::uint64_t end, const TraceOptions& options, double fluxPerRay,
                             ChunkTally& tally) const {
  auto ignore = [](const RTCRayHit&) {};
  // One wavefront for the whole chunk, recorded paths or not, so the far field does not depend
  // on how many paths the viewer asks for.
  if (options.recordPaths > begin) tracePaths<true>(begin, end, options, fluxPerRay, tally, ignore);
  else tracePaths<false>(begin, end, options, fluxPerRay, tally, ignore);
}

template <bool kRecord, class CastObserver>
void LightTracer::tracePaths(std::uint64_t begin, std::uint64_t end, const TraceOptions& options, double fluxPerRay,
                             ChunkTally& tally, CastObserver& observer) const {
  // Per-chunk setup: the cell locator's tables and Embree's context are built once here.
  const CellLocator& locator = *tally.locator;
  RTCScene handle = scene_.handle();
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  // Offsets scattered rays off the surface; ~100 float ulps at the mesh's scale.
  const double offsetMm = 1e-5 * std::max(1.0, scene_.extentMm() + glm::length(lamp_.lamp().positionMm));
  const bool mirror = material_.model == MaterialModel::Mirror;
  const double mirrorReflectance = material_.reflectance;
  const bool absorbingBack = material_.backFace == BackFace::Absorbing;
  double* const cellFlux = tally.cellFlux.data();
  FluxBalance balance;
  std::uint64_t raysCast = 0;

  // Wavefront: every live path of the chunk casts its next ray in one loop of Embree calls
  // (its code and the BVH stay hot there, as in raw rtcIntersect1 timed alone: traced one path
  // at a time, the same rays took 1.35× as long inside Embree), then the hits are shaded in a
  // loop of their own. Each path keeps its own Rng(seed, k) throughout, so it draws the very
  // numbers, and takes the very turns, it took traced alone; only the order in which the
  // chunk's flux is summed differs. (Measured on one thread, `reflector bench`: the 64 × 64
  // paraboloid 5.4 → 6.4 M paths/s, 57 → 69 % of raw Embree on the same rays; narrower waves of
  // 64–1 024 paths were no faster.)
  struct Path {
    Vec3 origin, direction;
    double flux;
    Rng rng;
    std::uint32_t index;  // ray − begin
    int bounces;          // scatterings so far
  };
  thread_local std::vector<Path> live;
  thread_local std::vector<RTCRayHit> casts;
  live.clear();
  for (std::uint64_t ray = begin; ray < end; ++ray) {
    Rng rng(options.seed, ray);
    const EmissionSample emission = lamp_.sample(rng);
    balance.emitted += fluxPerRay;
    live.push_back({emission.originMm, emission.direction, fluxPerRay, rng, static_cast<std::uint32_t>(ray - begin), 0});
  }
  // kRecord: the paths of rays below options.recordPaths are recorded (the first `recorded`
  // of the chunk), the others traced alike.
  [[maybe_unused]] std::conditional_t<kRecord, std::vector<RecordedPath>, char> paths{};
  [[maybe_unused]] std::uint32_t recorded = 0;
  if constexpr (kRecord) {
    recorded = static_cast<std::uint32_t>(std::min<std::uint64_t>(options.recordPaths, end) - begin);
    paths.resize(recorded);
    for (std::uint32_t k = 0; k < recorded; ++k) paths[k].pointsMm.push_back(live[k].origin);
  }
  auto record = [&]([[maybe_unused]] const Path& path) -> RecordedPath* {
    if constexpr (kRecord) return path.index < recorded ? &paths[path.index] : nullptr;
    return nullptr;
  };
  // A path that ends: its record gets the flux it ended with.
  auto ended = [&](const Path& path) {
    if (RecordedPath* r = record(path)) {
      r->fluxLm = path.flux;
      r->bounces = static_cast<int>(r->pointsMm.size()) - 1;
    }
  };

  while (!live.empty()) {
    casts.resize(live.size());
    for (std::size_t k = 0; k < live.size(); ++k) {
      RTCRayHit& rayHit = casts[k];
      const Path& path = live[k];
      rayHit.ray.org_x = static_cast<float>(path.origin.x);
      rayHit.ray.org_y = static_cast<float>(path.origin.y);
      rayHit.ray.org_z = static_cast<float>(path.origin.z);
      rayHit.ray.tnear = 0.0f;
      rayHit.ray.dir_x = static_cast<float>(path.direction.x);
      rayHit.ray.dir_y = static_cast<float>(path.direction.y);
      rayHit.ray.dir_z = static_cast<float>(path.direction.z);
      rayHit.ray.time = 0.0f;
      rayHit.ray.tfar = std::numeric_limits<float>::infinity();
      rayHit.ray.mask = 0xFFFFFFFFu;
      rayHit.ray.id = 0;
      rayHit.ray.flags = 0;
      rayHit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      observer(rayHit);
    }
    for (RTCRayHit& rayHit : casts) rtcIntersect1(handle, &context, &rayHit);
    raysCast += casts.size();

    std::size_t kept = 0;
    for (std::size_t k = 0; k < live.size(); ++k) {
      Path path = live[k];
      const RTCRayHit& rayHit = casts[k];
      if (rayHit.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
        // Escaped: the far field sees its direction only.
        (path.direction.z < 0.0 ? balance.escapedDownward : balance.escapedUpward) += path.flux;
        const std::size_t cell = locator.cellOf(path.direction);
        if (cell != CellLocator::kOutside) cellFlux[cell] += path.flux;
        if (RecordedPath* r = record(path)) {
          r->escaped = true;
          r->escapeDirection = path.direction;
        }
        ended(path);
        continue;
      }
      const Vec3 point = path.origin + static_cast<double>(rayHit.ray.tfar) * path.direction;
      if (RecordedPath* r = record(path)) r->pointsMm.push_back(point);
      if (path.bounces == options.maxBounces) {
        balance.cutAtMaxBounces += path.flux;
        ended(path);
        continue;
      }
      // Face the normal towards the incoming ray; the back face may absorb.
      Vec3 normal = scene_.frontNormal(rayHit.hit.primID);
      if (glm::dot(path.direction, normal) >= 0.0) {
        normal = -normal;
        if (absorbingBack) {
          balance.absorbed += path.flux;
          ended(path);
          continue;
        }
      }
      // Scatter: a mirror needs no random numbers and no call.
      Vec3 newDirection;
      double weight;
      if (mirror) {
        if (!(mirrorReflectance > 0.0)) {
          balance.absorbed += path.flux;
          ended(path);
          continue;
        }
        newDirection = reflect(path.direction, normal);
        weight = mirrorReflectance;
      } else {
        const ScatterSample scattered = scatter(material_, path.direction, normal, path.rng);
        if (!scattered.scattered) {
          balance.absorbed += path.flux;
          ended(path);
          continue;
        }
        newDirection = scattered.direction;
        weight = scattered.weight;
      }
      const double newFlux = path.flux * weight;
      balance.absorbed += path.flux - newFlux;
      path.flux = newFlux;
      // Russian roulette on the throughput once enough scatterings have happened.
      if (path.bounces + 1 >= options.rouletteStartBounce) {
        const double survival = std::min(1.0, path.flux / fluxPerRay);
        if (survival < 1.0) {
          if (path.rng.uniform() >= survival) {
            balance.rouletteNet += path.flux;
            ended(path);
            continue;
          }
          balance.rouletteNet -= path.flux / survival - path.flux;
          path.flux /= survival;
        }
      }
      path.origin = point + offsetMm * normal;
      path.direction = newDirection;
      ++path.bounces;
      live[kept++] = path;
    }
    live.erase(live.begin() + static_cast<std::ptrdiff_t>(kept), live.end());
  }
  if constexpr (kRecord) {
    for (RecordedPath& finished : paths) tally.paths.push_back(std::move(finished));
  }
  tally.balance += balance;
  tally.raysCast += raysCast;
}

std::vector<LightTracer::CastRay> LightTracer::castRays(const TraceOptions& options, std::size_t maxRays) const {
  validateTraceOptions(options, "trace options");
  const double fluxPerRay = lamp_.emittedFlux() / static_cast<double>(options.rays);
  std::vector<CastRay> rays;
  rays.reserve(std::min<std::size_t>(maxRays, 2 * options.rays));
  auto collect = [&](const RTCRayHit& rayHit) {
    if (rays.size() < maxRays) {
      rays.push_back({{rayHit.ray.org_x, rayHit.ray.org_y, rayHit.ray.org_z},
                      {rayHit.ray.dir_x, rayHit.ray.dir_y, rayHit.ray.dir_z}});
    }
  };
  const CellLocator locator(options.grid);
  ChunkTally tally;
  tally.locator = &locator;
  for (const Chunk& chunk : chunksOf(options)) {
    if (rays.size() >= maxRays) break;
    tally.reset(options.grid.values.size());
    tracePaths<false>(chunk.begin, chunk.end, options, fluxPerRay, tally, collect);
  }
  return rays;
}

TraceResult LightTracer::trace(const TraceOptions& options) const {
  validateTraceOptions(options, "trace options");
  auto start = std::chrono::steady_clock::now();
  const std::size_t cells = options.grid.values.size();
  const std::size_t batches = static_cast<std::size_t>(options.batches);
  const double fluxPerRay = lamp_.emittedFlux() / static_cast<double>(options.rays);

  const std::vector<Chunk> chunks = chunksOf(options);
  std::vector<std::uint64_t> batchRays(batches, 0);
  for (const Chunk& chunk : chunks) batchRays[chunk.batch] += chunk.end - chunk.begin;

  std::vector<std::vector<double>> batchFlux(batches, std::vector<double>(cells, 0.0));
  TraceResult result;
  const CellLocator locator(options.grid);
  // A wave's tallies hold a grid each: on a fine grid fewer chunks a wave, so that they stay
  // within kWaveTallyCells cells in all (64 of a 3600 x 1801 grid took 3.3 GB; helper-73). The
  // sums are made in chunk order whatever the wave's size: the same far field bit for bit.
  // (At least a chunk a thread, so that every thread has work: a machine of many cores keeps its
  // speed on a fine grid, and the tallies' memory grows with the threads; helper-74.)
  const int threads = options.threads > 0 ? options.threads : defaultThreadCount();
  const std::size_t leastWave = std::min<std::size_t>(kWaveChunks, std::max<std::size_t>(2, static_cast<std::size_t>(threads)));
  const std::size_t waveChunks =
      std::clamp<std::size_t>(kWaveTallyCells / std::max<std::size_t>(cells, 1), leastWave, kWaveChunks);
  std::vector<ChunkTally> tallies(std::min(waveChunks, chunks.size()));
  for (ChunkTally& tally : tallies) tally.locator = &locator;
  // Waves of chunks traced in parallel, each reduced in chunk order (in the arena, so the
  // reduction's order never depends on the threads).
  runInThreadArena(threads, [&] {
    for (std::size_t waveBegin = 0; waveBegin < chunks.size(); waveBegin += waveChunks) {
      const std::size_t waveEnd = std::min(chunks.size(), waveBegin + waveChunks);
      tbb::parallel_for(
          tbb::blocked_range<std::size_t>(waveBegin, waveEnd, 1),
          [&](const tbb::blocked_range<std::size_t>& range) {
            for (std::size_t k = range.begin(); k != range.end(); ++k) {
              ChunkTally& tally = tallies[k - waveBegin];
              tally.reset(cells);
              traceChunk(chunks[k].begin, chunks[k].end, options, fluxPerRay, tally);
            }
          },
          tbb::simple_partitioner());
      for (std::size_t k = waveBegin; k < waveEnd; ++k) {
        const ChunkTally& tally = tallies[k - waveBegin];
        std::vector<double>& target = batchFlux[chunks[k].batch];
        for (std::size_t c = 0; c < cells; ++c) target[c] += tally.cellFlux[c];
        result.balance += tally.balance;
        result.raysCast += tally.raysCast;
        for (const RecordedPath& path : tally.paths) result.recordedPaths.push_back(path);
      }
      if (options.stopRequested && waveEnd < chunks.size() && options.stopRequested()) {
        throw Interrupted("the trace was stopped after " + std::to_string(chunks[waveEnd].begin) + " of " +
                          std::to_string(options.rays) + " paths");
      }
    }
  });

  // Intensities: the mean over all rays, and each batch scaled up to a full estimate.
  const std::vector<double> omega = cellSolidAngles(options.grid);
  result.farField = options.grid;
  result.farField.unit = IntensityUnit::Candela;
  std::fill(result.farField.values.begin(), result.farField.values.end(), 0.0);
  result.batchFarFields.assign(batches, result.farField);
  for (std::size_t b = 0; b < batches; ++b) {
    const double upscale = static_cast<double>(options.rays) / static_cast<double>(batchRays[b]);
    for (std::size_t c = 0; c < cells; ++c) {
      result.farField.values[c] += batchFlux[b][c] / omega[c];
      result.batchFarFields[b].values[c] = upscale * batchFlux[b][c] / omega[c];
    }
    correctPoles(result.batchFarFields[b]);
  }
  correctPoles(result.farField);

  // Standard error of the mean from the spread of the batch estimates.
  result.standardError = result.farField;
  const double batchCount = static_cast<double>(batches);
  for (std::size_t c = 0; c < cells; ++c) {
    double sumSquares = 0.0;
    for (std::size_t b = 0; b < batches; ++b) {
      double d = result.batchFarFields[b].values[c] - result.farField.values[c];
      sumSquares += d * d;
    }
    result.standardError.values[c] = std::sqrt(sumSquares / (batchCount * (batchCount - 1.0)));
  }
  result.paths = options.rays;
  result.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  tracedPaths.fetch_add(options.rays);
  return result;
}

namespace {

// A matrix's values at the target's cells (interpolated when the grids differ, as error2 does).
std::vector<double> valuesOnGrid(const CGammaMatrix& matrix, const CGammaMatrix& grid) {
  if (matrix.sameGrid(grid)) return matrix.values;
  std::vector<double> values(grid.values.size());
  for (std::size_t i = 0; i < grid.cCount(); ++i)
    for (std::size_t j = 0; j < grid.gammaCount(); ++j)
      values[i * grid.gammaCount() + j] = interpolate(matrix, grid.cAngles[i], grid.gammaAngles[j]);
  return values;
}

}  // namespace

// The bar is the standard deviation of E = Error_2 over seeds, from the B batches alone.
// Write d = I − T (the far field against the target, W the cells' solid angles) and Σ for the
// covariance of I's noise; with I Gaussian, E² = dᵀWd has Var(E²) = 4 bᵀWΣWb + 2 tr((WΣ)²)
// about its mean, b = E[d] (the noise-free misfit), and Var(E) ≈ Var(E²) / 4E². From the batches'
// deviations δ_k = I_k − I (each a full estimate, covariance BΣ): Σ̂ = Σ_k δ_k δ_kᵀ / (B(B − 1));
// dᵀWΣ̂Wd estimates bᵀWΣWb + tr((WΣ)²) (I and Σ̂ independent), and the Wishart moments give
// tr((WΣ)²) unbiased as [tr((WA)²) − tr(WA)² / n] / ((n + 2)(n − 1)) / B², A = Σ_k δ_k δ_kᵀ,
// n = B − 1 (over more than 64 batches, from 64 or fewer equal groups of them, as the sum is
// over pairs). So far from the target the bar is the delta method's (the batch means' there), and
// near the noise floor it is the spread of a chi-like norm, where the spread of the batches' own
// Error_2 (each with B times the noise) misjudges it: 0.83 of the seeds' spread on a traced
// design of coarse paper-A against a traced target (this estimate 0.96, 48 seeds). Its mean
// runs ~3 % low (the square root of a B − 1 degrees-of-freedom estimate); with B = 2 the noise
// term cannot be estimated and the bar is the delta method's, up to √2 high at the floor.
Error2WithBar error2Estimate(const TraceResult& result, const CGammaMatrix& target) {
  Error2WithBar estimate;
  estimate.error2 = error2(result.farField, target);
  const std::size_t batches = result.batchFarFields.size();
  if (batches >= 2) {
    const std::vector<double> omega = cellSolidAngles(target);
    const std::vector<double> mean = valuesOnGrid(result.farField, target);
    const std::size_t cells = mean.size();
    std::vector<std::vector<double>> deviations(batches);
    for (std::size_t k = 0; k < batches; ++k) {
      deviations[k] = valuesOnGrid(result.batchFarFields[k], target);
      for (std::size_t c = 0; c < cells; ++c) deviations[k][c] -= mean[c];
    }
    const double count = static_cast<double>(batches), dof = count - 1.0;
    auto form = [&](const std::vector<double>& u, const std::vector<double>& v) {
      double sum = 0.0;
      for (std::size_t c = 0; c < cells; ++c) sum += omega[c] * u[c] * v[c];
      return sum;
    };
    // dᵀWΣ̂Wd = Σ_k (Σ_c ω_c d_c δ_kc)² / (B(B − 1)), and tr(WΣ̂) = Σ_k δ_kᵀWδ_k / (B(B − 1)).
    std::vector<double> misfit(cells);
    for (std::size_t c = 0; c < cells; ++c) misfit[c] = mean[c] - target.values[c];
    double misfitForm = 0.0, noiseTrace = 0.0;
    for (const std::vector<double>& deviation : deviations) {
      const double projection = form(misfit, deviation);
      misfitForm += projection * projection;
      noiseTrace += form(deviation, deviation);
    }
    misfitForm /= count * dof;
    noiseTrace /= count * dof;
    // tr((WA)²) = Σ_gh (δ_gᵀWδ_h)² and tr(WA) = Σ_g δ_gᵀWδ_g over G groups of `size` batches
    // (group means: covariance BΣ / size, so tr((WΣ)²) = (size / B)² tr((W S_G)²)).
    double noiseForm = 0.0;
    const std::size_t size = (batches + 63) / 64, groups = batches / size;
    if (groups >= 3) {
      std::vector<std::vector<double>> grouped(groups, std::vector<double>(cells, 0.0));
      std::vector<double> groupMean(cells, 0.0);
      for (std::size_t g = 0; g < groups; ++g) {
        for (std::size_t k = g * size; k < (g + 1) * size; ++k)
          for (std::size_t c = 0; c < cells; ++c) grouped[g][c] += deviations[k][c] / static_cast<double>(size);
        for (std::size_t c = 0; c < cells; ++c) groupMean[c] += grouped[g][c] / static_cast<double>(groups);
      }
      for (std::vector<double>& group : grouped)
        for (std::size_t c = 0; c < cells; ++c) group[c] -= groupMean[c];
      double traceSquare = 0.0, trace = 0.0;
      for (std::size_t g = 0; g < groups; ++g) {
        for (std::size_t h = g; h < groups; ++h) {
          const double product = form(grouped[g], grouped[h]);
          traceSquare += (g == h ? 1.0 : 2.0) * product * product;
          if (g == h) trace += product;
        }
      }
      const double n = static_cast<double>(groups) - 1.0, scale = static_cast<double>(size) / count;
      noiseForm = std::max(0.0, (traceSquare - trace * trace / n) / ((n + 2.0) * (n - 1.0)) * scale * scale);
    }
    // Below half the noise's own share the estimate is its own noise (at the floor, with a
    // beam's few noisy cells, 8 % of seeds would give no bar at all): held there.
    const double varianceOfSquare = std::max(4.0 * misfitForm - 2.0 * noiseForm, 0.5 * noiseForm);
    // E² lies near its noise's share tr(WΣ) or above, unless the target shares the far field's
    // noise (the very trace it was made from, E = 0): there half that share stands for it.
    const double square = std::max(estimate.error2 * estimate.error2, 0.5 * noiseTrace);
    if (square > 0.0) estimate.error2Bar = std::sqrt(varianceOfSquare / square) / 2.0;
  }
  CGammaMatrix zero = target;
  std::fill(zero.values.begin(), zero.values.end(), 0.0);
  const double norm = error2(zero, target);
  if (norm > 0.0) {
    estimate.relative = estimate.error2 / norm;
    estimate.relativeBar = estimate.error2Bar / norm;
  }
  return estimate;
}

TraceResult traceFarField(const TriangleMeshView& mesh, const Lamp& lamp, const Material& material,
                          const TraceOptions& options) {
  Scene scene(mesh, SceneOptions{.dynamic = false});
  LampSampler sampler(lamp);
  LightTracer tracer(scene, sampler, material);
  return tracer.trace(options);
}

}  // namespace reflector
