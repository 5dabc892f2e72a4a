#include "optimize/conic_start.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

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

// Closed biconics: the parameters are z0 and, per axis, 100 t (closedBiconic).
constexpr double kClosedScale = 0.01;  // t per unit of the searched parameter (σ0 10 → Δt 0.1)

Biconic fromClosedParameters(const std::vector<double>& p, SymmetryKind kind, Vec2 extents) {
  if (kind != SymmetryKind::Rotational) return closedBiconic(p[0], p[1] * kClosedScale, p[2] * kClosedScale, extents);
  // One curvature for both axes: closed along x.
  Biconic s = closedBiconic(p[0], p[1] * kClosedScale, 0.0, extents);
  s.sagYMm = s.sagXMm * (extents.y * extents.y) / (extents.x * extents.x);
  s.conicY = s.conicX;
  return s;
}

Biconic fromParameters(const std::vector<double>& p, SymmetryKind kind, Vec2 extents, bool closed = false) {
  if (closed) return fromClosedParameters(p, kind, extents);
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

Biconic closedBiconic(double vertexHeightMm, double closingX, double closingY, Vec2 halfExtentsMm) {
  // With sag s = c w² at the half-extent w, z(w) = z0 − s / (1 + √(1 − (1 + k) s² / w²)) = 0
  // holds for s = z0 (1 + |t|) when (1 + k) s² / w² = 1 − t².
  Biconic s;
  s.vertexHeightMm = vertexHeightMm;
  s.sagXMm = vertexHeightMm * (1.0 + std::abs(closingX));
  s.sagYMm = vertexHeightMm * (1.0 + std::abs(closingY));
  if (!(vertexHeightMm > 0.0)) return s;
  s.conicX = (1.0 - closingX * closingX) * halfExtentsMm.x * halfExtentsMm.x / (s.sagXMm * s.sagXMm) - 1.0;
  s.conicY = (1.0 - closingY * closingY) * halfExtentsMm.y * halfExtentsMm.y / (s.sagYMm * s.sagYMm) - 1.0;
  return s;
}

std::size_t biconicParameterCount(SymmetryKind kind, bool closed) {
  if (closed) return kind == SymmetryKind::Rotational ? 2 : 3;
  return toParameters(Biconic{}, kind).size();
}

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
  const Lattice lattice = evaluator.lattice();  // a copy: the stages may set other lattices
  // The budget less one: a search the budget cuts before its heats ends with one plain
  // evaluation of the grid's best (below), which must fit in options.maxEvaluations too.
  const std::uint64_t budget = options.maxEvaluations > 0 ? options.maxEvaluations - 1 : 0;
  const ParameterMap gridMap(lattice, map.kind(), map.axis());  // on the copy (map may refer to the evaluator's lattice)
  const SymmetryKind kind = map.kind();
  const double h = options.caseHeightMm;
  const Vec2 extents = halfExtents(lattice);
  ConicStartResult result;
  // What a cut start with these options did (skipped here, counted as run), and what this one
  // does whole (result.state, handed to phaseDone as it grows).
  const ConicStartState* resume = options.resume && !options.resume->empty() ? options.resume : nullptr;
  ConicStartState& state = result.state;
  std::uint64_t restoredEvaluations = 0, restoredRays = 0;
  auto phaseDone = [&] {
    if (options.phaseDone) options.phaseDone(state);
  };
  auto countRestored = [&](std::uint64_t evaluations, std::uint64_t rays) {
    result.evaluations += evaluations;
    restoredEvaluations += evaluations;
    restoredRays += rays;
  };
  const std::size_t stageCount = options.schedule.size();
  if (!options.stageLattices.empty() && options.stageLattices.size() != stageCount) {
    throw std::invalid_argument("conicStart: stageLattices needs one lattice per stage of the schedule");
  }
  if (!options.stageEvaluations.empty() && options.stageEvaluations.size() != stageCount) {
    throw std::invalid_argument("conicStart: stageEvaluations needs one budget per stage of the schedule");
  }
  if (!options.stageSigma0.empty() && options.stageSigma0.size() != stageCount) {
    throw std::invalid_argument("conicStart: stageSigma0 needs one step per stage of the schedule");
  }
  // Stage s's lattice and map (the grid's when stageLattices is empty); the last stage's holds the result.
  std::vector<ParameterMap> stageMaps;
  for (const Lattice& stageLattice : options.stageLattices) stageMaps.emplace_back(stageLattice, kind, map.axis());
  auto latticeOf = [&](std::size_t stage) -> const Lattice& {
    return options.stageLattices.empty() ? lattice : options.stageLattices[stage];
  };
  auto mapOf = [&](std::size_t stage) -> const ParameterMap& { return stageMaps.empty() ? gridMap : stageMaps[stage]; };
  auto evaluationsOf = [&](std::size_t stage) {
    return options.stageEvaluations.empty() ? options.evaluationsPerStage : options.stageEvaluations[stage];
  };
  auto useLattice = [](Evaluator& on, const Lattice& target) {
    if (on.lattice().nx() != target.nx() || on.lattice().ny() != target.ny()) on.setLattice(target);
  };
  const std::size_t lastStage = stageCount == 0 ? 0 : stageCount - 1;
  auto heightsOn = [&](const std::vector<double>& parameters, bool closed, const Lattice& on, const ParameterMap& onMap) {
    return onMap.symmetrizeWithin(biconicHeights(on, fromParameters(parameters, kind, extents, closed), options.axis, h), 0.0, h);
  };
  auto evaluateOn = [&](Evaluator& on, const std::vector<double>& parameters, bool closed) {
    return on.evaluateHeights(heightsOn(parameters, closed, lattice, gridMap), options.rays, options.seed);
  };
  auto stopped = [&] { return stop && stop(); };
  // The split under smoothing, and the evaluators' own for plain evaluations.
  const FastOptions plainSplit = evaluator.fastOptions();
  double gammaStepDeg = 180.0;  // the target grid's smallest γ step, FastOptions::footprintCells' unit
  const std::vector<double>& gammas = evaluator.target().gammaAngles;
  for (std::size_t j = 1; j < gammas.size(); ++j) gammaStepDeg = std::min(gammaStepDeg, gammas[j] - gammas[j - 1]);
  auto useSplit = [&](Evaluator& on, double sigmaDeg) {
    if (sigmaDeg > 0.0 && options.smoothedFootprint > 0.0 && gammaStepDeg > 0.0) {
      on.setFastSplit(plainSplit.subdivision, options.smoothedFootprint * sigmaDeg / gammaStepDeg);
    } else {
      on.setFastSplit(plainSplit.subdivision, plainSplit.footprintCells);
    }
  };

  // 1. The grid, under the grid smoothing.
  evaluator.setSmoothing(options.gridSmoothingDeg);
  useSplit(evaluator, options.gridSmoothingDeg);
  std::vector<std::pair<double, std::vector<double>>> grid;
  const std::vector<double> vertexHeights{0.25 * h, 0.5 * h, 0.75 * h, h};
  const std::vector<double> sags{-0.5 * h, 0.0, 0.5 * h, h, 1.5 * h};
  const std::vector<double> conics{-2.0, 0.0, 2.0};
  auto consider = [&](const Biconic& surface) {
    if (result.stopped || result.evaluations >= budget) return;
    if (stopped()) {
      result.stopped = true;
      return;
    }
    std::vector<double> parameters = toParameters(surface, kind);
    grid.emplace_back(evaluateOn(evaluator, parameters, false).errorUsed, std::move(parameters));
    ++result.evaluations;
  };
  const std::size_t gridSeeds = static_cast<std::size_t>(std::max(1, options.gridSeeds));
  if (resume && resume->gridDone) {
    // Done whole by the cut start: its best points (all the heats read) and what it took.
    for (const ConicStartGridPoint& point : resume->gridBest) grid.emplace_back(point.value, point.parameters);
    result.gridSize = resume->gridSize;
    countRestored(resume->gridEvaluations, resume->gridRays);
    state.gridDone = true;
    state.gridSize = resume->gridSize;
    state.gridBest = resume->gridBest;
    state.gridEvaluations = resume->gridEvaluations;
    state.gridRays = resume->gridRays;
  } else {
    const std::uint64_t evaluationsBefore = result.evaluations, raysBefore = evaluator.raysTraced();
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
    if (!result.stopped) {
      state.gridDone = true;
      state.gridSize = grid.size();
      for (std::size_t k = 0; k < std::min(grid.size(), gridSeeds); ++k) state.gridBest.push_back({grid[k].first, grid[k].second});
      state.gridEvaluations = result.evaluations - evaluationsBefore;
      state.gridRays = evaluator.raysTraced() - raysBefore;
      phaseDone();
    }
  }
  auto report = [&](const char* phase, std::size_t done, std::size_t total, double best, double sigmaDeg, const Lattice& on) {
    if (options.progress) options.progress({phase, done, total, best, sigmaDeg, on.nx(), on.ny()});
  };
  if (!grid.empty()) {
    report("grid", result.gridSize, kind == SymmetryKind::Rotational ? 60 : 900, grid.front().first, options.gridSmoothingDeg, lattice);
  }

  // 2. Heats: `starts` IPOP-CMA-ES runs of the schedule's first stage, from the best gridSeeds
  // grid points in turn, differing in their seeds; the finalists (the best heats) run the rest of the schedule; 3. the
  // best plain one wins. Runs go `parallel` at a time, one evaluator each; a run's result
  // depends on its index only.
  // A run as a cut start records it (ConicStartRun: its parameters, value and counts), with
  // its plain evaluation (finalists; empty when a cut start ran it) and whether a stop cut it.
  struct Run : ConicStartRun {
    Run() { value = std::numeric_limits<double>::infinity(); }  // (Error_used at the last stage run)
    explicit Run(const ConicStartRun& done) : ConicStartRun(done) {}
    Evaluation plainEvaluation;
    bool stopped = false;
  };
  // Stages [first, last) from parameters; cap: the run's share of the evaluation budget (a
  // share, so the result stays deterministic); plain: end with the plain evaluation.
  auto runStages = [&](Evaluator& on, std::size_t index, std::vector<double> parameters, bool closed, std::size_t first,
                       std::size_t last, std::uint64_t cap, bool plain, std::uint64_t stageEvaluations = 0) {
    Run out;
    out.closed = closed;
    const std::uint64_t raysBefore = on.raysTraced();
    std::size_t current = first;  // the stage whose lattice `on` is set to
    Objective onObjective = [&](const std::vector<double>& q, std::uint64_t rays, std::uint64_t seed) {
      return on.evaluateHeights(heightsOn(q, closed, latticeOf(current), mapOf(current)), rays, seed);
    };
    for (std::size_t stage = first; stage < last && !out.stopped; ++stage) {
      if (out.evaluations + 1 >= cap) break;
      current = stage;
      useLattice(on, latticeOf(stage));
      on.setSmoothing(options.schedule[stage]);
      useSplit(on, options.schedule[stage]);
      SearchOptions search;
      search.stepMm = options.stageSigma0.empty() ? kSigma0 : options.stageSigma0[stage];
      search.maxEvaluations = std::min(stageEvaluations > 0 ? stageEvaluations : evaluationsOf(stage), cap - out.evaluations - 1);
      search.rays = options.rays;
      search.seed = options.seed + 7919 * index + stage;
      search.caseHeightMm = h;
      SearchResult found = runAlternative(OptimizerAlgorithm::Continuation, onObjective, parameters, search, stop);
      out.evaluations += found.evaluations;
      out.stopped = found.stopped;
      out.value = found.evaluation.errorUsed;
      parameters = std::move(found.parameters);
    }
    on.setSmoothing(0.0);
    useSplit(on, 0.0);
    current = last - 1;  // the plain value is taken on the lattice the result is on
    useLattice(on, latticeOf(current));
    if (plain) {
      out.plainEvaluation = onObjective(parameters, options.rays, options.seed);
      out.value = out.plainEvaluation.errorUsed;
      out.plain = true;
      ++out.evaluations;
    }
    out.parameters = std::move(parameters);
    out.rays = on.raysTraced() - raysBefore;
    return out;
  };
  const std::size_t parallel = static_cast<std::size_t>(std::max(1, options.parallel));
  std::vector<std::unique_ptr<Evaluator>> helpers;
  for (std::size_t k = 1; k < parallel && makeEvaluator; ++k) {
    helpers.push_back(makeEvaluator());
    helpers.back()->setLattice(lattice);
    helpers.back()->setFastSplit(plainSplit.subdivision, plainSplit.footprintCells);
  }
  // Runs job(evaluator, i, cap) for i < count in groups of helpers.size() + 1; stops early on a
  // stop request or when the budget cannot give each run of a group two evaluations. The runs
  // a cut start did (from) come first, as run; each group done whole is added to done.
  auto inGroups = [&](std::size_t count, const std::function<Run(Evaluator&, std::size_t, std::uint64_t)>& job,
                      const std::function<void(const std::vector<Run>&)>& after, const std::vector<ConicStartRun>* from,
                      std::vector<ConicStartRun>& done) {
    std::vector<Run> runs;
    if (from) {
      for (std::size_t k = 0; k < std::min(from->size(), count); ++k) {
        runs.emplace_back((*from)[k]);
        countRestored(runs.back().evaluations, runs.back().rays);
        done.push_back((*from)[k]);
      }
      if (!runs.empty()) after(runs);
    }
    for (std::size_t first = runs.size(); first < count && !result.stopped; first += helpers.size() + 1) {
      const std::size_t group = std::min(helpers.size() + 1, count - first);
      if (result.evaluations + 2 * group >= budget) break;
      const std::uint64_t cap = (budget - result.evaluations) / group;
      std::vector<Run> batch(group);
      tbb::task_group tasks;
      for (std::size_t k = 1; k < group; ++k) tasks.run([&, k, cap] { batch[k] = job(*helpers[k - 1], first + k, cap); });
      batch[0] = job(evaluator, first, cap);
      tasks.wait();
      bool whole = true;
      for (Run& run : batch) {
        result.evaluations += run.evaluations;
        result.stopped = result.stopped || run.stopped;
        whole = whole && !run.stopped;
        runs.push_back(std::move(run));
      }
      if (whole) {
        for (std::size_t k = runs.size() - group; k < runs.size(); ++k) done.push_back(static_cast<const ConicStartRun&>(runs[k]));
        phaseDone();
      }
      after(runs);
    }
    return runs;
  };
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> bestParameters = grid.empty() ? toParameters(Biconic{0.5 * h}, kind) : grid.front().second;
  bool bestClosed = false;
  if (!grid.empty() && !options.schedule.empty()) {
    const std::size_t stages = options.schedule.size();
    const std::size_t seeds = std::min(grid.size(), gridSeeds);
    auto lowest = [](const std::vector<Run>& runs) {
      double value = std::numeric_limits<double>::infinity();
      for (const Run& run : runs) value = std::min(value, run.value);
      return value;
    };
    const std::size_t heatCount = static_cast<std::size_t>(std::max(1, options.starts));
    std::vector<Run> heats = inGroups(
        heatCount,
        [&](Evaluator& on, std::size_t i, std::uint64_t cap) {
          return runStages(on, i, grid[i % seeds].second, false, 0, 1, cap, stages == 1);
        },
        [&](const std::vector<Run>& done) {
          report("heats", done.size(), heatCount, lowest(done), stages == 1 ? 0.0 : options.schedule[0], latticeOf(0));
        },
        resume ? &resume->heats : nullptr, state.heats);
    result.startsRun = heats.size();
    std::vector<std::size_t> order(heats.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return heats[x].value < heats[y].value; });
    order.resize(std::min(order.size(), static_cast<std::size_t>(std::max(1, options.finalists))));
    std::vector<Run> finals =
        stages == 1 ? std::vector<Run>{}
                    : inGroups(
                          order.size(),
                          [&](Evaluator& on, std::size_t i, std::uint64_t cap) {
                            return runStages(on, order[i], heats[order[i]].parameters, false, 1, stages, cap, true);
                          },
                          [&](const std::vector<Run>& done) {
                            report("finals", done.size(), order.size(), lowest(done), 0.0, latticeOf(lastStage));
                          },
                          resume ? &resume->finals : nullptr, state.finals);
    if (stages == 1) {
      for (std::size_t i : order) finals.push_back(std::move(heats[i]));
    }
    // 4. Closed biconics: a grid of their own under the grid smoothing, then closedRuns runs
    // of the whole schedule from its best points.
    double finalsBest = std::numeric_limits<double>::infinity();
    for (const Run& run : finals) {
      if (run.plain) finalsBest = std::min(finalsBest, run.value);
    }
    if (options.closedRuns > 0 && !result.stopped && !(finalsBest <= options.goodEnough)) {
      std::vector<std::pair<double, std::vector<double>>> closedGrid;
      const std::size_t closedKept = static_cast<std::size_t>(options.closedRuns);  // the points the runs start from
      if (resume && resume->closedGridDone) {
        for (const ConicStartGridPoint& point : resume->closedGridBest) closedGrid.emplace_back(point.value, point.parameters);
        countRestored(resume->closedGridEvaluations, resume->closedGridRays);
        state.closedGridDone = true;
        state.closedGridBest = resume->closedGridBest;
        state.closedGridEvaluations = resume->closedGridEvaluations;
        state.closedGridRays = resume->closedGridRays;
      } else {
        evaluator.setSmoothing(options.gridSmoothingDeg);
        useSplit(evaluator, options.gridSmoothingDeg);
        useLattice(evaluator, lattice);
        const std::uint64_t evaluationsBefore = result.evaluations, raysBefore = evaluator.raysTraced();
        const std::vector<double> closings{0.0, 25.0, 50.0, 100.0};  // 100 t
        for (int step = 2; step <= 10 && !result.stopped; ++step) {
          const double z0 = 0.1 * step * h;
          for (double tX : closings) {
            for (double tY : kind == SymmetryKind::Rotational ? std::vector<double>{0.0} : closings) {
              if (result.evaluations >= budget) break;
              if (stopped()) {
                result.stopped = true;
                break;
              }
              std::vector<double> parameters{z0, tX};
              if (kind != SymmetryKind::Rotational) parameters.push_back(tY);
              closedGrid.emplace_back(evaluateOn(evaluator, parameters, true).errorUsed, std::move(parameters));
              ++result.evaluations;
            }
          }
        }
        std::stable_sort(closedGrid.begin(), closedGrid.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
        if (!result.stopped) {
          state.closedGridDone = true;
          for (std::size_t k = 0; k < std::min(closedGrid.size(), closedKept); ++k) {
            state.closedGridBest.push_back({closedGrid[k].first, closedGrid[k].second});
          }
          state.closedGridEvaluations = result.evaluations - evaluationsBefore;
          state.closedGridRays = evaluator.raysTraced() - raysBefore;
          phaseDone();
        }
      }
      const std::size_t closedCount = closedGrid.empty() ? 0 : closedKept;
      std::vector<Run> closed = inGroups(
          closedCount,
          [&](Evaluator& on, std::size_t i, std::uint64_t cap) {
            return runStages(on, heatCount + i, closedGrid[i % closedGrid.size()].second, true, 0, stages, cap, true,
                             options.closedEvaluationsPerStage);
          },
          [&](const std::vector<Run>& done) { report("closed", done.size(), closedCount, lowest(done), 0.0, latticeOf(lastStage)); },
          resume ? &resume->closedRuns : nullptr, state.closedRuns);
      for (Run& run : closed) finals.push_back(std::move(run));
    }
    for (Run& run : finals) {
      if (!run.plain || run.value >= best) continue;
      best = run.value;
      bestParameters = run.parameters;
      bestClosed = run.closed;
      result.evaluation = std::move(run.plainEvaluation);  // (empty when a cut start ran it: evaluated again below)
    }
    // Cut during the heats (a stop or the clock; no finals ran): the heat that had got lowest
    // is the result, not the grid's best point, so a run whose clock ends here is handed what
    // the conic start had found (measured: a 64 × 64 rotational run cut in its heats at 20 s
    // was handed a grid point worse than its start, and ended at the start).
    if (!std::isfinite(best) && result.stopped) {
      const Run* lowestHeat = nullptr;
      for (const Run& run : heats) {
        if (std::isfinite(run.value) && !run.parameters.empty() && (!lowestHeat || run.value < lowestHeat->value)) {
          lowestHeat = &run;
        }
      }
      if (lowestHeat) {
        bestParameters = lowestHeat->parameters;
        bestClosed = lowestHeat->closed;
      }
    }
  }
  std::uint64_t extraEvaluations = 0, extraRays = 0;
  for (const auto& helper : helpers) {
    extraEvaluations += helper->evaluations();
    extraRays += helper->raysTraced();
  }
  evaluator.setCounters(evaluator.evaluations() + extraEvaluations + restoredEvaluations,
                        evaluator.raysTraced() + extraRays + restoredRays);
  evaluator.setSmoothing(0.0);
  useSplit(evaluator, 0.0);
  useLattice(evaluator, latticeOf(lastStage));
  result.heights = heightsOn(bestParameters, bestClosed, latticeOf(lastStage), mapOf(lastStage));
  if (!std::isfinite(best)) {
    result.evaluation = evaluator.evaluateHeights(result.heights, options.rays, options.seed);
    ++result.evaluations;
  } else if (result.evaluation.farField.values.empty()) {
    // The winner was run by the cut start: its plain evaluation again, as it was made (the same
    // lattice, seed and rays), counted once, where that start counted it.
    const std::uint64_t evaluations = evaluator.evaluations(), rays = evaluator.raysTraced();
    result.evaluation = evaluator.evaluateHeights(result.heights, options.rays, options.seed);
    evaluator.setCounters(evaluations, rays);
  }
  result.surface = fromParameters(bestParameters, kind, extents, bestClosed);
  result.closed = bestClosed;
  return result;
}

}  // namespace reflector
