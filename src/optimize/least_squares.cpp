#include "optimize/least_squares.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace reflector {

namespace {

constexpr double kMinimumRelativeGain = 1e-6;
constexpr double kMinimumStepMm = 1e-4;
constexpr double kDampingGrowth = 4.0, kDampingShrink = 3.0;
constexpr double kMaximumDampingRatio = 1e12;
constexpr int kMaximumRejections = 12;  // λ × 4^12 ≈ 1.7e7 in one iteration

}  // namespace

LeastSquaresResult levenbergMarquardt(const Objective& objective, const ResidualFunction& residuals,
                                      const std::vector<double>& start, const LeastSquaresOptions& options,
                                      const std::function<bool()>& stop, const BatchObjective& batch) {
  if (start.empty()) throw std::invalid_argument("levenbergMarquardt: no parameters");
  if (!(options.differenceMm > 0.0) || !(options.upperMm > options.lowerMm)) {
    throw std::invalid_argument("levenbergMarquardt: a difference step > 0 and a box with upper > lower");
  }
  const std::size_t n = start.size();
  LeastSquaresResult result;
  auto exhausted = [&] {
    if (result.evaluations >= options.maxEvaluations) return true;
    if (stop && stop()) {
      result.stopped = true;
      return true;
    }
    return false;
  };
  auto evaluate = [&](const std::vector<double>& x) {
    Evaluation evaluation = objective(x, options.rays, options.seed);
    ++result.evaluations;
    return evaluation;
  };

  Eigen::VectorXd x(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) x[static_cast<Eigen::Index>(i)] = std::clamp(start[i], options.lowerMm, options.upperMm);
  auto toVector = [](const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  auto toEigen = [](const std::vector<double>& v) {
    return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())).eval();
  };

  result.parameters = toVector(x);
  result.evaluation = evaluate(result.parameters);
  Eigen::VectorXd r = toEigen(residuals(result.evaluation));
  double lambda = 0.0, lambda0 = 0.0;
  Eigen::MatrixXd jacobian(r.size(), static_cast<Eigen::Index>(n));

  while (!exhausted()) {
    // Forward differences, stepping inwards at the box's upper face.
    bool cut = false;
    for (std::size_t first = 0; first < n;) {
      if (exhausted()) {
        cut = true;
        break;
      }
      const std::size_t count = std::min<std::uint64_t>(batch ? kJacobianBatch : 1,
                                                        std::min<std::uint64_t>(n - first, options.maxEvaluations - result.evaluations));
      std::vector<std::vector<double>> points(count, toVector(x));
      std::vector<double> steps(count);
      for (std::size_t c = 0; c < count; ++c) {
        const double value = x[static_cast<Eigen::Index>(first + c)];
        steps[c] = value + options.differenceMm <= options.upperMm ? options.differenceMm : -options.differenceMm;
        points[c][first + c] += steps[c];
      }
      std::vector<Evaluation> evaluations;
      if (batch) {
        evaluations = batch(points, options.rays, options.seed);
        if (evaluations.size() != count) throw std::logic_error("levenbergMarquardt: the batch returned a different count");
        result.evaluations += count;
      } else {
        evaluations.push_back(evaluate(points[0]));
      }
      for (std::size_t c = 0; c < count; ++c) {
        Eigen::VectorXd rMoved = toEigen(residuals(evaluations[c]));
        if (rMoved.size() != r.size()) throw std::logic_error("levenbergMarquardt: the residual count changed");
        jacobian.col(static_cast<Eigen::Index>(first + c)) = (rMoved - r) / steps[c];
      }
      first += count;
    }
    if (cut) break;
    ++result.iterations;
    const Eigen::MatrixXd normal = jacobian.transpose() * jacobian;
    const Eigen::VectorXd gradient = jacobian.transpose() * r;
    Eigen::VectorXd scaling = normal.diagonal();
    const double scaleFloor = std::max(1e-12, 1e-9 * scaling.maxCoeff());
    for (Eigen::Index i = 0; i < scaling.size(); ++i) scaling[i] = std::max(scaling[i], scaleFloor);
    if (lambda0 == 0.0) lambda = lambda0 = 1e-3;

    bool accepted = false, converged = false;
    for (int rejection = 0; rejection <= kMaximumRejections && !exhausted(); ++rejection) {
      Eigen::MatrixXd damped = normal;
      damped.diagonal() += lambda * scaling;
      Eigen::VectorXd step = damped.ldlt().solve(-gradient);
      Eigen::VectorXd candidate = x + step;
      for (Eigen::Index i = 0; i < candidate.size(); ++i) candidate[i] = std::clamp(candidate[i], options.lowerMm, options.upperMm);
      if ((candidate - x).norm() < kMinimumStepMm) {
        converged = true;
        break;
      }
      std::vector<double> candidateVector = toVector(candidate);
      Evaluation evaluation = evaluate(candidateVector);
      if (evaluation.errorUsed < result.evaluation.errorUsed) {
        const double gain = result.evaluation.errorUsed - evaluation.errorUsed;
        converged = gain < kMinimumRelativeGain * result.evaluation.errorUsed;
        x = candidate;
        r = toEigen(residuals(evaluation));
        result.parameters = std::move(candidateVector);
        result.evaluation = std::move(evaluation);
        lambda = std::max(lambda / kDampingShrink, 1e-12);
        accepted = true;
        break;
      }
      lambda *= kDampingGrowth;
      if (lambda > kMaximumDampingRatio * lambda0) {
        converged = true;
        break;
      }
    }
    if (converged || !accepted) break;
  }
  return result;
}

}  // namespace reflector
