#include "optimize/mapped_start.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "core/math.h"

using namespace reflector;

namespace {

constexpr double kLampHeight = 15.0, kBorder = 80.0, kFlux = 1500.0;
const double kIntensity = kFlux / (4.0 * kPi);  // the isotropic lamp's candela

Lamp isotropicLamp() {
  Lamp lamp;
  lamp.positionMm = Vec3(0.0, 0.0, kLampHeight);
  lamp.fluxLm = kFlux;
  return lamp;
}

// A rotational target on 0.5° rows: the bare lamp below the border's rim plus reflected(γ)
// (cd) wherever γ ≤ spreadDeg.
template <class Reflected>
CGammaMatrix target(double spreadDeg, Reflected&& reflected) {
  CGammaMatrix matrix = makeGridMatrix(1, 361, 0.0, 180.0);
  const double rimDeg = degrees(std::atan2(kBorder, kLampHeight));
  for (std::size_t j = 0; j < matrix.gammaCount(); ++j) {
    const double gamma = matrix.gammaAngles[j];
    matrix.at(0, j) = (gamma < rimDeg ? kIntensity : 0.0) + (gamma <= spreadDeg ? reflected(gamma) : 0.0);
  }
  return matrix;
}

const MappedProfile* find(const std::vector<MappedProfile>& profiles, double rimFraction, bool acrossAxis,
                          bool reversed) {
  for (const MappedProfile& profile : profiles) {
    if (std::abs(profile.rimRadiusMm - rimFraction * kBorder) < 1e-9 && profile.acrossAxis == acrossAxis &&
        profile.reversed == reversed) {
      return &profile;
    }
  }
  return nullptr;
}

// The profile's height at radius r (linear between its points).
double heightAt(const MappedProfile& profile, double r) {
  const auto& radii = profile.radiusMm;
  const std::size_t k =
      static_cast<std::size_t>(std::upper_bound(radii.begin(), radii.end(), r) - radii.begin());
  if (k == 0) return profile.heightMm.front();
  if (k >= radii.size()) return profile.heightMm.back();
  const double t = (r - radii[k - 1]) / (radii[k] - radii[k - 1]);
  return profile.heightMm[k - 1] + t * (profile.heightMm[k] - profile.heightMm[k - 1]);
}

// Reflects the lamp's meridional rays off the profile's polyline (independently of the
// integration: the segment each ray meets, its own normal) and returns the reflected flux per
// 0.5° row of |β|, normalized to sum to 1, with the share of rays sent across the axis.
std::vector<double> reflectedShares(const MappedProfile& profile, double& acrossShare) {
  std::vector<double> shares(361, 0.0);
  acrossShare = 0.0;
  const double theta0 = std::atan2(profile.rimRadiusMm, kLampHeight);
  const int rays = 200000;
  double total = 0.0;
  std::size_t segment = profile.radiusMm.size() - 1;  // from the rim inwards, as θ grows
  for (int k = 0; k < rays; ++k) {
    const double theta = theta0 + (kPi - theta0) * (k + 0.5) / rays;
    const Vec2 direction(std::sin(theta), -std::cos(theta));  // (r, z) from the lamp
    // The segment between points a (inner) and b (outer) the ray meets: its polar angles bracket θ.
    auto angleOf = [&](std::size_t i) {
      return std::atan2(profile.radiusMm[i], kLampHeight - profile.heightMm[i]);
    };
    while (segment > 1 && angleOf(segment - 1) < theta) --segment;
    const Vec2 a(profile.radiusMm[segment - 1], profile.heightMm[segment - 1] - kLampHeight);
    const Vec2 b(profile.radiusMm[segment], profile.heightMm[segment] - kLampHeight);
    const Vec2 tangent = glm::normalize(b - a);
    const Vec2 normal(-tangent.y, tangent.x);
    const Vec2 out = direction - 2.0 * glm::dot(direction, normal) * normal;
    const double beta = std::atan2(out.x, -out.y);  // signed, from the nadir towards +r
    const double weight = std::sin(theta);          // the isotropic lamp's flux per dθ
    const std::size_t row =
        std::min<std::size_t>(360, static_cast<std::size_t>(std::lround(degrees(std::abs(beta)) / 0.5)));
    shares[row] += weight;
    if (beta < -1e-6) acrossShare += weight;
    total += weight;
  }
  for (double& share : shares) share /= total;
  acrossShare /= total;
  return shares;
}

}  // namespace

TEST_CASE("the mapping of a collimated beam is the paraboloid focused on the lamp through the rim") {
  // All reflected flux in the nadir row (γ ≤ 0.25°): every mapping sends the rays to β ≈ 0,
  // so every profile is ρ = ρ₀ (1 − cos θ₀) / (1 − cos θ), the paraboloid with its focus at the
  // lamp that meets the rim.
  const LampSampler lamp(isotropicLamp());
  const std::vector<MappedProfile> profiles =
      mappedProfiles(target(0.0, [](double) { return 1e5; }), lamp, {kBorder});
  REQUIRE(profiles.size() == 24);  // 6 rims × 4 mappings
  for (const MappedProfile& profile : profiles) {
    CAPTURE(profile.rimRadiusMm);
    CAPTURE(profile.acrossAxis);
    CAPTURE(profile.reversed);
    const double rho0 = std::hypot(profile.rimRadiusMm, kLampHeight),
                 theta0 = std::atan2(profile.rimRadiusMm, kLampHeight);
    const double latus = rho0 * (1.0 - std::cos(theta0));  // 2f
    for (double r = 0.0; r < profile.rimRadiusMm; r += 5.0) {
      CAPTURE(r);
      // z = lamp height + f − r² / 4f
      const double expected = kLampHeight + 0.5 * latus - r * r / (2.0 * latus);
      CHECK(std::abs(heightAt(profile, r) - expected) < 0.05 + 0.012 * expected);
    }
    CHECK(profile.radiusMm.front() == 0.0);
    CHECK(std::abs(profile.heightMm.back()) < 1e-9);
  }
}

