#include "optimize/mapped_start.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "core/math.h"

namespace reflector {
namespace {

constexpr int kAveragingPlanes = 16;  // C planes the lamp's intensity is averaged over
constexpr int kRowSamples = 16;       // points per γ row for the lamp's direct flux

// The lamp's intensity at θ from the nadir, averaged over C (cd).
double averagedIntensity(const LampSampler& lamp, double theta) {
  const double s = std::sin(theta), c = std::cos(theta);
  double sum = 0.0;
  for (int k = 0; k < kAveragingPlanes; ++k) {
    const double phi = 2.0 * kPi * (k + 0.5) / kAveragingPlanes;
    sum += lamp.intensity(Vec3(s * std::cos(phi), s * std::sin(phi), -c));
  }
  return sum / kAveragingPlanes;
}

using Rows = RayMapper::Rows;

// The target's reflected flux per γ row (cumulative[j + 1] after row j) and the rows' γ edges.
Rows reflectedRows(const CGammaMatrix& target, const LampSampler& lamp, double directEdge) {
  Rows rows;
  rows.cumulative.push_back(0.0);
  for (std::size_t j = 0; j < target.gammaCount(); ++j) {
    const CellBounds bounds = cellBounds(target, 0, j);
    const double lo = radians(bounds.gammaLoDeg), hi = radians(bounds.gammaHiDeg);
    double flux = 0.0;
    for (std::size_t i = 0; i < target.cCount(); ++i) {
      flux += std::max(0.0, target.at(i, j)) * cellSolidAngle(target, i, j);
    }
    // What the bare lamp sends straight into the row: its light below the rim.
    const double top = std::min(hi, directEdge);
    if (top > lo) {
      const double cosLo = std::cos(lo), cosTop = std::cos(top);
      double direct = 0.0;
      for (int k = 0; k < kRowSamples; ++k) {
        const double cosGamma = cosLo - (k + 0.5) / kRowSamples * (cosLo - cosTop);
        direct += averagedIntensity(lamp, std::acos(std::clamp(cosGamma, -1.0, 1.0)));
      }
      flux -= direct / kRowSamples * 2.0 * kPi * (cosLo - cosTop);
    }
    rows.lo.push_back(lo);
    rows.hi.push_back(hi);
    rows.cumulative.push_back(rows.cumulative.back() + std::max(0.0, flux));
  }
  return rows;
}

// γ (rad) below which the share u ∈ [0, 1] of the rows' reflected flux lies, uniform in cos γ
// within a row.
double gammaOfShare(const Rows& rows, double u) {
  const double total = rows.cumulative.back();
  const double wanted = std::clamp(u, 0.0, 1.0) * total;
  auto it = std::lower_bound(rows.cumulative.begin() + 1, rows.cumulative.end(), wanted);
  if (it == rows.cumulative.end()) it = rows.cumulative.end() - 1;
  const std::size_t j = static_cast<std::size_t>(it - rows.cumulative.begin()) - 1;
  const double rowFlux = rows.cumulative[j + 1] - rows.cumulative[j];
  const double f = rowFlux > 0.0 ? std::clamp((wanted - rows.cumulative[j]) / rowFlux, 0.0, 1.0) : 0.0;
  const double cosLo = std::cos(rows.lo[j]), cosHi = std::cos(rows.hi[j]);
  return std::acos(std::clamp(cosLo - f * (cosLo - cosHi), -1.0, 1.0));
}

// Integrates one mapping from the rim at (rimRadius, 0); false when it is no height field.
bool integrate(const Rows& rows, const std::vector<double>& lampShare, double theta0, double step,
               double lampHeight, double rimRadius, bool acrossAxis, bool reversed, MappedProfile& profile) {
  const std::size_t n = lampShare.size() - 1;
  auto beta = [&](double share) {
    const double gamma = gammaOfShare(rows, reversed ? 1.0 - share : share);
    return acrossAxis ? -gamma : gamma;
  };
  const double minHalfAngle = std::sin(radians(0.5));
  double logRho = 0.5 * std::log(rimRadius * rimRadius + lampHeight * lampHeight);
  std::vector<double> radius{rimRadius}, height{0.0};
  for (std::size_t k = 0; k < n; ++k) {
    // The midpoint rule on ln ρ, β at the step's middle.
    const double theta = theta0 + (static_cast<double>(k) + 0.5) * step;
    const double half = 0.5 * (beta(0.5 * (lampShare[k] + lampShare[k + 1])) - theta);
    if (std::abs(std::sin(half)) < minHalfAngle) return false;  // a grazing ray
    logRho += step * std::cos(half) / std::sin(half);
    const double next = theta0 + static_cast<double>(k + 1) * step, rho = std::exp(logRho);
    if (!std::isfinite(rho)) return false;
    const double r = k + 1 == n ? 0.0 : rho * std::sin(next);
    if (r > radius.back() + 1e-9 * rimRadius) return false;  // the profile folds over
    radius.push_back(r);
    height.push_back(lampHeight - rho * std::cos(next));
  }
  std::reverse(radius.begin(), radius.end());
  std::reverse(height.begin(), height.end());
  profile.radiusMm = std::move(radius);
  profile.heightMm = std::move(height);
  profile.rimRadiusMm = rimRadius;
  profile.acrossAxis = acrossAxis;
  profile.reversed = reversed;
  return true;
}

}  // namespace

RayMapper::RayMapper(const CGammaMatrix& target, const LampSampler& lamp, double borderRadiusMm, int steps)
    : lamp_(lamp),
      borderRadiusMm_(borderRadiusMm),
      lampHeightMm_(lamp.lamp().positionMm.z),
      steps_(steps > 1 ? static_cast<std::size_t>(steps) : 0) {
  // The lamp's light below the border's rim leaves directly.
  if (lampHeightMm_ > 0.0 && borderRadiusMm_ > 0.0 && target.gammaCount() > 0) {
    rows_ = reflectedRows(target, lamp_, std::atan2(borderRadiusMm_, lampHeightMm_));
  }
}

std::optional<MappedProfile> RayMapper::profile(const MappingChoice& choice) {
  const double rimRadius = choice.rimRadiusMm;
  if (rows_.cumulative.empty() || !(rows_.cumulative.back() > 0.0) || !(rimRadius > 0.0) || steps_ == 0) {
    return std::nullopt;
  }
  // The lamp's cumulative share of its flux between the rim's angle θ₀ and θ (trapezoids).
  const double theta0 = std::atan2(rimRadius, lampHeightMm_);
  const double step = (kPi - theta0) / static_cast<double>(steps_);
  if (rimRadius != shareRimMm_) {
    share_.assign(steps_ + 1, 0.0);
    double previous = averagedIntensity(lamp_, theta0) * std::sin(theta0);
    for (std::size_t k = 1; k <= steps_; ++k) {
      const double theta = theta0 + static_cast<double>(k) * step;
      const double current = averagedIntensity(lamp_, theta) * std::sin(theta);
      share_[k] = share_[k - 1] + 0.5 * (previous + current) * step;
      previous = current;
    }
    const double total = share_[steps_];
    if (total > 0.0) {
      for (double& value : share_) value /= total;
    }
    shareRimMm_ = rimRadius;
  }
  if (!(share_[steps_] > 0.0)) return std::nullopt;
  MappedProfile profile;
  if (!integrate(rows_, share_, theta0, step, lampHeightMm_, rimRadius, choice.acrossAxis, choice.reversed,
                 profile)) {
    return std::nullopt;
  }
  return profile;
}

std::optional<MappedProfile> mappedProfile(const CGammaMatrix& target, const LampSampler& lamp,
                                           double borderRadiusMm, const MappingChoice& choice, int steps) {
  return RayMapper(target, lamp, borderRadiusMm, steps).profile(choice);
}

std::vector<MappedProfile> mappedProfiles(const CGammaMatrix& target, const LampSampler& lamp,
                                          const MappedStartOptions& options) {
  std::vector<MappedProfile> profiles;
  RayMapper mapper(target, lamp, options.borderRadiusMm, options.steps);
  for (double fraction : options.rimFractions) {
    for (bool acrossAxis : {false, true}) {
      for (bool reversed : {false, true}) {
        const MappingChoice choice{fraction * options.borderRadiusMm, acrossAxis, reversed};
        if (std::optional<MappedProfile> profile = mapper.profile(choice)) {
          profiles.push_back(std::move(*profile));
        }
      }
    }
  }
  return profiles;
}

std::vector<double> mappedHeights(const Lattice& lattice, const ParameterMap& map,
                                  const MappedProfile& profile, double caseHeightMm) {
  std::vector<double> heights(lattice.pointCount(), 0.0);
  const Vec2 axis = map.axis();
  const std::vector<double>& radii = profile.radiusMm;
  for (std::size_t index : lattice.freeIndices()) {
    const Vec2 p = lattice.point(index);
    const double r = std::hypot(p.x - axis.x, p.y - axis.y);
    double z = 0.0;
    if (!radii.empty() && r <= radii.back()) {
      const std::size_t k =
          static_cast<std::size_t>(std::upper_bound(radii.begin(), radii.end(), r) - radii.begin());
      if (k == 0) {
        z = profile.heightMm.front();
      } else if (k >= radii.size()) {
        z = profile.heightMm.back();
      } else {
        const double span = radii[k] - radii[k - 1];
        const double t = span > 0.0 ? (r - radii[k - 1]) / span : 0.0;
        z = profile.heightMm[k - 1] + t * (profile.heightMm[k] - profile.heightMm[k - 1]);
      }
    }
    heights[index] = std::clamp(z, 0.0, caseHeightMm);
  }
  return map.symmetrizeWithin(heights, 0.0, caseHeightMm);
}

}  // namespace reflector
