#pragma once
// The C-γ intensity matrix, the common language of the whole project.
//
// Conventions (fixed project-wide):
//  - γ = 0° is nadir (−z), γ = 180° zenith (+z); C = 0° along +x, C = 90° along +y.
//    The direction of (C, γ) is d = (sin γ cos C, sin γ sin C, −cos γ).
//  - s C angles in degrees, ascending, in [0, 360); t γ angles in degrees, ascending, in [0, 180].
//  - Values in candela (or cd/klm when flagged), stored C-major: value(i, j) = values[i * t + j].
//  - The cell of entry (i, j) reaches halfway to its neighbours. In C it wraps around 360°.
//    In γ the first cell starts at 0° when the first angle is 0°, the last ends at 180° when
//    the last angle is 180°, otherwise half a step beyond the end angle (clamped to [0°, 180°]);
//    in a matrix read from an IES or EULUMDAT file (horizonBounded) an end angle of 90° bounds
//    its cell there too: LM-63's 0–90° file is a lower hemisphere, a 90–180° file an upper one.
//    Its solid angle is ω_ij = ΔC_i (radians) × (cos γ_lo − cos γ_hi).

#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "core/math.h"

namespace reflector {

enum class IntensityUnit { Candela, CandelaPerKilolumen };

struct CGammaMatrix {
  std::vector<double> cAngles;      // degrees, ascending, in [0, 360)
  std::vector<double> gammaAngles;  // degrees, ascending, in [0, 180]
  std::vector<double> values;       // C-major, cAngles.size() × gammaAngles.size()
  IntensityUnit unit = IntensityUnit::Candela;
  // An end γ angle of 90° bounds its cell at the horizon (set by the IES and EULUMDAT readers:
  // such a file holds one hemisphere; kept by copies, not by resample(), whose grid is the
  // caller's: `convert` keeps it, a target resampled onto the tool's grid takes the tool's cells).
  // Otherwise the end cell reaches half a step beyond 90° like any other end angle but the poles.
  bool horizonBounded = false;

