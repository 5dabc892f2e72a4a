#pragma once
// Alternatives to the paper's brute force, behind one interface with the same budgets and
// outputs: each runs on the current wrapper parameters from a start point, at a fixed ray count
// and seed (common random numbers: the objective is then a deterministic function), for at
// most maxEvaluations objective calls, and returns the best point it evaluated.
//
//   praxis     NLopt LN_PRAXIS (Brent's principal-axis method), unbounded: the penalty keeps it
//              in the case
//   sbplx      NLopt LN_SBPLX (Rowan's subplex, Nelder–Mead on subspaces), unbounded
//   bobyqa     NLopt LN_BOBYQA (Powell's bounded quadratic model), bounds [0, case height]
//   annealing  simulated annealing: Gaussian moves of step·(T/T0)^½ per coordinate,
//              Metropolis acceptance, geometric cooling from T0 = 5 % of the start's Error_used
//              to 1e-3·T0 over the budget; seeded
//   cmaes      (μ/μ_w, λ)-CMA-ES (Hansen 2016): λ = 4 + ⌊3 ln n⌋, rank-one and rank-μ covariance
//              updates, cumulative step-size adaptation, σ0 = step; seeded
//   lbfgs      NLopt LD_LBFGS (limited-memory BFGS) on central finite differences (h = 0.1 mm
//              per parameter, 2n evaluations per gradient), bounds [0, case height]: for the
//              deterministic fast method, or the tracer under common random numbers
//   lm         Levenberg–Marquardt on the far field's residuals (optimize/least_squares.h): it
//              needs the residual vector, not only Error_used, so the Designer runs it itself
//              (runAlternative refuses it)
//   continuation  IPOP-CMA-ES (Auger & Hansen 2005): CMA-ES runs from the start, each ended by
//              stagnation (no gain of the generation's best for 10 + ⌈30n/λ⌉ generations, or
//              σ·d_max < 1e-3 mm) and followed by another from the start with λ doubled; the
//              Designer runs it under a smoothing schedule (optimize/design.h)
// BOBYQA needs n ≥ 2 and PRAXIS works best there: with one parameter both run Sbplx.

#include <cstdint>
#include <functional>
#include <vector>

#include "optimize/objective.h"
#include "problem/problem.h"

namespace reflector {

struct SearchOptions {
  double stepMm = 2.0;             // initial step / σ0
  std::uint64_t maxEvaluations = 200;
  std::uint64_t rays = 200000;
  std::uint64_t seed = 1;          // simulation seed and the algorithm's own randomness
  double caseHeightMm = 60.0;
};

struct SearchResult {
  std::vector<double> parameters;  // the best evaluated
  Evaluation evaluation;           // its evaluation
  std::uint64_t evaluations = 0;
  bool stopped = false;            // cut short by the stop predicate
};

// Runs algorithm (not Paper: throws std::invalid_argument) from start. stop() is polled before
// every evaluation.
SearchResult runAlternative(OptimizerAlgorithm algorithm, const Objective& objective, const std::vector<double>& start,
                            const SearchOptions& options, const std::function<bool()>& stop = {});

}  // namespace reflector
