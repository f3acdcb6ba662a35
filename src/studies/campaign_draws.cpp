// The campaign generator of MODEL.md section 8. This file is compiled with -ffp-contract=off
// (CMakeLists.txt): lo + (hi - lo) * U must be two separately rounded operations on every
// machine, or a shard drawn on another compiler would differ in the last bit.
#include <cstdint>

#include "helisynth/campaign.hpp"

namespace helisynth {

std::uint64_t campaign_bits(std::uint64_t seed, std::uint64_t sample, std::uint64_t k) {
  // The c-th output of SplitMix64 (Steele, Lea, Flood 2014) seeded with `seed`; all
  // arithmetic is mod 2^64 (unsigned overflow is defined).
  const std::uint64_t c = sample * std::uint64_t{65536} + k + 1;
  std::uint64_t z = seed + c * std::uint64_t{0x9E3779B97F4A7C15};
  z = (z ^ (z >> 30)) * std::uint64_t{0xBF58476D1CE4E5B9};
  z = (z ^ (z >> 27)) * std::uint64_t{0x94D049BB133111EB};
  return z ^ (z >> 31);
}

double campaign_uniform(std::uint64_t seed, std::uint64_t sample, std::uint64_t k) {
  // 53 bits: exact in a double, so U * 2^53 is an integer in [0, 2^53).
  return static_cast<double>(campaign_bits(seed, sample, k) >> 11) * 0x1.0p-53;
}

double campaign_value(double lo, double hi, double U) {
  const double w = (hi - lo) * U;
  return lo + w;
}

}  // namespace helisynth
