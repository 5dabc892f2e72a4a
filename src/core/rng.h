#pragma once
// Counter-based random streams: one independent PCG32 generator per (seed, stream index).
//
// The light tracer gives every ray index its own stream, so a ray's random numbers depend
// only on (seed, ray index) and never on which thread traces it or in which order. Seeds
// are scrambled with SplitMix64; the stream index picks both the PCG32 increment (which
// selects one of 2^63 distinct sequences) and the starting state.

#include <cmath>
#include <cstdint>
#include <numbers>

namespace reflector {

// SplitMix64 finalizer (Steele, Lea, Flood 2014): a bijective 64-bit mix.
inline constexpr std::uint64_t splitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// PCG32 (O'Neill 2014, XSH-RR output on a 64-bit LCG).
class Rng {
 public:
  Rng(std::uint64_t seed, std::uint64_t streamIndex) {
    const std::uint64_t mixedSeed = splitMix64(seed);
    increment_ = (splitMix64(streamIndex ^ mixedSeed) << 1u) | 1u;
    state_ = 0;
    nextUint32();
    state_ += splitMix64(mixedSeed + streamIndex);
    nextUint32();
  }

  std::uint32_t nextUint32() {
    const std::uint64_t old = state_;
    state_ = old * 6364136223846793005ull + increment_;
    const auto xorShifted = static_cast<std::uint32_t>(((old >> 18u) ^ old) >> 27u);
    const auto rotation = static_cast<std::uint32_t>(old >> 59u);
    return (xorShifted >> rotation) | (xorShifted << ((32u - rotation) & 31u));
  }

  // Uniform in [0, 1), 32 bits of resolution; never returns 1.
  double uniform() { return static_cast<double>(nextUint32()) * 0x1p-32; }

  // Standard normal deviate (Box–Muller, the cosine branch): consumes exactly two uniforms, the
  // radius's first, so a caller that draws one per item keeps its stream independent of which
  // items use theirs. 1 − u keeps the logarithm finite.
  double normal() {
    const double u = uniform();
    const double angle = 2.0 * std::numbers::pi * uniform();
    return std::sqrt(-2.0 * std::log(1.0 - u)) * std::cos(angle);
  }

  // Uniform integer in [0, bound), bound > 0 (Lemire's multiply-shift, bias < bound / 2^32).
  std::uint32_t uniformBelow(std::uint32_t bound) {
    return static_cast<std::uint32_t>((static_cast<std::uint64_t>(nextUint32()) * bound) >> 32u);
  }

 private:
  std::uint64_t state_ = 0;
  std::uint64_t increment_ = 1;
};

}  // namespace reflector
