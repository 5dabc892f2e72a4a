#include "photometry/cgamma_matrix.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include "core/error.h"

namespace reflector {

namespace {

bool isPoleAngle(double gammaDeg) { return gammaDeg == 0.0 || gammaDeg == 180.0; }

// Lower and upper C edges of cell i in degrees (the lower edge may be negative).
void cEdges(const std::vector<double>& c, std::size_t i, double& lo, double& hi) {
  const std::size_t s = c.size();
  if (s == 1) {
    lo = c[0] - 180.0;
    hi = c[0] + 180.0;
    return;
  }
  double previous = i == 0 ? c[s - 1] - 360.0 : c[i - 1];
  double next = i + 1 == s ? c[0] + 360.0 : c[i + 1];
  lo = 0.5 * (previous + c[i]);
  hi = 0.5 * (c[i] + next);
}

// horizon: an end angle of 90° bounds its cell (CGammaMatrix::horizonBounded).
void gammaEdges(const std::vector<double>& g, std::size_t j, double& lo, double& hi, bool horizon) {
  const std::size_t t = g.size();
  if (t == 1) {
    lo = 0.0;
    hi = 180.0;
    return;
  }
  if (j == 0) {
    lo = g[0] == 0.0 || (horizon && g[0] == 90.0) ? g[0] : std::max(0.0, g[0] - 0.5 * (g[1] - g[0]));
  } else {
    lo = 0.5 * (g[j - 1] + g[j]);
  }
  if (j + 1 == t) {
    hi = g[t - 1] == 180.0 || (horizon && g[t - 1] == 90.0) ? g[t - 1]
                                                            : std::min(180.0, g[t - 1] + 0.5 * (g[t - 1] - g[t - 2]));
  } else {
    hi = 0.5 * (g[j] + g[j + 1]);
  }
}

double rowAverage(const CGammaMatrix& m, std::size_t j) {
  double sum = 0.0;
  for (std::size_t i = 0; i < m.cCount(); ++i) sum += m.at(i, j);
  return sum / static_cast<double>(m.cCount());
}

// Value of row j at the C position given by (i0, i1, weight), pole rows counted as one direction.
double rowValue(const CGammaMatrix& m, std::size_t j, std::size_t i0, std::size_t i1, double weight) {
  if (isPoleAngle(m.gammaAngles[j])) return rowAverage(m, j);
  return (1.0 - weight) * m.at(i0, j) + weight * m.at(i1, j);
}

}  // namespace

bool CGammaMatrix::sameGrid(const CGammaMatrix& other) const {
  return cAngles == other.cAngles && gammaAngles == other.gammaAngles;
}

std::string CGammaMatrix::toString() const {
  std::ostringstream out;
  out << "CGammaMatrix[" << cCount() << " C";
  if (!cAngles.empty()) out << " " << cAngles.front() << ".." << cAngles.back();
  out << " x " << gammaCount() << " gamma";
  if (!gammaAngles.empty()) out << " " << gammaAngles.front() << ".." << gammaAngles.back();
  if (!values.empty()) {
    auto [lo, hi] = std::minmax_element(values.begin(), values.end());
    out << ", values " << *lo << ".." << *hi;
  }
  out << (unit == IntensityUnit::Candela ? " cd" : " cd/klm") << "]";
  return out.str();
}

CGammaMatrix makeGridMatrix(std::size_t cCount, std::size_t gammaCount, double gammaMinDeg, double gammaMaxDeg,
                            double value) {
  CGammaMatrix m;
  m.cAngles.resize(cCount);
  for (std::size_t i = 0; i < cCount; ++i) m.cAngles[i] = 360.0 * static_cast<double>(i) / static_cast<double>(cCount);
  m.gammaAngles.resize(gammaCount);
  for (std::size_t j = 0; j < gammaCount; ++j) {
    m.gammaAngles[j] = gammaCount == 1 ? gammaMinDeg
                                       : gammaMinDeg + (gammaMaxDeg - gammaMinDeg) * static_cast<double>(j) /
                                                           static_cast<double>(gammaCount - 1);
  }
  if (gammaCount > 1) m.gammaAngles.back() = gammaMaxDeg;  // exact end, no rounding drift
  m.values.assign(cCount * gammaCount, value);
  return m;
}

void validateMatrix(const CGammaMatrix& m, const std::string& source) {
  if (m.cAngles.empty() || m.gammaAngles.empty()) throw errorInFile(source, "the matrix has no C or no gamma angles");
  for (std::size_t i = 0; i < m.cCount(); ++i) {
    double c = m.cAngles[i];
    if (!(c >= 0.0 && c < 360.0)) {
      throw errorInFile(source, "C angle " + std::to_string(c) + " is outside [0, 360)");
    }
    if (i > 0 && !(c > m.cAngles[i - 1])) {
      throw errorInFile(source, "C angles are not strictly ascending at index " + std::to_string(i));
    }
  }
  for (std::size_t j = 0; j < m.gammaCount(); ++j) {
    double g = m.gammaAngles[j];
    if (!(g >= 0.0 && g <= 180.0)) {
      throw errorInFile(source, "gamma angle " + std::to_string(g) + " is outside [0, 180]");
    }
    if (j > 0 && !(g > m.gammaAngles[j - 1])) {
      throw errorInFile(source, "gamma angles are not strictly ascending at index " + std::to_string(j));
    }
  }
  if (m.values.size() != m.cCount() * m.gammaCount()) {
    throw errorInFile(source, "expected " + std::to_string(m.cCount() * m.gammaCount()) + " intensities, found " +
                                  std::to_string(m.values.size()));
  }
  for (std::size_t k = 0; k < m.values.size(); ++k) {
    if (!std::isfinite(m.values[k]) || m.values[k] < 0.0) {
      throw errorInFile(source, "intensity at C index " + std::to_string(k / m.gammaCount()) + ", gamma index " +
                                    std::to_string(k % m.gammaCount()) + " is negative or not finite");
    }
    if (m.values[k] > kMaxIntensity) {
      throw errorInFile(source, "intensity at C index " + std::to_string(k / m.gammaCount()) + ", gamma index " +
                                    std::to_string(k % m.gammaCount()) + " is above 1e12 (no luminaire comes near)");
    }
  }
}

Vec3 directionFromCGamma(double cDeg, double gammaDeg) {
  double c = radians(cDeg), g = radians(gammaDeg);
  return {std::sin(g) * std::cos(c), std::sin(g) * std::sin(c), -std::cos(g)};
}

CGammaAngles cGammaFromDirection(const Vec3& d) {
  double horizontal = std::hypot(d.x, d.y);
  double gamma = degrees(std::atan2(horizontal, -d.z));
  double c = horizontal > 0.0 ? wrapDegrees360(degrees(std::atan2(d.y, d.x))) : 0.0;
  return {c, gamma};
}

CellBounds cellBounds(const CGammaMatrix& m, std::size_t i, std::size_t j) {
  CellBounds b{};
  cEdges(m.cAngles, i, b.cLoDeg, b.cHiDeg);
  gammaEdges(m.gammaAngles, j, b.gammaLoDeg, b.gammaHiDeg, m.horizonBounded);
  return b;
}

double cellSolidAngle(const CGammaMatrix& m, std::size_t i, std::size_t j) {
  CellBounds b = cellBounds(m, i, j);
  return radians(b.cHiDeg - b.cLoDeg) * (std::cos(radians(b.gammaLoDeg)) - std::cos(radians(b.gammaHiDeg)));
}

std::vector<double> cellSolidAngles(const CGammaMatrix& m) {
  // ω_ij factorizes into ΔC_i × Δcos_j.
  std::vector<double> deltaC(m.cCount()), deltaCos(m.gammaCount());
  for (std::size_t i = 0; i < m.cCount(); ++i) {
    double lo, hi;
    cEdges(m.cAngles, i, lo, hi);
    deltaC[i] = radians(hi - lo);
  }
  for (std::size_t j = 0; j < m.gammaCount(); ++j) {
    double lo, hi;
    gammaEdges(m.gammaAngles, j, lo, hi, m.horizonBounded);
    deltaCos[j] = std::cos(radians(lo)) - std::cos(radians(hi));
  }
  std::vector<double> omega(m.cCount() * m.gammaCount());
  for (std::size_t i = 0; i < m.cCount(); ++i)
    for (std::size_t j = 0; j < m.gammaCount(); ++j) omega[i * m.gammaCount() + j] = deltaC[i] * deltaCos[j];
  return omega;
}

bool locateCell(const CGammaMatrix& m, double cDeg, double gammaDeg, CellIndex& cell) {
  const auto& g = m.gammaAngles;
  double firstLo, firstHi, lastLo, lastHi;
  gammaEdges(g, 0, firstLo, firstHi, m.horizonBounded);
  gammaEdges(g, g.size() - 1, lastLo, lastHi, m.horizonBounded);
  if (gammaDeg < firstLo || gammaDeg > lastHi) return false;
  // γ cell j spans [mid(j-1, j), mid(j, j+1)): count the midpoints at or below γ.
  std::size_t j = 0;
  {
    std::size_t lo = 0, hi = g.size() - 1;  // answer in [0, t-1]
    while (lo < hi) {
      std::size_t mid = (lo + hi + 1) / 2;
      if (gammaDeg >= 0.5 * (g[mid - 1] + g[mid])) lo = mid;
      else hi = mid - 1;
    }
    j = lo;
  }
  const auto& c = m.cAngles;
  const std::size_t s = c.size();
  std::size_t i = 0;
  if (s > 1) {
    double wrapEdge = 0.5 * (c[s - 1] + c[0] + 360.0);  // upper edge of the last cell
    double shifted = wrapDegrees360(cDeg);
    if (shifted >= wrapEdge) shifted -= 360.0;
    if (shifted < wrapEdge - 360.0) shifted += 360.0;
    std::size_t lo = 0, hi = s - 1;
    while (lo < hi) {
      std::size_t mid = (lo + hi + 1) / 2;
      if (shifted >= 0.5 * (c[mid - 1] + c[mid])) lo = mid;
      else hi = mid - 1;
    }
    i = lo;
  }
  cell = {i, j};
  return true;
}

double interpolate(const CGammaMatrix& m, double cDeg, double gammaDeg) {
  const auto& c = m.cAngles;
  const auto& g = m.gammaAngles;
  const std::size_t s = c.size(), t = g.size();

  // Bracket C, wrapping around 360°.
  std::size_t i0 = 0, i1 = 0;
  double weightC = 0.0;
  if (s > 1) {
    double cw = wrapDegrees360(cDeg);
    auto upper = std::upper_bound(c.begin(), c.end(), cw);
    if (upper == c.begin() || upper == c.end()) {
      // Between the last angle and the first one + 360.
      i0 = s - 1;
      i1 = 0;
      double start = c[s - 1], end = c[0] + 360.0;
      double position = cw < c[0] ? cw + 360.0 : cw;
      weightC = (position - start) / (end - start);
    } else {
      i1 = static_cast<std::size_t>(upper - c.begin());
      i0 = i1 - 1;
      weightC = (cw - c[i0]) / (c[i1] - c[i0]);
    }
  }

  // Bracket γ; outside the angles the end rows hold up to their cell edges.
  if (gammaDeg <= g[0]) {
    double lo, hi;
    gammaEdges(g, 0, lo, hi, m.horizonBounded);
    return gammaDeg >= lo ? rowValue(m, 0, i0, i1, weightC) : 0.0;
  }
  if (gammaDeg >= g[t - 1]) {
    double lo, hi;
    gammaEdges(g, t - 1, lo, hi, m.horizonBounded);
    return gammaDeg <= hi ? rowValue(m, t - 1, i0, i1, weightC) : 0.0;
  }
  std::size_t j1 = static_cast<std::size_t>(std::upper_bound(g.begin(), g.end(), gammaDeg) - g.begin());
  std::size_t j0 = j1 - 1;
  double weightGamma = (gammaDeg - g[j0]) / (g[j1] - g[j0]);
  return (1.0 - weightGamma) * rowValue(m, j0, i0, i1, weightC) + weightGamma * rowValue(m, j1, i0, i1, weightC);
}

void correctPoles(CGammaMatrix& m) {
  for (std::size_t j = 0; j < m.gammaCount(); ++j) {
    if (!isPoleAngle(m.gammaAngles[j])) continue;
    double average = rowAverage(m, j);
    for (std::size_t i = 0; i < m.cCount(); ++i) m.at(i, j) = average;
  }
}

CGammaMatrix averagedOverC(CGammaMatrix m) {
  const std::vector<double> omega = cellSolidAngles(m);
  const std::size_t gammas = m.gammaCount();
  for (std::size_t j = 0; j < gammas; ++j) {
    bool even = true;  // a row already the same everywhere is kept as it is (idempotent bit for bit)
    for (std::size_t i = 1; i < m.cCount() && even; ++i) even = m.at(i, j) == m.at(0, j);
    if (even) continue;
    double flux = 0.0, solidAngle = 0.0;
    for (std::size_t i = 0; i < m.cCount(); ++i) {
      flux += m.at(i, j) * omega[i * gammas + j];
      solidAngle += omega[i * gammas + j];
    }
    const double mean = solidAngle > 0.0 ? flux / solidAngle : rowAverage(m, j);
    for (std::size_t i = 0; i < m.cCount(); ++i) m.at(i, j) = mean;
  }
  return m;
}

CGammaMatrix resample(const CGammaMatrix& m, const std::vector<double>& cAngles,
                      const std::vector<double>& gammaAngles) {
  CGammaMatrix out;
  out.cAngles = cAngles;
  out.gammaAngles = gammaAngles;
  out.unit = m.unit;
  out.values.resize(cAngles.size() * gammaAngles.size());
  for (std::size_t i = 0; i < cAngles.size(); ++i)
    for (std::size_t j = 0; j < gammaAngles.size(); ++j) out.at(i, j) = interpolate(m, cAngles[i], gammaAngles[j]);
  correctPoles(out);
  return out;
}

namespace {

// Along one axis of an output cell [lo, hi]: the source cells it overlaps and by how much (C:
// degrees, the source's cells repeated every 360°; γ: the cosine measure), when the cell holds
// two or more source angles (the grid is coarser there); none when it does not (interpolated).
struct Overlaps {
  std::vector<std::size_t> index;
  std::vector<double> amount;
  double total = 0;  // the output cell's own measure
};
Overlaps cellOverlaps(const CGammaMatrix& m, bool alongC, double lo, double hi) {
  Overlaps o;
  const std::vector<double>& angles = alongC ? m.cAngles : m.gammaAngles;
  std::size_t held = 0;
  for (double a : angles) {
    if (alongC) {
      for (double shifted = a + 360.0 * std::ceil((lo - a) / 360.0); shifted <= hi; shifted += 360.0) ++held;
    } else if (a >= lo && a <= hi) {
      ++held;
    }
  }
  if (held < 2) return o;
  auto cosDeg = [](double a) { return std::cos(radians(a)); };
  o.total = alongC ? hi - lo : cosDeg(lo) - cosDeg(hi);
  for (std::size_t k = 0; k < angles.size(); ++k) {
    const CellBounds b = alongC ? cellBounds(m, k, 0) : cellBounds(m, 0, k);
    if (alongC) {
      double overlap = 0.0;
      for (double shift = 360.0 * std::floor((lo - b.cHiDeg) / 360.0); b.cLoDeg + shift < hi; shift += 360.0) {
        overlap += std::max(0.0, std::min(hi, b.cHiDeg + shift) - std::max(lo, b.cLoDeg + shift));
      }
      if (overlap > 0.0) {
        o.index.push_back(k);
        o.amount.push_back(overlap);
      }
    } else {
      const double a = std::max(lo, b.gammaLoDeg), c = std::min(hi, b.gammaHiDeg);
      if (c > a) {
        o.index.push_back(k);
        o.amount.push_back(cosDeg(a) - cosDeg(c));
      }
    }
  }
  return o;
}

}  // namespace

CGammaMatrix resampleByCells(const CGammaMatrix& m, const std::vector<double>& cAngles,
                             const std::vector<double>& gammaAngles, bool horizonBounded) {
  CGammaMatrix out;
  out.cAngles = cAngles;
  out.gammaAngles = gammaAngles;
  out.unit = m.unit;
  out.horizonBounded = horizonBounded;
  out.values.resize(cAngles.size() * gammaAngles.size());
  // Per column and per row once; a cell's value is their product.
  std::vector<Overlaps> columns, rows;
  for (std::size_t i = 0; i < cAngles.size(); ++i) {
    const CellBounds b = cellBounds(out, i, 0);
    columns.push_back(cellOverlaps(m, true, b.cLoDeg, b.cHiDeg));
  }
  for (std::size_t j = 0; j < gammaAngles.size(); ++j) {
    const CellBounds b = cellBounds(out, 0, j);
    rows.push_back(cellOverlaps(m, false, std::max(b.gammaLoDeg, 0.0), std::min(b.gammaHiDeg, 180.0)));
  }
  for (std::size_t i = 0; i < cAngles.size(); ++i) {
    const Overlaps& column = columns[i];
    for (std::size_t j = 0; j < gammaAngles.size(); ++j) {
      const Overlaps& row = rows[j];
      double value = 0.0;
      if (column.index.empty() && row.index.empty()) {
        value = interpolate(m, cAngles[i], gammaAngles[j]);
      } else if (row.index.empty()) {
        // Coarser in C: the source planes' values at this γ, by their overlaps.
        for (std::size_t a = 0; a < column.index.size(); ++a) {
          value += column.amount[a] * interpolate(m, m.cAngles[column.index[a]], gammaAngles[j]);
        }
        value /= column.total;
      } else if (column.index.empty()) {
        for (std::size_t g = 0; g < row.index.size(); ++g) {
          value += row.amount[g] * interpolate(m, cAngles[i], m.gammaAngles[row.index[g]]);
        }
        value = row.total > 0.0 ? value / row.total : interpolate(m, cAngles[i], gammaAngles[j]);
      } else {
        for (std::size_t a = 0; a < column.index.size(); ++a) {
          for (std::size_t g = 0; g < row.index.size(); ++g) {
            value += column.amount[a] * row.amount[g] * m.at(column.index[a], row.index[g]);
          }
        }
        value = row.total > 0.0 ? value / (column.total * row.total) : interpolate(m, cAngles[i], gammaAngles[j]);
      }
      out.at(i, j) = value;
    }
  }
  correctPoles(out);
  return out;
}

double luminousFlux(const CGammaMatrix& m) {
  std::vector<double> omega = cellSolidAngles(m);
  return std::inner_product(m.values.begin(), m.values.end(), omega.begin(), 0.0);
}

FluxSplit fluxSplit(const CGammaMatrix& m) {
  FluxSplit split;
  for (std::size_t i = 0; i < m.cCount(); ++i) {
    for (std::size_t j = 0; j < m.gammaCount(); ++j) {
      CellBounds b = cellBounds(m, i, j);
      double deltaC = radians(b.cHiDeg - b.cLoDeg);
      double cosLo = std::cos(radians(b.gammaLoDeg)), cosHi = std::cos(radians(b.gammaHiDeg));
      double value = m.at(i, j);
      // Split the cell at the horizon: cos 90° = 0.
      double down = b.gammaLoDeg < 90.0 ? deltaC * (cosLo - std::max(cosHi, 0.0)) : 0.0;
      double up = b.gammaHiDeg > 90.0 ? deltaC * (std::min(cosLo, 0.0) - cosHi) : 0.0;
      split.downward += value * down;
      split.upward += value * up;
    }
  }
  split.total = split.downward + split.upward;
  return split;
}

PeakIntensity peakIntensity(const CGammaMatrix& m) {
  PeakIntensity peak;
  if (m.values.empty()) return peak;
  auto it = std::max_element(m.values.begin(), m.values.end());
  std::size_t k = static_cast<std::size_t>(it - m.values.begin());
  peak.value = *it;
  peak.cDeg = m.cAngles[k / m.gammaCount()];
  peak.gammaDeg = m.gammaAngles[k % m.gammaCount()];
  return peak;
}

std::optional<double> spreadAngle(const CGammaMatrix& m, double cDeg, double fraction) {
  if (m.values.empty() || !(fraction > 0.0 && fraction < 1.0)) return std::nullopt;
  // Around the plane's full circle, θ in [−180°, 180°): γ = θ in the plane C, γ = −θ in the plane
  // C + 180° (so an uplight's beam about the zenith is read across θ = ±180° too).
  constexpr long kSteps = 36000;  // 0.01°
  constexpr double kStep = 360.0 / kSteps;
  std::vector<double> value(kSteps);
  long peak = 0;
  for (long k = 0; k < kSteps; ++k) {
    const double theta = -180.0 + kStep * static_cast<double>(k);
    value[k] = theta >= 0.0 ? interpolate(m, cDeg, theta) : interpolate(m, std::fmod(cDeg + 180.0, 360.0), -theta);
    if (value[k] > value[peak]) peak = k;
  }
  if (!(value[peak] > 0.0)) return std::nullopt;
  const double level = fraction * value[peak];
  // The angle from the peak to the first crossing of the level one way round, or nothing.
  auto crossing = [&](long direction) -> std::optional<double> {
    for (long steps = 1; steps < kSteps; ++steps) {
      const double before = value[(peak + direction * (steps - 1) + kSteps) % kSteps];
      const double here = value[(peak + direction * steps + kSteps) % kSteps];
      if (here < level) return kStep * (static_cast<double>(steps - 1) + (before - level) / (before - here));
    }
    return std::nullopt;
  };
  const std::optional<double> right = crossing(1), left = crossing(-1);
  if (!right || !left) return std::nullopt;
  return *right + *left;
}

void scale(CGammaMatrix& m, double factor) {
  for (double& v : m.values) v *= factor;
}

double error2(const CGammaMatrix& candidate, const CGammaMatrix& target) {
  std::vector<double> omega = cellSolidAngles(target);
  const bool same = candidate.sameGrid(target);
  double sum = 0.0;
  for (std::size_t i = 0; i < target.cCount(); ++i) {
    for (std::size_t j = 0; j < target.gammaCount(); ++j) {
      double a = same ? candidate.at(i, j) : interpolate(candidate, target.cAngles[i], target.gammaAngles[j]);
      double d = a - target.at(i, j);
      sum += omega[i * target.gammaCount() + j] * d * d;
    }
  }
  return std::sqrt(sum);
}

Error2Split error2Split(const CGammaMatrix& candidate, const CGammaMatrix& target) {
  std::vector<double> omega = cellSolidAngles(target);
  const bool same = candidate.sameGrid(target);
  const std::size_t t = target.gammaCount();
  double average = 0.0, ripple = 0.0;
  std::vector<double> d(target.cCount());
  for (std::size_t j = 0; j < t; ++j) {
    double weight = 0.0, mean = 0.0;
    for (std::size_t i = 0; i < target.cCount(); ++i) {
      const double a = same ? candidate.at(i, j) : interpolate(candidate, target.cAngles[i], target.gammaAngles[j]);
      d[i] = a - target.at(i, j);
      weight += omega[i * t + j];
      mean += omega[i * t + j] * d[i];
    }
    if (!(weight > 0.0)) continue;
    mean /= weight;
    average += weight * mean * mean;
    for (std::size_t i = 0; i < target.cCount(); ++i) ripple += omega[i * t + j] * (d[i] - mean) * (d[i] - mean);
  }
  return {std::sqrt(average), std::sqrt(ripple)};
}

double relativeError2(const CGammaMatrix& candidate, const CGammaMatrix& target) {
  std::vector<double> omega = cellSolidAngles(target);
  double norm = 0.0;
  for (std::size_t k = 0; k < target.values.size(); ++k) norm += omega[k] * target.values[k] * target.values[k];
  double error = error2(candidate, target);
  if (norm == 0.0) return error == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
  return error / std::sqrt(norm);
}

}  // namespace reflector
