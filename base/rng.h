// The one random generator of rewardc: small and explicit, passed by
// reference wherever randomness is needed, so a run is a pure function of its
// seeds (never a global).
//
// Consumes: a 64-bit seed (and a stream index). Produces: 64-bit words,
// uniform, integer and normal variates. Every simulated env owns one Rng
// seeded from (seed, env index), so the numbers an env sees never depend on
// how the batch is split over threads; training owns one seeded from its seed.
// The algorithms are written out here (xoshiro256** with splitmix64 seeding,
// Box-Muller normals) rather than taken from <random>, whose distributions
// may differ between standard libraries.
#pragma once

#include <cmath>
#include <cstdint>

namespace rewardc::base {

class Rng {
 public:
  Rng() : Rng(0) {}
  explicit Rng(uint64_t seed) {
    // splitmix64 spreads a (possibly small) seed over the 256-bit state.
    uint64_t x = seed;
    for (uint64_t& word : s_) word = SplitMix64(x);
  }

  // A generator for stream `stream` of `seed`: streams of one seed are
  // decorrelated by hashing the pair before seeding.
  static Rng ForStream(uint64_t seed, uint64_t stream) {
    uint64_t x = seed ^ 0x6a09e667f3bcc909ULL;
    const uint64_t a = SplitMix64(x);
    uint64_t y = stream + 0xbb67ae8584caa73bULL;
    const uint64_t b = SplitMix64(y);
    return Rng(a ^ (b * 0x9e3779b97f4a7c15ULL) ^ (b >> 29));
  }

  // xoshiro256**: 64 uniformly distributed bits.
  uint64_t NextU64() {
    const uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0, 1), 53 bits of resolution.
  double Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }
  // Uniform in [lo, hi); returns lo when the interval is empty.
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n) (n > 0); the modulo bias (below 2^-40 for the
  // sizes used here) does not matter.
  uint64_t Below(uint64_t n) { return NextU64() % n; }

  // Standard normal (Box-Muller; the second value of each pair is kept).
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    // 1 - Uniform() lies in (0, 1], so the logarithm is finite.
    const double r = std::sqrt(-2.0 * std::log(1.0 - Uniform()));
    const double theta = 2.0 * M_PI * Uniform();
    spare_ = r * std::sin(theta);
    has_spare_ = true;
    return r * std::cos(theta);
  }

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static uint64_t SplitMix64(uint64_t& x) {
    uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

  uint64_t s_[4];  // (4) generator state
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace rewardc::base