  std::size_t cCount() const { return cAngles.size(); }
  std::size_t gammaCount() const { return gammaAngles.size(); }
  double& at(std::size_t cIndex, std::size_t gammaIndex) { return values[cIndex * gammaAngles.size() + gammaIndex]; }
  double at(std::size_t cIndex, std::size_t gammaIndex) const {
    return values[cIndex * gammaAngles.size() + gammaIndex];
  }
  bool sameGrid(const CGammaMatrix& other) const;
  // A short readable summary for test failures: counts, ranges, value range.
  std::string toString() const;
};

// A grid with cCount C angles evenly over [0°, 360) and gammaCount γ angles evenly over
// [gammaMinDeg, gammaMaxDeg] (both ends included), every value set to value.
CGammaMatrix makeGridMatrix(std::size_t cCount, std::size_t gammaCount, double gammaMinDeg = 0.0,
                            double gammaMaxDeg = 180.0, double value = 0.0);

// The largest intensity a matrix may hold (cd or cd/klm): a thousand times the brightest
// searchlights', so that fluxes and errors stay finite (1e308 cd made the flux inf).
inline constexpr double kMaxIntensity = 1e12;

// Throws InputError (message prefixed by source) unless the angles are sorted, unique, in
// range, and values are finite, non-negative, at most kMaxIntensity and sized s × t.
void validateMatrix(const CGammaMatrix& matrix, const std::string& source);

// Unit direction of (C, γ) in degrees.
Vec3 directionFromCGamma(double cDeg, double gammaDeg);
struct CGammaAngles {
  double cDeg;      // [0, 360)
  double gammaDeg;  // [0, 180]
};
// (C, γ) in degrees of a direction (need not be normalized; must be non-zero).
CGammaAngles cGammaFromDirection(const Vec3& direction);

struct CellBounds {
  double cLoDeg, cHiDeg;  // cLo may be negative and cHi may exceed 360 (the cell wraps)
  double gammaLoDeg, gammaHiDeg;
};
CellBounds cellBounds(const CGammaMatrix& matrix, std::size_t cIndex, std::size_t gammaIndex);
// Solid angle of cell (i, j) in steradians.
double cellSolidAngle(const CGammaMatrix& matrix, std::size_t cIndex, std::size_t gammaIndex);
// Every cell's solid angle, C-major like values. Sums to 4π for a full γ range.
std::vector<double> cellSolidAngles(const CGammaMatrix& matrix);

// Calls visit(cDeg, gammaDeg) at the n × n midpoints of the cell split evenly in C and in
// cos γ, i.e. into n² parts of equal solid angle: the midpoint rule for the cell's mean of a
// function over directions.
template <class Visit>
void forEachCellMidpoint(const CellBounds& bounds, int n, Visit&& visit) {
  const double cosLo = std::cos(radians(bounds.gammaLoDeg)), cosHi = std::cos(radians(bounds.gammaHiDeg));
  for (int a = 0; a < n; ++a) {
    const double cDeg = bounds.cLoDeg + (bounds.cHiDeg - bounds.cLoDeg) * (a + 0.5) / n;
    for (int g = 0; g < n; ++g) {
      const double cosGamma = cosLo + (cosHi - cosLo) * (g + 0.5) / n;
      visit(cDeg, degrees(std::acos(cosGamma)));
    }
  }
}

// The same midpoints as directions: visit(directionFromCGamma(cDeg, gammaDeg)) with the very
// doubles forEachCellMidpoint gives, the sines and cosines of the n C and n γ values computed
// once each instead of at every one of the n² points (a 360 × 181 grid's fast-method set-up
// spent most of its time there).
template <class Visit>
void forEachCellMidpointDirection(const CellBounds& bounds, int n, Visit&& visit) {
  const double cosLo = std::cos(radians(bounds.gammaLoDeg)), cosHi = std::cos(radians(bounds.gammaHiDeg));
  thread_local std::vector<double> sinGamma, cosGamma;
  sinGamma.resize(static_cast<std::size_t>(n));
  cosGamma.resize(static_cast<std::size_t>(n));
  for (int g = 0; g < n; ++g) {
    const double gammaDeg = degrees(std::acos(cosLo + (cosHi - cosLo) * (g + 0.5) / n));
    const double radiansGamma = radians(gammaDeg);
    sinGamma[static_cast<std::size_t>(g)] = std::sin(radiansGamma);
    cosGamma[static_cast<std::size_t>(g)] = std::cos(radiansGamma);
  }
  for (int a = 0; a < n; ++a) {
    const double c = radians(bounds.cLoDeg + (bounds.cHiDeg - bounds.cLoDeg) * (a + 0.5) / n);
    const double cosC = std::cos(c), sinC = std::sin(c);
    for (int g = 0; g < n; ++g) {
      const double s = sinGamma[static_cast<std::size_t>(g)];
      visit(Vec3(s * cosC, s * sinC, -cosGamma[static_cast<std::size_t>(g)]));
    }
  }
}

// The cell that contains direction (C, γ), or false when γ lies outside the γ cells.
struct CellIndex {
  std::size_t cIndex, gammaIndex;
};
bool locateCell(const CGammaMatrix& matrix, double cDeg, double gammaDeg, CellIndex& cell);

// Bilinear interpolation over the whole sphere (the paper's extension of the discrete matrix):
// wraps in C; a row at γ = 0° or 180° counts as its C-average (one direction), so the result
// is continuous across C = 360° and at both poles. Between the end γ angle and its cell edge
// the end row holds; beyond the γ cells the intensity is 0.
double interpolate(const CGammaMatrix& matrix, double cDeg, double gammaDeg);

// The paper's pole correction: rows at γ = 0° and γ = 180° are single directions; set each to
// its C-average. Call after every manipulation that may break it.
void correctPoles(CGammaMatrix& matrix);

// Each γ row replaced by its mean over C weighted by the cells' solid angles (the row's flux
// over its solid angle): the distribution of a rotationally symmetric luminaire with the same
// flux in every γ zone. Pole rows stay single directions.
CGammaMatrix averagedOverC(CGammaMatrix matrix);

// Interpolates onto another grid (C angles in [0, 360), γ in [0, 180]); poles corrected. The
// result's cells follow the default rule (horizonBounded false) whatever the source's.
CGammaMatrix resample(const CGammaMatrix& matrix, const std::vector<double>& cAngles,
                      const std::vector<double>& gammaAngles);

// The same keeping the flux where the new grid is coarser: along each axis a cell that holds
// two or more source angles (its edges included) gets the source cells' values weighted by how
// much of it each covers (C: angle, γ: solid angle; the source's cells as cellBounds gives them,
// so light beyond the source's last cell is none) — the cell rule's flux is kept exactly (a
// point-sampled single C plane of an asymmetric luminaire held 54 % more flux than it); a cell
// that holds at most one is interpolated as resample() does (an unchanged grid comes back as it
// was). Cells as horizonBounded says (the result carries it).
CGammaMatrix resampleByCells(const CGammaMatrix& matrix, const std::vector<double>& cAngles,
                             const std::vector<double>& gammaAngles, bool horizonBounded);

// Σ I_ij ω_ij: lumens for a candela matrix (lm/klm for cd/klm).
double luminousFlux(const CGammaMatrix& matrix);
struct FluxSplit {
  double total = 0, downward = 0, upward = 0;  // lm; downward: γ < 90°, upward: γ > 90°
};
// Like luminousFlux, with cells that straddle γ = 90° split exactly at the horizon.
FluxSplit fluxSplit(const CGammaMatrix& matrix);

struct PeakIntensity {
  double value = 0, cDeg = 0, gammaDeg = 0;
};
PeakIntensity peakIntensity(const CGammaMatrix& matrix);

// The spread of the light in the vertical plane through C = cDeg and C = cDeg + 180°: the angle
// between the two directions, one each side of the plane's peak, where the intensity
// (interpolate) first falls to `fraction` of that peak — the beam angle at 0.5, the field angle
// at 0.1 (CIE / IES usage). Degrees; nothing when the plane holds no light or the intensity
// does not fall that far on both sides (an isotropic lamp). Read on a 0.01° sampling of the
// bilinear interpolation, crossings interpolated linearly.
std::optional<double> spreadAngle(const CGammaMatrix& matrix, double cDeg, double fraction);

void scale(CGammaMatrix& matrix, double factor);

// The paper's distance, equation (1): sqrt(Σ ω_ij (A_ij − B_ij)²) over the cells of the
// target B. When A has another grid it is interpolated at B's angles. Units: cd·sr^½.
double error2(const CGammaMatrix& candidate, const CGammaMatrix& target);
// error2 / sqrt(Σ ω_ij B_ij²): dimensionless; 0 for a perfect match, 1 for an all-zero candidate.
double relativeError2(const CGammaMatrix& candidate, const CGammaMatrix& target);

// error2 split in quadrature about each γ row's mean over C (error2² = cAverage² + ripple²):
// cAverage from the rows' solid-angle-weighted mean differences, ripple from what is left about
// them. For a rotational reflector under a circular border about its axis the first is the
// profile's share; the second is the C pattern, there the print of the square lattice's facets
// (another border prints its own, which the profile moves too). A traced far field's Monte Carlo
// noise lies mostly in the ripple: compare with the target reflector's own split. No bar.
struct Error2Split {
  double cAverage = 0, ripple = 0;  // cd·sr^½
};
Error2Split error2Split(const CGammaMatrix& candidate, const CGammaMatrix& target);

}  // namespace reflector
