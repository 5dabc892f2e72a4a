#pragma once
// Small math helpers on GLM shared by every module.

#include <cmath>
#include <glm/glm.hpp>
#include <numbers>

namespace reflector {

using Vec2 = glm::dvec2;
using Vec3 = glm::dvec3;

inline constexpr double kPi = std::numbers::pi;

inline constexpr double radians(double degrees) { return degrees * (kPi / 180.0); }
inline constexpr double degrees(double radians) { return radians * (180.0 / kPi); }

// Wraps an angle in degrees into [0, 360).
inline double wrapDegrees360(double degreesValue) {
  double wrapped = std::fmod(degreesValue, 360.0);
  if (wrapped < 0.0) wrapped += 360.0;
  if (wrapped >= 360.0) wrapped = 0.0;  // fmod of -tiny + 360 can round to 360
  return wrapped;
}

// Unit vectors e1, e2 completing the unit vector n to a right-handed orthonormal basis,
// branch-free and continuous except at n.z = 0 (Duff et al., "Building an Orthonormal Basis,
// Revisited", JCGT 2017).
inline void orthonormalBasis(const Vec3& n, Vec3& e1, Vec3& e2) {
  double sign = std::copysign(1.0, n.z);
  double a = -1.0 / (sign + n.z);
  double b = n.x * n.y * a;
  e1 = {1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x};
  e2 = {b, sign + n.y * n.y * a, -n.y};
}

// acos(x) for |x| ≤ 1 without the library call, error below 3e-8 rad (Abramowitz and
// Stegun 4.4.46: √(1 − x) times a degree-7 polynomial on [0, 1], acos(−x) = π − acos(x)).
inline double approximateArccosine(double x) {
  const double a = std::abs(x);
  const double p =
      1.5707963050 +
      a * (-0.2145988016 + a * (0.0889789874 + a * (-0.0501743046 + a * (0.0308918810 + a * (-0.0170881256 + a * (0.0066700901 - a * 0.0012624911))))));
  const double r = std::sqrt(1.0 - a) * p;
  return x >= 0.0 ? r : kPi - r;
}

}  // namespace reflector
