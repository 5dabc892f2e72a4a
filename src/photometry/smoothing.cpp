#include "photometry/smoothing.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <type_traits>
#include <unsupported/Eigen/FFT>

#include "core/error.h"
#include "core/math.h"

namespace reflector {

namespace {

// True when C_i = 360° i / s within 1e-9° for every i.
bool uniformCAngles(const std::vector<double>& cAngles) {
  if (cAngles.empty()) return false;
  const double count = static_cast<double>(cAngles.size());
  for (std::size_t i = 0; i < cAngles.size(); ++i) {
    if (std::abs(cAngles[i] - 360.0 * static_cast<double>(i) / count) > 1e-9) return false;
  }
  return true;
}

// Every cell's centre direction, C-major like values.
std::vector<Vec3> cellCentres(const CGammaMatrix& grid) {
  std::vector<Vec3> centres(grid.cCount() * grid.gammaCount());
  for (std::size_t i = 0; i < grid.cCount(); ++i) {
    for (std::size_t j = 0; j < grid.gammaCount(); ++j) {
      centres[i * grid.gammaCount() + j] = directionFromCGamma(grid.cAngles[i], grid.gammaAngles[j]);
    }
  }
  return centres;
}

// Multiplications of one real FFT of n points, roughly: kissfft (what Eigen's FFT module runs)
// does a pass of about n·p per prime factor p of n, so a prime n costs n² (no better than the
// direct DFT) and 360 = 2³·3²·5 about 1.5 · 360 · 17.
double fftCost(std::size_t n) {
  std::size_t factorSum = 0, rest = n;
  for (std::size_t p = 2; p * p <= rest; ++p) {
    while (rest % p == 0) {
      factorSum += p;
      rest /= p;
    }
  }
  if (rest > 1) factorSum += rest;
  return 1.5 * static_cast<double>(n) * static_cast<double>(std::max<std::size_t>(factorSum, 2));
}

// A real-to-complex FFT of the first half spectrum and its inverse (scaled by 1/n). One per
// call: Eigen's FFT object caches plans and buffers and is not safe to share between threads.
Eigen::FFT<double> halfSpectrumFft() {
  Eigen::FFT<double> fft;
  fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  return fft;
}

}  // namespace

AngularSmoother::AngularSmoother(const CGammaMatrix& grid, double sigmaDeg, SmoothingLayout layout)
    : sigmaDeg_(sigmaDeg) {
  if (!(sigmaDeg >= 0.0) || !std::isfinite(sigmaDeg)) throw errorAtKey("smoothing", "sigma_deg", "must be a finite angle >= 0");
  cells_ = grid.values.size();
  cCount_ = grid.cCount();
  gammaCount_ = grid.gammaCount();
  if (sigmaDeg_ == 0.0) return;
  const double sigma = radians(sigmaDeg_);
  const double inverseVariance = 1.0 / (sigma * sigma);
  // Pairs within the tolerance of the cut count as inside; no cut at all once 3σ ≥ 180°.
  const double cosCut = 3.0 * sigma >= kPi ? -2.0 : std::cos(3.0 * sigma) - kSmoothingCutTolerance;
  periodic_ = layout == SmoothingLayout::Automatic && uniformCAngles(grid.cAngles) &&
              cells_ == cCount_ * gammaCount_;
  if (periodic_) {
    buildPeriodic(grid, cosCut, inverseVariance);
    buildSpectral();
  } else {
    buildGeneral(grid, cosCut, inverseVariance);
  }
}

void AngularSmoother::buildGeneral(const CGammaMatrix& grid, double cosCut, double inverseVariance) {
  const std::vector<double> omega = cellSolidAngles(grid);
  const std::vector<Vec3> centres = cellCentres(grid);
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

void AngularSmoother::buildPeriodic(const CGammaMatrix& grid, double cosCut, double inverseVariance) {
  const std::size_t cCount = cCount_, gammaCount = gammaCount_;
  const std::vector<double> omega = cellSolidAngles(grid);
  const std::vector<Vec3> centres = cellCentres(grid);
  // A γ row farther than the cut (by a margin far above rounding) has no entry, and is not
  // looked at: the angle between two directions is at least their γ difference (on a 0.1° γ grid
  // the rows beyond 3σ were most of the build's dot products).
  auto beyondCut = [&](std::size_t j, std::size_t inputGamma) {
    return cosCut > -1.5 && std::cos(radians(std::abs(grid.gammaAngles[j] - grid.gammaAngles[inputGamma]))) < cosCut - 1e-9;
  };
  // At most s entries per row within the cut: reserved at once (growing the vectors entry by entry
  // was half the build on 360 × 181, copies and page faults).
  std::size_t bound = 0;
  for (std::size_t j = 0; j < gammaCount; ++j) {
    for (std::size_t inputGamma = 0; inputGamma < gammaCount; ++inputGamma) bound += beyondCut(j, inputGamma) ? 0 : cCount;
  }
  periodicInputs_.reserve(bound);
  periodicWeights_.reserve(bound);
  periodicRowStart_.reserve(gammaCount + 1);
  periodicRowStart_.push_back(0);
  for (std::size_t j = 0; j < gammaCount; ++j) {
    // The output cell (0, j) stands for every (i, j): its weights are the same computation
    // as the general layout's row (0, j), and input (d, j') stands for (i + d, j').
    const Vec3& centre = centres[j];
    const std::size_t first = periodicWeights_.size();
    double sum = 0.0;
    for (std::size_t inputGamma = 0; inputGamma < gammaCount; ++inputGamma) {
      if (beyondCut(j, inputGamma)) continue;
      for (std::size_t offset = 0; offset < cCount; ++offset) {
        const std::size_t l = offset * gammaCount + inputGamma;
        const double cosine = glm::dot(centre, centres[l]);
        if (cosine < cosCut) continue;
        const double weight = omega[l] * std::exp((cosine - 1.0) * inverseVariance);
        if (weight <= 0.0) continue;
        periodicInputs_.push_back(inputGamma * 2 * cCount + offset);
        periodicWeights_.push_back(weight);
        sum += weight;
      }
    }
    for (std::size_t e = first; e < periodicWeights_.size(); ++e) periodicWeights_[e] /= sum;
    periodicRowStart_.push_back(periodicWeights_.size());
  }
}

void AngularSmoother::buildSpectral() {
  const std::size_t s = cCount_, t = gammaCount_, h = s / 2 + 1;
  // One pair per (j, j') with entries: a row's entries of one input γ index j' are consecutive
  // (buildPeriodic loops over j', then the offsets d ascending), each d at most once, so a pair's
  // kernel K_jj'(d) is its run of entries, zero at the other offsets.
  std::vector<std::size_t> start{0}, inputs, runStart;
  for (std::size_t j = 0; j < t; ++j) {
    for (std::size_t e = periodicRowStart_[j]; e < periodicRowStart_[j + 1]; ++e) {
      const std::size_t inputGamma = periodicInputs_[e] / (2 * s);
      if (e == periodicRowStart_[j] || inputGamma != periodicInputs_[e - 1] / (2 * s)) {
        inputs.push_back(inputGamma);
        runStart.push_back(e);
      }
    }
    start.push_back(inputs.size());
  }
  runStart.push_back(periodicWeights_.size());
  // Multiplications per apply: the direct sums against two real DFTs of every row and the
  // pairs' products; the spectral form only when it needs at most half (its loops are slower
  // per multiplication: measured equal at σ = 10° on 34 × 25, 2.2–2.7× faster at 20°).
  // With kSmoothingFftMinCCount C planes or more the rows go through an FFT instead of the
  // direct DFT where it is cheaper (not for a prime count; 360 × 181 at σ 20°: 16.9 → 2.5 ms
  // an apply).
  const double direct = static_cast<double>(periodicWeights_.size()) * static_cast<double>(s);
  const double directTransform = 2.0 * static_cast<double>(s * h);
  fft_ = s >= kSmoothingFftMinCCount && fftCost(s) < directTransform;
  const double rowTransform = fft_ ? fftCost(s) : directTransform;
  const double transform = 2.0 * static_cast<double>(t) * rowTransform + 2.0 * static_cast<double>(inputs.size() * h);
  if (!(transform < direct / 2.0)) {
    fft_ = false;
    return;
  }
  spectral_ = true;
  frequencies_ = h;
  // cos and sin of 2π m / s for m = k · i mod s: exact angle reduction, one table of s.
  std::vector<double> cosines(s), sines(s);
  for (std::size_t m = 0; m < s; ++m) {
    const double angle = 2.0 * kPi * static_cast<double>(m) / static_cast<double>(s);
    cosines[m] = std::cos(angle);
    sines[m] = std::sin(angle);
  }
  cosTable_.resize(h * s);
  sinTable_.resize(h * s);
  for (std::size_t k = 0; k < h; ++k) {
    for (std::size_t i = 0; i < s; ++i) {
      cosTable_[k * s + i] = cosines[(k * i) % s];
      sinTable_[k * s + i] = sines[(k * i) % s];
    }
  }
  pairStart_ = std::move(start);
  pairInput_ = std::move(inputs);
  // K̂(k) = Σ_d K(d) cos(2π k d / s) over the run's offsets alone, ascending: the offsets with no
  // entry add exact zeros, so this is the sum over every d (a dense kernel per pair cost pairs × s
  // × h multiplications and pairs × s doubles: 1.8 s and 60 MB at σ 20° on 360 × 181).
  // A run of a quarter of the offsets or more is summed dense, from a kernel of s (the loop
  // vectorizes), a shorter one over its entries alone: the same sums either way.
  // With the FFT a run longer than an FFT's cost in entries per frequency is transformed whole
  // (K̂(k) is the real part of its transform).
  pairSpectrum_.assign(pairInput_.size() * h, 0.0);
  std::vector<double> kernel(s, 0.0);
  std::vector<std::size_t> offsets;
  Eigen::FFT<double> fft = halfSpectrumFft();
  std::vector<std::complex<double>> transformed(h);
  for (std::size_t pair = 0; pair < pairInput_.size(); ++pair) {
    const std::size_t first = runStart[pair], last = runStart[pair + 1];
    double* spectrum = pairSpectrum_.data() + pair * h;
    if (fft_ && static_cast<double>((last - first) * h) >= fftCost(s)) {
      std::fill(kernel.begin(), kernel.end(), 0.0);
      for (std::size_t e = first; e < last; ++e) kernel[periodicInputs_[e] % (2 * s)] = periodicWeights_[e];
      fft.fwd(transformed.data(), kernel.data(), static_cast<Eigen::DenseIndex>(s));
      for (std::size_t k = 0; k < h; ++k) spectrum[k] = transformed[k].real();
    } else if (4 * (last - first) >= s) {
      std::fill(kernel.begin(), kernel.end(), 0.0);
      for (std::size_t e = first; e < last; ++e) kernel[periodicInputs_[e] % (2 * s)] = periodicWeights_[e];
      for (std::size_t k = 0; k < h; ++k) {
        const double* c = cosTable_.data() + k * s;
        double sum = 0.0;
        for (std::size_t d = 0; d < s; ++d) sum += kernel[d] * c[d];
        spectrum[k] = sum;
      }
    } else {
      offsets.clear();
      for (std::size_t e = first; e < last; ++e) offsets.push_back(periodicInputs_[e] % (2 * s));
      for (std::size_t k = 0; k < h; ++k) {
        const double* c = cosTable_.data() + k * s;
        double sum = 0.0;
        for (std::size_t e = first; e < last; ++e) sum += periodicWeights_[e] * c[offsets[e - first]];
        spectrum[k] = sum;
      }
    }
  }
  // The spectral form alone is applied from here: the direct form's entries go (and the DFT's
  // tables, when the rows go through an FFT).
  // (Swapped with empty ones: `= {}` kept their capacity, 600 MB of a 720 × 361 smoother at σ 20°
  // that bytes() counted and the evaluator's cache held; helper-84.)
  auto release = [](auto& v) { std::remove_reference_t<decltype(v)>().swap(v); };
  release(periodicRowStart_);
  release(periodicInputs_);
  release(periodicWeights_);
  if (fft_) {
    release(cosTable_);
    release(sinTable_);
  }
}

std::size_t AngularSmoother::bytes() const {
  const auto held = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  return held(rowStart_) + held(columns_) + held(weights_) + held(periodicRowStart_) + held(periodicInputs_) +
         held(periodicWeights_) + held(cosTable_) + held(sinTable_) + held(pairStart_) + held(pairInput_) +
         held(pairSpectrum_);
}

CGammaMatrix AngularSmoother::apply(const CGammaMatrix& matrix) const {
  if (matrix.values.size() != cells_ && sigmaDeg_ != 0.0) {
    throw std::invalid_argument("AngularSmoother::apply: the matrix is not on the smoother's grid");
  }
  if (sigmaDeg_ == 0.0) return matrix;
  CGammaMatrix smoothed = matrix;
  if (spectral_) {
    applySpectral(matrix, smoothed);
  } else if (periodic_) {
    applyPeriodic(matrix, smoothed);
  } else {
    applyGeneral(matrix, smoothed);
  }
  return smoothed;
}

void AngularSmoother::applyGeneral(const CGammaMatrix& matrix, CGammaMatrix& smoothed) const {
  for (std::size_t k = 0; k < cells_; ++k) {
    double value = 0.0;
    for (std::size_t e = rowStart_[k]; e < rowStart_[k + 1]; ++e) value += weights_[e] * matrix.values[columns_[e]];
    smoothed.values[k] = value;
  }
}

void AngularSmoother::applyPeriodic(const CGammaMatrix& matrix, CGammaMatrix& smoothed) const {
  const std::size_t cCount = cCount_, gammaCount = gammaCount_;
  // Copy the input γ-major, each γ row twice over C, so that input (i + d) mod s sits at
  // i + d for every i, d < s; one more row of s holds the output row being summed.
  const std::size_t stride = 2 * cCount;
  std::vector<double> extended(gammaCount * stride + cCount);
  for (std::size_t inputGamma = 0; inputGamma < gammaCount; ++inputGamma) {
    double* row = extended.data() + inputGamma * stride;
    for (std::size_t i = 0; i < cCount; ++i) {
      row[i] = row[i + cCount] = matrix.values[i * gammaCount + inputGamma];
    }
  }
  // One output γ row at a time, all C indices together: out[i] += w_e · input_e[i].
  double* out = extended.data() + gammaCount * stride;
  const double* inputs = extended.data();
  for (std::size_t j = 0; j < gammaCount; ++j) {
    std::fill(out, out + cCount, 0.0);
    const std::size_t end = periodicRowStart_[j + 1];
    std::size_t e = periodicRowStart_[j];
    // Four entries per pass over out: fewer loads and stores of out per multiply.
    for (; e + 4 <= end; e += 4) {
      const double w0 = periodicWeights_[e], w1 = periodicWeights_[e + 1];
      const double w2 = periodicWeights_[e + 2], w3 = periodicWeights_[e + 3];
      const double* x0 = inputs + periodicInputs_[e];
      const double* x1 = inputs + periodicInputs_[e + 1];
      const double* x2 = inputs + periodicInputs_[e + 2];
      const double* x3 = inputs + periodicInputs_[e + 3];
      for (std::size_t i = 0; i < cCount; ++i) out[i] += w0 * x0[i] + w1 * x1[i] + w2 * x2[i] + w3 * x3[i];
    }
    for (; e < end; ++e) {
      const double weight = periodicWeights_[e];
      const double* x = inputs + periodicInputs_[e];
      for (std::size_t i = 0; i < cCount; ++i) out[i] += weight * x[i];
    }
    for (std::size_t i = 0; i < cCount; ++i) smoothed.values[i * gammaCount + j] = out[i];
  }
}

void AngularSmoother::applySpectral(const CGammaMatrix& matrix, CGammaMatrix& smoothed) const {
  if (fft_) {
    applySpectralFft(matrix, smoothed);
    return;
  }
  const std::size_t s = cCount_, t = gammaCount_, h = frequencies_;
  // Each input γ row's transform: a[k] = Σ_i x_i cos(2π k i / s), b[k] = Σ_i x_i sin(…).
  std::vector<double> row(s), a(t * h), b(t * h), outA(h), outB(h);
  for (std::size_t j = 0; j < t; ++j) {
    for (std::size_t i = 0; i < s; ++i) row[i] = matrix.values[i * t + j];
    for (std::size_t k = 0; k < h; ++k) {
      const double* c = cosTable_.data() + k * s;
      const double* sn = sinTable_.data() + k * s;
      double sumA = 0.0, sumB = 0.0;
      for (std::size_t i = 0; i < s; ++i) {
        sumA += row[i] * c[i];
        sumB += row[i] * sn[i];
      }
      a[j * h + k] = sumA;
      b[j * h + k] = sumB;
    }
  }
  // Output row j: Σ_j' K̂_jj' × input j' per frequency, then back: out_i = (1/s) (A_0 +
  // 2 Σ_{0<k<s/2} (A_k cos + B_k sin)(2π k i / s) + A_{s/2} cos(π i) for an even s).
  const double inverse = 1.0 / static_cast<double>(s);
  for (std::size_t j = 0; j < t; ++j) {
    std::fill(outA.begin(), outA.end(), 0.0);
    std::fill(outB.begin(), outB.end(), 0.0);
    for (std::size_t pair = pairStart_[j]; pair < pairStart_[j + 1]; ++pair) {
      const double* spectrum = pairSpectrum_.data() + pair * h;
      const double* inA = a.data() + pairInput_[pair] * h;
      const double* inB = b.data() + pairInput_[pair] * h;
      for (std::size_t k = 0; k < h; ++k) {
        outA[k] += spectrum[k] * inA[k];
        outB[k] += spectrum[k] * inB[k];
      }
    }
    for (std::size_t k = 1; k < h; ++k) {
      const double weight = (s % 2 == 0 && k == h - 1) ? 1.0 : 2.0;  // the Nyquist term counts once
      outA[k] *= weight;
      outB[k] *= weight;
    }
    for (std::size_t i = 0; i < s; ++i) {
      double value = outA[0];
      for (std::size_t k = 1; k < h; ++k) value += outA[k] * cosTable_[k * s + i] + outB[k] * sinTable_[k * s + i];
      smoothed.values[i * t + j] = value * inverse;
    }
  }
}

// The same sums with each row's transforms by FFT: X_j'(k) = a − i b (the direct form's a, b),
// Y_j(k) = Σ_j' K̂_jj'(k) X_j'(k), and the inverse of Y_j's half spectrum is the output row.
void AngularSmoother::applySpectralFft(const CGammaMatrix& matrix, CGammaMatrix& smoothed) const {
  const std::size_t s = cCount_, t = gammaCount_, h = frequencies_;
  const auto n = static_cast<Eigen::DenseIndex>(s);
  Eigen::FFT<double> fft = halfSpectrumFft();
  std::vector<double> row(s);
  std::vector<std::complex<double>> spectrum(h);
  // The transforms' real and imaginary parts apart, so that the sums over pairs vectorize, four
  // pairs a pass over the output row (fewer loads and stores of it per multiply): 3.7 → 2.5 ms
  // on 360 × 181 at σ 20° against summing std::complex values one pair at a time. (What is left
  // is mostly reading the pair spectra, 27 MB there.)
  std::vector<double> re(t * h), im(t * h), outRe(h), outIm(h);
  for (std::size_t j = 0; j < t; ++j) {
    for (std::size_t i = 0; i < s; ++i) row[i] = matrix.values[i * t + j];
    fft.fwd(spectrum.data(), row.data(), n);
    for (std::size_t k = 0; k < h; ++k) {
      re[j * h + k] = spectrum[k].real();
      im[j * h + k] = spectrum[k].imag();
    }
  }
  for (std::size_t j = 0; j < t; ++j) {
    std::fill(outRe.begin(), outRe.end(), 0.0);
    std::fill(outIm.begin(), outIm.end(), 0.0);
    double* oRe = outRe.data();
    double* oIm = outIm.data();
    const std::size_t end = pairStart_[j + 1];
    std::size_t pair = pairStart_[j];
    for (; pair + 4 <= end; pair += 4) {
      const double* k0 = pairSpectrum_.data() + pair * h;
      const double* k1 = k0 + h;
      const double* k2 = k1 + h;
      const double* k3 = k2 + h;
      const std::size_t i0 = pairInput_[pair] * h, i1 = pairInput_[pair + 1] * h, i2 = pairInput_[pair + 2] * h,
                        i3 = pairInput_[pair + 3] * h;
      const double *r0 = re.data() + i0, *r1 = re.data() + i1, *r2 = re.data() + i2, *r3 = re.data() + i3;
      const double *m0 = im.data() + i0, *m1 = im.data() + i1, *m2 = im.data() + i2, *m3 = im.data() + i3;
      for (std::size_t k = 0; k < h; ++k) {
        oRe[k] += k0[k] * r0[k] + k1[k] * r1[k] + k2[k] * r2[k] + k3[k] * r3[k];
        oIm[k] += k0[k] * m0[k] + k1[k] * m1[k] + k2[k] * m2[k] + k3[k] * m3[k];
      }
    }
    for (; pair < end; ++pair) {
      const double* kernel = pairSpectrum_.data() + pair * h;
      const double* r = re.data() + pairInput_[pair] * h;
      const double* m = im.data() + pairInput_[pair] * h;
      for (std::size_t k = 0; k < h; ++k) {
        oRe[k] += kernel[k] * r[k];
        oIm[k] += kernel[k] * m[k];
      }
    }
    for (std::size_t k = 0; k < h; ++k) spectrum[k] = {oRe[k], oIm[k]};
    fft.inv(row.data(), spectrum.data(), n);
    for (std::size_t i = 0; i < s; ++i) smoothed.values[i * t + j] = row[i];
  }
}

}  // namespace reflector
