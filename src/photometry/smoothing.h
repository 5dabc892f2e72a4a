#pragma once
// Angular smoothing of a C-γ distribution: each cell becomes the solid-angle-weighted mean of
// the cells around it under a Gaussian of the angle between their centre directions,
//   S(I)_k = Σ_l w_kl I_l / Σ_l w_kl,   w_kl = ω_l · exp((cos θ_kl − 1) / σ²)
// (σ in radians; for small θ the weight is exp(−θ² / 2σ²)), truncated at θ = 3σ.
//
// The optimizer compares smoothed distributions at its coarse levels (graduated optimization,
// optimize/design.h): Error_2 of a spot against a spot is flat wherever the two do not
// overlap, smoothed it slopes towards the target. A constant distribution is unchanged, and
// σ = 0 is the identity.

#include <cstddef>
#include <vector>

#include "photometry/cgamma_matrix.h"

namespace reflector {

class AngularSmoother {
 public:
  AngularSmoother() = default;  // the identity
  // Throws InputError when sigmaDeg is negative or not finite.
  AngularSmoother(const CGammaMatrix& grid, double sigmaDeg);

  double sigmaDeg() const { return sigmaDeg_; }
  bool identity() const { return sigmaDeg_ == 0.0; }
  // matrix must be on the constructor's grid (same C and γ counts).
  CGammaMatrix apply(const CGammaMatrix& matrix) const;

 private:
  double sigmaDeg_ = 0.0;
  std::size_t cells_ = 0;
  std::vector<std::size_t> rowStart_;  // CSR
  std::vector<std::size_t> columns_;
  std::vector<double> weights_;        // each row sums to 1
};

}  // namespace reflector
