#pragma once
// Levenberg–Marquardt on the far field's residuals (not in the paper).
//
// Error_2 is a weighted l2 norm, Error_2² = Σ_k ω_k (I_k − T_k)² (photometry/cgamma_matrix.h),
// so it is ‖r‖² for the residual vector r_k = √ω_k (I_k − T_k) — one value per target cell
// (smoothed ones while the search is smoothed). A scalar search such as CMA-ES learns from each
// evaluation one number; Gauss–Newton learns the whole vector, so a Jacobian of n + 1
// evaluations (forward differences) gives a step that a scalar method needs hundreds of
// evaluations to find. The step solves
//   (JᵀJ + λ diag(JᵀJ)) δ = −Jᵀr        (Marquardt's scaling)
// and is projected into the box [lower, upper]; it is kept when Error_used (the objective's own
// value, with the penalty) falls, then λ shrinks; else λ grows and the step is solved again.
// It ends when a step gains less than a relative 1e-6, λ exceeds 1e12·(initial), the step is
// below 1e-4 mm, or the evaluation budget or the stop predicate ends it.
//
// The Jacobian's n evaluations are independent: given a BatchObjective (the same values as
// objective, possibly computed at once on several cores) they are asked for in batches of
// kJacobianBatch columns, the stop predicate and the budget checked between batches (a batch
// never passes the budget), so the result is the same with or without it.
//
// It is a local method: it finds the bottom of the basin it starts in. For the deterministic
// fast method only (or the tracer under common random numbers, where the Jacobian is still
// noisy); the designer uses it for basin hopping (optimize/design.h).

#include <cstdint>
#include <functional>
#include <vector>

#include "optimize/alternatives.h"
#include "optimize/objective.h"

namespace reflector {

// The residual vector of an evaluation: √ω_k (I_k − T_k) over the cells the error sums.
using ResidualFunction = std::function<std::vector<double>(const Evaluation&)>;

inline constexpr std::size_t kJacobianBatch = 16;  // Jacobian columns per BatchObjective call

struct LeastSquaresOptions {
  double lowerMm = 0.0, upperMm = 60.0;  // the box the parameters stay in
  double differenceMm = 0.05;            // forward-difference step per parameter
  std::uint64_t maxEvaluations = 2000;
  std::uint64_t rays = 0;  // passed to the objective
  std::uint64_t seed = 1;  // passed to the objective
};

struct LeastSquaresResult : SearchResult {
  int iterations = 0;  // Jacobians computed
};

LeastSquaresResult levenbergMarquardt(const Objective& objective, const ResidualFunction& residuals,
                                      const std::vector<double>& start, const LeastSquaresOptions& options,
                                      const std::function<bool()>& stop = {}, const BatchObjective& batch = {});

}  // namespace reflector
