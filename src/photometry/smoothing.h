#pragma once
// Angular smoothing of a C-γ distribution: each cell becomes the solid-angle-weighted mean of
// the cells around it under a Gaussian of the angle between their centre directions,
//   S(I)_k = Σ_l w_kl I_l / Σ_l w_kl,   w_kl = ω_l · exp((cos θ_kl − 1) / σ²)
// (σ in radians; for small θ the weight is exp(−θ² / 2σ²)), truncated at θ = 3σ. A pair
// whose cos θ lies within kSmoothingCutTolerance of cos 3σ counts as inside the cut: grid
// pairs exactly 3σ apart (common on regular grids) are kept whatever the rounding of cos θ,
// so every cell of a C row gets the same kernel. There is no cut when 3σ ≥ 180°.
//
// The optimizer compares smoothed distributions at its coarse levels (graduated optimization,
// optimize/design.h): Error_2 of a spot against a spot is flat wherever the two do not
// overlap, smoothed it slopes towards the target. A constant distribution is unchanged, and
// σ = 0 is the identity.

#include <cstddef>
#include <vector>

#include "photometry/cgamma_matrix.h"

namespace reflector {

inline constexpr double kSmoothingCutTolerance = 1e-12;  // on cos θ, against cos 3σ
// From this many C planes on, the spectral form (below) transforms its rows by FFT (Eigen's FFT
// module) instead of a direct DFT where that is cheaper; fewer keep the direct sums (34 C
// planes: the paper's grid, whose results are those of the direct sums to the last bit).
inline constexpr std::size_t kSmoothingFftMinCCount = 64;

// How AngularSmoother stores its weights; the results agree to rounding (~1e-13 relative).
enum class SmoothingLayout {
  // Periodic when the C angles are uniform (C_i = 360° i / s within 1e-9°, as
  // makeGridMatrix makes them), General otherwise.
  Automatic,
  // A sparse matrix over all cells: any grid, but O(cells²) exps to build and an indexed
  // mat-vec to apply. Chosen explicitly only as a reference (tests, benchmarks).
  General,
};

class AngularSmoother {
 public:
  AngularSmoother() = default;  // the identity
  // Throws InputError when sigmaDeg is negative or not finite.
  AngularSmoother(const CGammaMatrix& grid, double sigmaDeg, SmoothingLayout layout = SmoothingLayout::Automatic);

  double sigmaDeg() const { return sigmaDeg_; }
  bool identity() const { return sigmaDeg_ == 0.0; }
  // True when the weights use the periodic layout (see SmoothingLayout::Automatic).
  bool periodic() const { return periodic_; }
  // True when a periodic layout is applied in its spectral form (see below; wide σ).
  bool spectral() const { return spectral_; }
  // True when the spectral form's rows go through an FFT (kSmoothingFftMinCCount C planes or
  // more, and a count whose FFT is cheaper than the direct DFT: not a prime).
  bool fft() const { return fft_; }
  // matrix must be on the constructor's grid (same C and γ counts).
  CGammaMatrix apply(const CGammaMatrix& matrix) const;
  // The memory its weights hold (bytes).
  std::size_t bytes() const;

 private:
  void buildGeneral(const CGammaMatrix& grid, double cosCut, double inverseVariance);
  void buildPeriodic(const CGammaMatrix& grid, double cosCut, double inverseVariance);
  void applyGeneral(const CGammaMatrix& matrix, CGammaMatrix& smoothed) const;
  void applyPeriodic(const CGammaMatrix& matrix, CGammaMatrix& smoothed) const;

  double sigmaDeg_ = 0.0;
  std::size_t cells_ = 0;
  std::size_t cCount_ = 0, gammaCount_ = 0;
  bool periodic_ = false;

  // General layout: CSR over all cells, each row sums to 1.
  std::vector<std::size_t> rowStart_;
  std::vector<std::size_t> columns_;
  std::vector<double> weights_;

  // Periodic layout. On a uniform C grid w_kl depends only on the γ index j of the output
  // cell, the γ index j' of the input cell and the C offset d = (i' − i) mod s, so one
  // normalized row per output γ index j serves every C index i. Entry e of a row reads input
  // (i + d) mod s at γ index j' for every i, stored as periodicInputs_[e] = j' · 2s + d: its
  // place in apply's γ-major copy of the input, where each γ row is repeated twice over C.
  std::vector<std::size_t> periodicRowStart_;  // entries of output γ index j: [start[j], start[j + 1])
  std::vector<std::size_t> periodicInputs_;
  std::vector<double> periodicWeights_;  // each γ row sums to 1

  // Spectral form of the periodic layout, used when it needs fewer multiplications (wide σ):
  // the weights from input γ row j' to output row j are a circular correlation over C whose
  // kernel K_jj'(d) is even in d (cos θ depends on cos(C offset)), so its discrete Fourier
  // transform is real, K̂_jj'(k) = Σ_d K_jj'(d) cos(2π k d / s), and each output row's
  // transform is Σ_j' K̂_jj'(k) × the input row's. Rows go through a direct real DFT of h = s/2
  // + 1 frequencies on small grids (34 C planes), an FFT from kSmoothingFftMinCCount on.
  void buildSpectral();
  void applySpectral(const CGammaMatrix& matrix, CGammaMatrix& smoothed) const;
  void applySpectralFft(const CGammaMatrix& matrix, CGammaMatrix& smoothed) const;
  bool spectral_ = false;
  bool fft_ = false;  // rows transformed by FFT (kSmoothingFftMinCCount C planes or more)
  std::size_t frequencies_ = 0;             // h
  std::vector<double> cosTable_, sinTable_;  // [k · s + i]: cos, sin of 2π k i / s, k < h
  std::vector<std::size_t> pairStart_;      // pairs of output γ index j: [start[j], start[j + 1])
  std::vector<std::size_t> pairInput_;      // each pair's input γ index j'
  std::vector<double> pairSpectrum_;        // each pair's K̂(k), h values
};

}  // namespace reflector
