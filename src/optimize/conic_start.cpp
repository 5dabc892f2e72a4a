#include "optimize/conic_start.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <tbb/task_group.h>

#include "optimize/alternatives.h"

namespace reflector {

namespace {
constexpr double kConicScale = 0.02;  // k per unit of the searched parameter (σ0 10 → Δk 0.2; conic_start.h)
constexpr double kSigma0 = 10.0;

// The border's half-extents along x and y (mm).
Vec2 halfExtents(const Lattice& lattice) {
  const Bounds2& bounds = lattice.bounds();
  return {0.5 * (bounds.max.x - bounds.min.x), 0.5 * (bounds.max.y - bounds.min.y)};
}

// The searched parameters of each symmetry, scaled (see conic_start.h).
std::vector<double> toParameters(const Biconic& s, SymmetryKind kind) {
  switch (kind) {
    case SymmetryKind::Rotational: return {s.vertexHeightMm, s.sagXMm, s.conicX / kConicScale};
    case SymmetryKind::Biaxial:
      return {s.vertexHeightMm, s.sagXMm, s.sagYMm, s.conicX / kConicScale, s.conicY / kConicScale};
    case SymmetryKind::Bilateral:
      return {s.vertexHeightMm, s.sagXMm, s.sagYMm, s.conicX / kConicScale, s.conicY / kConicScale, s.vertexXMm};
    case SymmetryKind::None: break;
  }
  return {s.vertexHeightMm, s.sagXMm, s.sagYMm, s.conicX / kConicScale, s.conicY / kConicScale, s.vertexXMm, s.vertexYMm};
}

Biconic fromParameters(const std::vector<double>& p, SymmetryKind kind, Vec2 extents) {
  Biconic s;
  s.vertexHeightMm = p[0];
  s.sagXMm = p[1];
  if (kind == SymmetryKind::Rotational) {
    s.sagYMm = p[1] * (extents.y * extents.y) / (extents.x * extents.x);  // the same curvature
    s.conicX = s.conicY = p[2] * kConicScale;
    return s;
  }
  s.sagYMm = p[2];
  s.conicX = p[3] * kConicScale;
  s.conicY = p[4] * kConicScale;
  if (p.size() > 5) s.vertexXMm = p[5];
  if (p.size() > 6) s.vertexYMm = p[6];
  return s;
}
}  // namespace

std::vector<double> biconicHeights(const Lattice& lattice, const Biconic& surface, Vec2 axis, double caseHeightMm) {
  const Vec2 extents = halfExtents(lattice);
  const double cx = surface.sagXMm / (extents.x * extents.x), cy = surface.sagYMm / (extents.y * extents.y);
  std::vector<double> heights(lattice.pointCount(), 0.0);
  for (std::size_t index : lattice.freeIndices()) {
    const Vec2 p = lattice.point(index);
    const double x = p.x - axis.x - surface.vertexXMm, y = p.y - axis.y - surface.vertexYMm;
    const double numerator = cx * x * x + cy * y * y;
    const double argument = 1.0 - (1.0 + surface.conicX) * cx * cx * x * x - (1.0 + surface.conicY) * cy * cy * y * y;
    const double sag = numerator / (1.0 + std::sqrt(std::max(0.0, argument)));
    heights[index] = std::clamp(surface.vertexHeightMm - sag, 0.0, caseHeightMm);
  }
  return heights;
}

ConicStartResult conicStart(Evaluator& evaluator, const ParameterMap& map, const ConicStartOptions& options,
                            const std::function<bool()>& stop, const std::function<std::unique_ptr<Evaluator>()>& makeEvaluator) {
  const Lattice& lattice = evaluator.lattice();
  const SymmetryKind kind = map.kind();
  const double h = options.caseHeightMm;
  const Vec2 extents = halfExtents(lattice);
  ConicStartResult result;
  auto heightsOf = [&](const std::vector<double>& parameters) {
    return map.symmetrize(biconicHeights(lattice, fromParameters(parameters, kind, extents), options.axis, h));
  };
  Objective objective = [&](const std::vector<double>& parameters, std::uint64_t rays, std::uint64_t seed) {
    return evaluator.evaluateHeights(heightsOf(parameters), rays, seed);
  };
  auto stopped = [&] { return stop && stop(); };

  // 1. The grid, under the grid smoothing.
  evaluator.setSmoothing(options.gridSmoothingDeg);
  std::vector<std::pair<double, std::vector<double>>> grid;
  const std::vector<double> vertexHeights{0.25 * h, 0.5 * h, 0.75 * h, h};
  const std::vector<double> sags{-0.5 * h, 0.0, 0.5 * h, h, 1.5 * h};
  const std::vector<double> conics{-2.0, 0.0, 2.0};
  auto consider = [&](const Biconic& surface) {
    if (result.stopped || result.evaluations >= options.maxEvaluations) return;
    if (stopped()) {
      result.stopped = true;
      return;
    }
    std::vector<double> parameters = toParameters(surface, kind);
    grid.emplace_back(objective(parameters, options.rays, options.seed).errorUsed, std::move(parameters));
    ++result.evaluations;
  };
  for (double z0 : vertexHeights) {
    for (double sagX : sags) {
      for (double conicX : conics) {
        if (kind == SymmetryKind::Rotational) {
          consider({z0, sagX, sagX * (extents.y * extents.y) / (extents.x * extents.x), conicX, conicX, 0.0, 0.0});
          continue;
        }
        for (double sagY : sags) {
          for (double conicY : conics) consider({z0, sagX, sagY, conicX, conicY, 0.0, 0.0});
        }
      }
    }
  }
  result.gridSize = grid.size();
  std::stable_sort(grid.begin(), grid.end(), [](const auto& a, const auto& b) { return a.first < b.first; });

  // 2. IPOP-CMA-ES runs under the schedule from the best grid point, `parallel` at a time (one
  // evaluator each; a run's result depends on its index only); 3. the best plain one wins.
  struct StartResult {
    std::vector<double> parameters;
    Evaluation plain;
    std::uint64_t evaluations = 0;
    bool stopped = false;
  };
  // cap: the run's share of the evaluation budget (a share, so the result stays deterministic).
  auto runStart = [&](Evaluator& on, std::size_t start, std::uint64_t cap) {
    StartResult out;
    Objective startObjective = [&](const std::vector<double>& parameters, std::uint64_t rays, std::uint64_t seed) {
      return on.evaluateHeights(heightsOf(parameters), rays, seed);
    };
    std::vector<double> parameters = grid.front().second;
    for (std::size_t stage = 0; stage < options.schedule.size() && !out.stopped; ++stage) {
      if (out.evaluations + 1 >= cap) break;
      on.setSmoothing(options.schedule[stage]);
      SearchOptions search;
      search.stepMm = kSigma0;
      search.maxEvaluations = std::min(options.evaluationsPerStage, cap - out.evaluations - 1);
      search.rays = options.rays;
      search.seed = options.seed + 7919 * start + stage;
      search.caseHeightMm = h;
      SearchResult found = runAlternative(OptimizerAlgorithm::Continuation, startObjective, parameters, search, stop);
      out.evaluations += found.evaluations;
      out.stopped = found.stopped;
      parameters = std::move(found.parameters);
    }
    on.setSmoothing(0.0);
    out.plain = startObjective(parameters, options.rays, options.seed);
    ++out.evaluations;
    out.parameters = std::move(parameters);
    return out;
  };
  const std::size_t parallel = static_cast<std::size_t>(std::max(1, options.parallel));
  std::vector<std::unique_ptr<Evaluator>> helpers;
  for (std::size_t k = 1; k < parallel && makeEvaluator; ++k) {
    helpers.push_back(makeEvaluator());
    helpers.back()->setLattice(lattice);
  }
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> bestParameters = grid.empty() ? toParameters(Biconic{0.5 * h}, kind) : grid.front().second;
  const std::size_t starts = std::min<std::size_t>(grid.size(), static_cast<std::size_t>(std::max(1, options.starts)));
  for (std::size_t first = 0; first < starts && !result.stopped; first += helpers.size() + 1) {
    const std::size_t count = std::min(helpers.size() + 1, starts - first);
    if (result.evaluations + count >= options.maxEvaluations) break;
    const std::uint64_t cap = (options.maxEvaluations - result.evaluations) / count;
    std::vector<StartResult> batch(count);
    tbb::task_group group;
    for (std::size_t k = 1; k < count; ++k) group.run([&, k, cap] { batch[k] = runStart(*helpers[k - 1], first + k, cap); });
    batch[0] = runStart(evaluator, first, cap);
    group.wait();
    for (std::size_t k = 0; k < count; ++k) {
      result.evaluations += batch[k].evaluations;
      // A start cut short is kept only when nothing else is there.
      if (batch[k].stopped && std::isfinite(best)) continue;
      result.stopped = result.stopped || batch[k].stopped;
      if (batch[k].plain.errorUsed < best) {
        best = batch[k].plain.errorUsed;
        bestParameters = batch[k].parameters;
        result.evaluation = std::move(batch[k].plain);
      }
      result.startsRun = first + k + 1;
    }
    if (best <= options.goodEnough || result.evaluations >= options.maxEvaluations) break;
  }
  std::uint64_t extraEvaluations = 0, extraRays = 0;
  for (const auto& helper : helpers) {
    extraEvaluations += helper->evaluations();
    extraRays += helper->raysTraced();
  }
  evaluator.setCounters(evaluator.evaluations() + extraEvaluations, evaluator.raysTraced() + extraRays);
  evaluator.setSmoothing(0.0);
  if (!std::isfinite(best)) {
    result.evaluation = objective(bestParameters, options.rays, options.seed);
    ++result.evaluations;
  }
  result.surface = fromParameters(bestParameters, kind, extents);
  result.heights = heightsOf(bestParameters);
  return result;
}

}  // namespace reflector