TEST_CASE("the mapped profile sends each ring of the lamp's flux where the target wants it") {
  // Reflected intensity 400 cos(3γ) cd out to 30°: the profile's own reflection (each
  // meridional ray off the polyline's segment) lands the flux in the target's rows.
  const LampSampler lamp(isotropicLamp());
  auto wanted = [](double gamma) { return 400.0 * std::cos(radians(3.0 * gamma)); };
  const CGammaMatrix wantedTarget = target(30.0, wanted);
  MappedStartOptions options{kBorder};
  const std::vector<MappedProfile> profiles = mappedProfiles(wantedTarget, lamp, options);
  // The target's reflected flux per row, normalized (rows reach halfway to their neighbours).
  std::vector<double> expected(361, 0.0);
  double total = 0.0;
  for (std::size_t j = 0; j < 361; ++j) {
    const double gamma = 0.5 * static_cast<double>(j);
    if (gamma > 30.0) continue;
    const double lo = radians(std::max(0.0, gamma - 0.25)), hi = radians(gamma + 0.25);
    expected[j] = wanted(gamma) * (std::cos(lo) - std::cos(hi));
    total += expected[j];
  }
  for (double& value : expected) value /= total;
  int checked = 0;
  for (bool acrossAxis : {false, true}) {
    for (bool reversed : {false, true}) {
      const MappedProfile* profile = find(profiles, 1.0, acrossAxis, reversed);
      if (!profile) continue;
      ++checked;
      CAPTURE(acrossAxis);
      CAPTURE(reversed);
      double across = 0.0;
      const std::vector<double> shares = reflectedShares(*profile, across);
      // In 5° bins (the polyline's facets scatter a ray by a fraction of a row).
      for (std::size_t bin = 0; bin < 7; ++bin) {
        double got = 0.0, want = 0.0;
        for (std::size_t j = bin * 10; j < std::min<std::size_t>(361, bin * 10 + 10); ++j) {
          got += shares[j];
          want += expected[j];
        }
        CAPTURE(bin);
        CHECK(std::abs(got - want) < 0.005);  // of the reflected flux
      }
      CHECK(std::abs(across - (acrossAxis ? 1.0 : 0.0)) < 0.01);
    }
  }
  CHECK(checked >= 2);  // the mappings that fold over (a ray crossing the profile) are dropped
}

TEST_CASE("mapped heights follow the profile on the lattice, flat beyond the rim, inside the case") {
  MappedProfile profile;
  profile.rimRadiusMm = 40.0;
  profile.radiusMm = {0.0, 20.0, 40.0};
  profile.heightMm = {90.0, 30.0, 0.0};                        // above a 50 mm case at the axis
  const Lattice lattice(Border::circle(kBorder, 96), 64, 64);  // knots 2.5 mm apart
  const ParameterMap map(lattice, SymmetryKind::Rotational);
  const std::vector<double> heights = mappedHeights(lattice, map, profile, 50.0);
  REQUIRE(heights.size() == lattice.pointCount());
  for (std::size_t index : lattice.freeIndices()) {
    const Vec2 p = lattice.point(index);
    const double r = std::hypot(p.x, p.y);
    CAPTURE(r);
    CHECK(heights[index] >= 0.0);
    CHECK(heights[index] <= 50.0);
    if (r > 50.0) CHECK(heights[index] < 0.01);  // the knots' fit rings a little past the rim
  }
  // The knots' least-squares profile follows the clamped one (it rounds the kinks at 20 and
  // 40 mm and where the case cuts it, at 6.7 mm).
  double worst = 0.0, sum = 0.0;
  std::size_t count = 0;
  for (std::size_t index : lattice.freeIndices()) {
    const Vec2 p = lattice.point(index);
    const double r = std::hypot(p.x, p.y);
    const double wanted = std::clamp(r < 20.0   ? 90.0 - 3.0 * r
                                     : r < 40.0 ? 30.0 - 1.5 * (r - 20.0)
                                                : 0.0,
                                     0.0, 50.0);
    worst = std::max(worst, std::abs(heights[index] - wanted));
    sum += std::abs(heights[index] - wanted);
    ++count;
  }
  MESSAGE("worst ", worst, " mean ", sum / static_cast<double>(count));
  CHECK(worst < 1.0);
  CHECK(sum / static_cast<double>(count) < 0.2);
  const std::vector<double>& knots = map.knotRadii();
  CHECK(knots.size() > 2);
}

TEST_CASE("no profile for a lamp at or below the rim's plane, or a target with nothing to reflect") {
  Lamp low = isotropicLamp();
  low.positionMm.z = 0.0;
  CHECK(mappedProfiles(target(30.0, [](double) { return 100.0; }), LampSampler(low), {kBorder}).empty());
  // A dark target: nothing for the reflector to send anywhere.
  CHECK(mappedProfiles(makeGridMatrix(1, 361, 0.0, 180.0), LampSampler(isotropicLamp()), {kBorder}).empty());
}
