#include "photometry/smoothing.h"

#include <cmath>
#include <stdexcept>

#include "core/error.h"
#include "core/math.h"

namespace reflector {

AngularSmoother::AngularSmoother(const CGammaMatrix& grid, double sigmaDeg) : sigmaDeg_(sigmaDeg) {
  if (!(sigmaDeg >= 0.0) || !std::isfinite(sigmaDeg)) throw errorAtKey("smoothing", "sigma_deg", "must be a finite angle >= 0");
  cells_ = grid.values.size();
  if (sigmaDeg_ == 0.0) return;
  const double sigma = radians(sigmaDeg_);
  const double inverseVariance = 1.0 / (sigma * sigma);
  const double cosCut = std::cos(std::min(kPi, 3.0 * sigma));
  const std::vector<double> omega = cellSolidAngles(grid);
  std::vector<Vec3> centres(cells_);
  for (std::size_t i = 0; i < grid.cCount(); ++i) {
    for (std::size_t j = 0; j < grid.gammaCount(); ++j) {
      centres[i * grid.gammaCount() + j] = directionFromCGamma(grid.cAngles[i], grid.gammaAngles[j]);
    }
  }
  rowStart_.reserve(cells_ + 1);
  rowStart_.push_back(0);
  for (std::size_t k = 0; k < cells_; ++k) {
    const std::size_t first = weights_.size();
    double sum = 0.0;
    for (std::size_t l = 0; l < cells_; ++l) {
      const double cosine = glm::dot(centres[k], centres[l]);
      if (cosine < cosCut) continue;
      const double weight = omega[l] * std::exp((cosine - 1.0) * inverseVariance);
      if (weight <= 0.0) continue;
      columns_.push_back(l);
      weights_.push_back(weight);
      sum += weight;
    }
    for (std::size_t e = first; e < weights_.size(); ++e) weights_[e] /= sum;
    rowStart_.push_back(weights_.size());
  }
}

CGammaMatrix AngularSmoother::apply(const CGammaMatrix& matrix) const {
  if (matrix.values.size() != cells_ && sigmaDeg_ != 0.0) {
    throw std::invalid_argument("AngularSmoother::apply: the matrix is not on the smoother's grid");
  }
  if (sigmaDeg_ == 0.0) return matrix;
  CGammaMatrix smoothed = matrix;
  for (std::size_t k = 0; k < cells_; ++k) {
    double value = 0.0;
    for (std::size_t e = rowStart_[k]; e < rowStart_[k + 1]; ++e) value += weights_[e] * matrix.values[columns_[e]];
    smoothed.values[k] = value;
  }
  return smoothed;
}

}  // namespace reflector
