#pragma once

// Reproducible per-pixel random numbers for the renderers. Counter-based: the value for (seed,
// stream, index) does not depend on the order pixels are visited, and the same seed gives the same
// image with any standard library (std::normal_distribution is implementation-defined, so it is
// not used).

#include <array>
#include <cstdint>

namespace apo::sensor_sim::detail {

// SplitMix64's finalizer: a bijective 64-bit mix with full avalanche.
inline std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// A key for one image (or one frame): every pixel's numbers derive from it.
inline std::uint64_t stream_key(std::uint64_t seed, std::uint64_t stream) {
  return mix64(mix64(seed) ^ (stream * 0xD1B54A32D192ED03ULL));
}

// 64 random bits for pixel `index` of the image keyed `key`.
inline std::uint64_t pixel_bits(std::uint64_t key, std::uint64_t index) {
  return mix64(key ^ (index * 0x9E3779B97F4A7C15ULL));
}

// 2^16 standard normal quantiles, table[i] = Phi^-1((i + 0.5) / 2^16); any 16 random bits index
// a N(0, 1) sample (tails truncated at about 4.3 sigma).
const std::array<float, 65536>& normal_table();

inline float normal16(std::uint64_t bits, int slot) {
  return normal_table()[(bits >> (16 * slot)) & 0xFFFFU];
}

// A uniform number in [0, 1) from 16 bits of `bits`.
inline double uniform16(std::uint64_t bits, int slot) {
  return static_cast<double>((bits >> (16 * slot)) & 0xFFFFU) * (1.0 / 65536.0);
}

}  // namespace apo::sensor_sim::detail
