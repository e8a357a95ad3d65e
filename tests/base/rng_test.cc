#include "base/rng.h"

#include <cmath>
#include <cstdint>
#include <set>

#include <gtest/gtest.h>

namespace rewardc::base {
namespace {

TEST(Rng, SameSeedSameStream) {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const uint64_t x = a.NextU64();
    EXPECT_EQ(x, b.NextU64());
    differs |= x != c.NextU64();
  }
  EXPECT_TRUE(differs);
}

// The first outputs of xoshiro256** seeded by splitmix64 from 0: fixed
// numbers, so that a change of the algorithm (and with it of every seeded
// result in rewardc) cannot pass unnoticed.
TEST(Rng, KnownFirstOutputs) {
  Rng rng(0);
  const uint64_t first = rng.NextU64();
  const uint64_t second = rng.NextU64();
  EXPECT_EQ(first, 0x99ec5f36cb75f2b4ULL);
  EXPECT_EQ(second, 0xbf6e1f784956452aULL);
}

TEST(Rng, StreamsOfOneSeedDiffer) {
  std::set<uint64_t> firsts;
  for (uint64_t stream = 0; stream < 64; ++stream) {
    firsts.insert(Rng::ForStream(7, stream).NextU64());
  }
  EXPECT_EQ(firsts.size(), 64u);
  EXPECT_EQ(Rng::ForStream(7, 3).NextU64(), Rng::ForStream(7, 3).NextU64());
}

TEST(Rng, UniformBelowAndNormalStayInRange) {
  Rng rng(5);
  double sum = 0.0, sum_sq = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double u = rng.Uniform();
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
    const double v = rng.Uniform(-2.0, 3.0);
    EXPECT_GE(v, -2.0);
    EXPECT_LT(v, 3.0);
    EXPECT_LT(rng.Below(7), 7u);
    const double z = rng.Normal();
    EXPECT_TRUE(std::isfinite(z));
    sum += z;
    sum_sq += z * z;
  }
  // mean 0 and variance 1 within a few standard errors
  EXPECT_NEAR(sum / n, 0.0, 0.05);
  EXPECT_NEAR(sum_sq / n, 1.0, 0.05);
  EXPECT_EQ(Rng(9).Uniform(4.0, 4.0), 4.0);
}

}  // namespace
}  // namespace rewardc::base
