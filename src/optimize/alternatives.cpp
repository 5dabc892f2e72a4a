#include "optimize/alternatives.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <nlopt.hpp>
#include <numeric>
#include <random>
#include <stdexcept>

namespace reflector {

namespace {

// Counts evaluations, keeps the best, and enforces the budget and the stop request.
class Tracker {
 public:
  Tracker(const Objective& objective, const SearchOptions& options, const std::function<bool()>& stop)
      : objective_(objective), options_(options), stop_(stop) {}

  bool exhausted() {
    if (result_.evaluations >= options_.maxEvaluations) return true;
    if (stop_ && stop_()) {
      result_.stopped = true;
      return true;
    }
    return false;
  }
  double evaluate(const std::vector<double>& x) {
    Evaluation evaluation = objective_(x, options_.rays, options_.seed);
    ++result_.evaluations;
    double value = evaluation.errorUsed;
    if (result_.parameters.empty() || value < result_.evaluation.errorUsed) {
      result_.parameters = x;
      result_.evaluation = std::move(evaluation);
    }
    return value;
  }
  SearchResult& result() { return result_; }

 private:
  const Objective& objective_;
  const SearchOptions& options_;
  const std::function<bool()>& stop_;
  SearchResult result_;
};

struct NloptContext {
  std::exception_ptr failure;  // thrown inside the objective: NLopt would report only "nlopt failure"
  Tracker* tracker;
  nlopt::opt* optimizer;
};

constexpr double kGradientStepMm = 0.1;

double nloptObjective(unsigned n, const double* x, double* gradient, void* data) {
  auto* context = static_cast<NloptContext*>(data);
  try {
    if (context->tracker->exhausted()) {
      context->optimizer->force_stop();
      return std::numeric_limits<double>::max();
    }
    std::vector<double> point(x, x + n);
    const double value = context->tracker->evaluate(point);
    if (gradient) {
      // Central differences, h = kGradientStepMm (every probe counts towards the budget and may
      // become the best point).
      for (unsigned j = 0; j < n; ++j) {
        if (context->tracker->exhausted()) {
          context->optimizer->force_stop();
          return value;
        }
        std::vector<double> probe = point;
        probe[j] = x[j] + kGradientStepMm;
        const double plus = context->tracker->evaluate(probe);
        probe[j] = x[j] - kGradientStepMm;
        const double minus = context->tracker->evaluate(probe);
        gradient[j] = (plus - minus) / (2.0 * kGradientStepMm);
      }
    }
    return value;
  } catch (...) {
    context->failure = std::current_exception();
    context->optimizer->force_stop();
    return std::numeric_limits<double>::max();
  }
}

void runNlopt(nlopt::algorithm algorithm, Tracker& tracker, const std::vector<double>& start, const SearchOptions& options) {
  const auto n = static_cast<unsigned>(start.size());
  nlopt::opt optimizer(algorithm, n);
  NloptContext context{nullptr, &tracker, &optimizer};
  optimizer.set_min_objective(nloptObjective, &context);
  if (algorithm == nlopt::LN_BOBYQA || algorithm == nlopt::LD_LBFGS) {
    optimizer.set_lower_bounds(0.0);
    optimizer.set_upper_bounds(options.caseHeightMm);
  }
  optimizer.set_maxeval(static_cast<int>(std::min<std::uint64_t>(options.maxEvaluations + 1, 1u << 30)));
  optimizer.set_initial_step(options.stepMm);
  optimizer.set_xtol_abs(1e-3);
  std::vector<double> x = start;
  if (algorithm == nlopt::LN_BOBYQA || algorithm == nlopt::LD_LBFGS) {
    for (double& value : x) value = std::clamp(value, 0.0, options.caseHeightMm);
  }
  double value = 0;
  // PRAXIS draws random numbers from NLopt's own generator, seeded from the clock unless set
  // (per thread): seed it, so a run repeats exactly.
  nlopt::srand(options.seed);
  try {
    optimizer.optimize(x, value);
  } catch (const nlopt::forced_stop&) {
    // Budget, stop request or a failure inside the objective (rethrown below).
  } catch (const nlopt::roundoff_limited&) {
    // Converged as far as rounding allows.
  } catch (const std::runtime_error&) {
    // NLOPT_FAILURE: L-BFGS's line search gives up where the objective is not smooth (the
    // fast method's cell boundaries, the tracer's noise); the tracker has the best so far.
    if (context.failure) std::rethrow_exception(context.failure);
    if (algorithm != nlopt::LD_LBFGS) throw;
  }
  if (context.failure) std::rethrow_exception(context.failure);
}

void runAnnealing(Tracker& tracker, const std::vector<double>& start, const SearchOptions& options) {
  std::mt19937_64 random(options.seed ^ 0xA5A5A5A5ull);
  std::normal_distribution<double> gaussian(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<double> current = start;
  double currentValue = tracker.evaluate(current);
  const double t0 = std::max(0.05 * currentValue, 1e-12);
  const double budget = static_cast<double>(std::max<std::uint64_t>(options.maxEvaluations, 2));
  for (std::uint64_t k = 1; !tracker.exhausted(); ++k) {
    // Geometric cooling from T0 to 1e-3 T0 over the budget.
    double temperature = t0 * std::pow(1e-3, static_cast<double>(k) / budget);
    double scale = options.stepMm * std::sqrt(temperature / t0);
    std::vector<double> candidate = current;
    for (double& value : candidate) value += scale * gaussian(random);
    double value = tracker.evaluate(candidate);
    if (value <= currentValue || uniform(random) < std::exp(-(value - currentValue) / temperature)) {
      current = std::move(candidate);
      currentValue = value;
    }
  }
}

// One (μ/μ_w, λ)-CMA-ES run from start with step σ0 and population λ (Hansen, "The CMA Evolution
// Strategy: A Tutorial", 2016, table 1). With stopOnStall it ends when the generation's best has
// not improved by 1e-6 (relative) for 10 + ⌈30 n / λ⌉ generations or the largest axis σ·d_max is
// below 1e-3 mm (the restart criteria of IPOP-CMA-ES, Auger & Hansen 2005); without, it runs
// until the budget is spent.
void cmaesRun(Tracker& tracker, const Eigen::VectorXd& start, double sigma0, int lambda, bool stopOnStall,
              std::mt19937_64& random) {
  using Eigen::MatrixXd;
  using Eigen::VectorXd;
  const auto n = start.size();
  const double nd = static_cast<double>(n);
  const int mu = lambda / 2;
  VectorXd weights(mu);
  for (int i = 0; i < mu; ++i) weights[i] = std::log(0.5 * (lambda + 1)) - std::log(i + 1.0);
  weights /= weights.sum();
  const double muEff = 1.0 / weights.squaredNorm();
  const double cSigma = (muEff + 2.0) / (nd + muEff + 5.0);
  const double dSigma = 1.0 + 2.0 * std::max(0.0, std::sqrt((muEff - 1.0) / (nd + 1.0)) - 1.0) + cSigma;
  const double cC = (4.0 + muEff / nd) / (nd + 4.0 + 2.0 * muEff / nd);
  const double c1 = 2.0 / ((nd + 1.3) * (nd + 1.3) + muEff);
  const double cMu = std::min(1.0 - c1, 2.0 * (muEff - 2.0 + 1.0 / muEff) / ((nd + 2.0) * (nd + 2.0) + muEff));
  const double chiN = std::sqrt(nd) * (1.0 - 1.0 / (4.0 * nd) + 1.0 / (21.0 * nd * nd));
  const int stallLimit = 10 + static_cast<int>(std::ceil(30.0 * nd / lambda));

  VectorXd mean = start;
  double sigma = sigma0;
  MatrixXd covariance = MatrixXd::Identity(n, n);
  VectorXd pathSigma = VectorXd::Zero(n), pathC = VectorXd::Zero(n);
  std::normal_distribution<double> gaussian(0.0, 1.0);
  double runBest = std::numeric_limits<double>::max();
  int stalled = 0;

  for (int generation = 0; !tracker.exhausted(); ++generation) {
    // Eigendecomposition C = B D² Bᵀ.
    Eigen::SelfAdjointEigenSolver<MatrixXd> eigen(covariance);
    VectorXd scales = eigen.eigenvalues().cwiseMax(1e-20).cwiseSqrt();
    const MatrixXd& basis = eigen.eigenvectors();
    if (stopOnStall && sigma * scales.maxCoeff() < 1e-3) break;
    // Sample and evaluate λ offspring.
    std::vector<VectorXd> steps(static_cast<std::size_t>(lambda));
    std::vector<double> values(static_cast<std::size_t>(lambda), std::numeric_limits<double>::max());
    int evaluated = 0;
    for (int k = 0; k < lambda && !tracker.exhausted(); ++k, ++evaluated) {
      VectorXd z(n);
      for (Eigen::Index j = 0; j < n; ++j) z[j] = gaussian(random);
      steps[static_cast<std::size_t>(k)] = basis * scales.asDiagonal() * z;
      VectorXd x = mean + sigma * steps[static_cast<std::size_t>(k)];
      values[static_cast<std::size_t>(k)] = tracker.evaluate(std::vector<double>(x.data(), x.data() + n));
    }
    if (evaluated < lambda) break;
    std::vector<std::size_t> order(static_cast<std::size_t>(lambda));
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
    const double generationBest = values[order.front()];
    if (generationBest < runBest - 1e-6 * std::abs(runBest)) {
      runBest = generationBest;
      stalled = 0;
    } else if (stopOnStall && ++stalled > stallLimit) {
      break;
    }
    // Recombination: the weighted mean step of the μ best.
    VectorXd meanStep = VectorXd::Zero(n);
    for (int i = 0; i < mu; ++i) meanStep += weights[i] * steps[order[static_cast<std::size_t>(i)]];
    mean += sigma * meanStep;
    // Cumulation: the conjugate evolution path uses C^-1/2 = B D^-1 Bᵀ.
    VectorXd whitened = basis * scales.cwiseInverse().asDiagonal() * basis.transpose() * meanStep;
    pathSigma = (1.0 - cSigma) * pathSigma + std::sqrt(cSigma * (2.0 - cSigma) * muEff) * whitened;
    double normalizer = std::sqrt(1.0 - std::pow(1.0 - cSigma, 2.0 * (generation + 1)));
    bool hSigma = pathSigma.norm() / normalizer < (1.4 + 2.0 / (nd + 1.0)) * chiN;
    pathC = (1.0 - cC) * pathC + (hSigma ? std::sqrt(cC * (2.0 - cC) * muEff) : 0.0) * meanStep;
    // Covariance: rank-one (evolution path) plus rank-μ (the selected steps).
    MatrixXd rankMu = MatrixXd::Zero(n, n);
    for (int i = 0; i < mu; ++i) {
      const VectorXd& y = steps[order[static_cast<std::size_t>(i)]];
      rankMu += weights[i] * y * y.transpose();
    }
    double lostVariance = hSigma ? 0.0 : cC * (2.0 - cC);
    covariance = (1.0 - c1 - cMu) * covariance + c1 * (pathC * pathC.transpose() + lostVariance * covariance) + cMu * rankMu;
    covariance = 0.5 * (covariance + covariance.transpose());
    // Step size: cumulative step-size adaptation.
    sigma *= std::exp((cSigma / dSigma) * (pathSigma.norm() / chiN - 1.0));
    if (sigma < 1e-6) break;  // converged far below any manufacturing tolerance (mm)
  }
}

// cmaes: one run with λ = 4 + ⌊3 ln n⌋ until the budget is spent. restarts (continuation):
// IPOP-CMA-ES — each run that stalls is followed by one from the start with λ doubled.
void runCmaes(Tracker& tracker, const std::vector<double>& start, const SearchOptions& options, bool restarts) {
  const auto n = static_cast<Eigen::Index>(start.size());
  const Eigen::VectorXd x0 = Eigen::Map<const Eigen::VectorXd>(start.data(), n);
  std::mt19937_64 random(options.seed ^ 0xC3A5C85C97CB3127ull);
  int lambda = 4 + static_cast<int>(std::floor(3.0 * std::log(static_cast<double>(n))));
  tracker.evaluate(start);
  if (!restarts) {
    cmaesRun(tracker, x0, options.stepMm, lambda, false, random);
    return;
  }
  constexpr int kMaxLambda = 1 << 12;
  while (!tracker.exhausted()) {
    cmaesRun(tracker, x0, options.stepMm, lambda, true, random);
    lambda = std::min(2 * lambda, kMaxLambda);
  }
}

}  // namespace

SearchResult runAlternative(OptimizerAlgorithm algorithm, const Objective& objective, const std::vector<double>& start,
                            const SearchOptions& options, const std::function<bool()>& stop) {
  Tracker tracker(objective, options, stop);
  if (start.empty()) return tracker.result();
  const bool one = start.size() < 2;
  switch (algorithm) {
    case OptimizerAlgorithm::Paper: throw std::invalid_argument("runAlternative: the paper's algorithm is bruteForcePass");
    case OptimizerAlgorithm::Praxis: runNlopt(one ? nlopt::LN_SBPLX : nlopt::LN_PRAXIS, tracker, start, options); break;
    case OptimizerAlgorithm::Sbplx: runNlopt(nlopt::LN_SBPLX, tracker, start, options); break;
    case OptimizerAlgorithm::Bobyqa: runNlopt(one ? nlopt::LN_SBPLX : nlopt::LN_BOBYQA, tracker, start, options); break;
    case OptimizerAlgorithm::Annealing: runAnnealing(tracker, start, options); break;
    case OptimizerAlgorithm::Cmaes: runCmaes(tracker, start, options, false); break;
    case OptimizerAlgorithm::Continuation: runCmaes(tracker, start, options, true); break;
    case OptimizerAlgorithm::Lbfgs: runNlopt(nlopt::LD_LBFGS, tracker, start, options); break;
    case OptimizerAlgorithm::Lm: throw std::invalid_argument("runAlternative: lm needs residuals: levenbergMarquardt");
  }
  if (tracker.result().parameters.empty()) tracker.evaluate(start);
  return tracker.result();
}

}  // namespace reflector
