// ops::Tanh, the tanh every tier computes (interpreter, native kernels,
// constant folding): within 2 ulp of the exact value everywhere, with the
// special values right. The exact value is libm's long double tanhl (64
// mantissa bits, so its own error is far below a double's ulp).
#include "runtime/scalar_ops.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "base/rng.h"

namespace rewardc::runtime {
namespace {

double FromBits(uint64_t bits) {
  double x;
  std::memcpy(&x, &bits, sizeof x);
  return x;
}

uint64_t Bits(double x) {
  uint64_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  return bits;
}

// |got - exact| in units of the spacing of doubles at the exact value
// (the spacing below it when it is a power of two, the finer one).
double UlpError(double got, long double exact) {
  const long double magnitude = std::fabs(exact);
  if (magnitude == 0) return got == 0 ? 0 : std::numeric_limits<double>::infinity();
  int exponent = 0;
  std::frexp(static_cast<double>(magnitude), &exponent);  // magnitude in [2^(e-1), 2^e)
  if (std::ldexp(1.0L, exponent - 1) == magnitude) --exponent;
  const long double ulp = std::ldexp(1.0L, std::max(exponent - 53, -1074));
  return static_cast<double>(std::fabs(static_cast<long double>(got) - exact) / ulp);
}

// Every input the test tries: the neighbourhoods of the branch points, values
// near 0 down to the subnormals, a wide uniform range, and random bit patterns
// (which cover every exponent).
std::vector<double> Inputs() {
  std::vector<double> xs;
  base::Rng rng(21);
  for (int i = 0; i < 400000; ++i) xs.push_back(rng.Uniform(-25.0, 25.0));
  for (int i = 0; i < 200000; ++i) xs.push_back(rng.Uniform(0.5, 0.6));    // the 0.55 switch
  for (int i = 0; i < 100000; ++i) xs.push_back(rng.Uniform(18.0, 22.0));  // where tanh -> 1
  for (int i = 0; i < 400000; ++i) {
    const double x = FromBits(rng.NextU64());
    if (!std::isnan(x)) xs.push_back(x);
  }
  for (int e = -1074; e <= 1023; ++e) {
    for (int j = 0; j < 64; ++j) xs.push_back(std::ldexp(1.0 + j / 64.0, e));
  }
  for (const double edge : {0.55, 20.0, 1.0, 0.25}) {
    double x = edge;
    for (int j = 0; j < 100; ++j) x = std::nextafter(x, 0.0);
    for (int j = 0; j < 200; ++j, x = std::nextafter(x, 100.0)) xs.push_back(x);
  }
  const size_t positive = xs.size();
  for (size_t i = 0; i < positive; ++i) xs.push_back(-xs[i]);
  return xs;
}

TEST(TanhTest, WithinTwoUlpOfTheExactValueEverywhere) {
  double worst = 0, worst_at = 0;
  for (const double x : Inputs()) {
    const double error = UlpError(ops::Tanh(x), tanhl(static_cast<long double>(x)));
    if (error > worst) {
      worst = error;
      worst_at = x;
    }
  }
  EXPECT_LE(worst, 2.0) << "at x = " << worst_at;
}

TEST(TanhTest, IsOddBitForBit) {
  for (const double x : Inputs()) ASSERT_EQ(Bits(ops::Tanh(-x)), Bits(-ops::Tanh(x))) << x;
}

TEST(TanhTest, SpecialValuesAreLibmsBitForBit) {
  const double kInf = std::numeric_limits<double>::infinity();
  const double kMin = std::numeric_limits<double>::denorm_min();
  for (const double x : {0.0, -0.0, kInf, -kInf, kMin, -kMin, 1e-300, -1e-300, 1e-8, 25.0, -25.0,
                         1e308, -1e308, std::numeric_limits<double>::max()}) {
    EXPECT_EQ(Bits(ops::Tanh(x)), Bits(std::tanh(x))) << x;
  }
  EXPECT_TRUE(std::isnan(ops::Tanh(std::numeric_limits<double>::quiet_NaN())));
  EXPECT_TRUE(std::isnan(ops::Tanh(-std::numeric_limits<double>::quiet_NaN())));
  EXPECT_TRUE(std::signbit(ops::Tanh(-0.0)));
}

// Tiny arguments (below 2^-27, where x^3 / 3 is under half an ulp of x)
// come back unchanged, as the exact value rounds to them.
TEST(TanhTest, TinyValuesAreThemselves) {
  for (double x = 0x1p-28; x > 0; x /= 3) ASSERT_EQ(ops::Tanh(x), x) << x;
}

}  // namespace
}  // namespace rewardc::runtime
