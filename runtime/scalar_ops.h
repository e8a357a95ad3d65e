// The scalar semantics of every reward operation: numpy float64 rules, and
// Python's rules where the language follows Python (min / max of several
// values). One definition, used by the batched kernels, the per-call uniform
// values and the compiler's constant folding.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace rewardc::runtime::ops {

inline constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kInf = std::numeric_limits<double>::infinity();

// numpy true division: IEEE (x / 0 is +-inf, 0 / 0 is NaN)
inline double Div(double a, double b) { return a / b; }

// numpy floor_divide / remainder for floats (the same as Python's // and %,
// except that a zero divisor gives inf / NaN instead of raising)
inline double Mod(double a, double b) {
  if (b == 0 || std::isnan(a) || std::isnan(b) || std::isinf(a)) return kNan;
  double m = std::fmod(a, b);
  if (m != 0) {
    if ((b < 0) != (m < 0)) m += b;
  } else {
    m = std::copysign(0.0, b);
  }
  return m;
}
inline double FloorDiv(double a, double b) {
  if (b == 0) return a == 0 || std::isnan(a) ? kNan : a / b;
  if (std::isnan(a) || std::isnan(b)) return kNan;
  if (std::isinf(a)) return kNan;  // numpy: inf // x is nan
  const double m = std::fmod(a, b);
  double div = (a - m) / b;
  if (m != 0 && ((b < 0) != (m < 0))) div -= 1.0;
  if (div == 0) return std::copysign(0.0, a / b);
  const double floored = std::floor(div);
  return div - floored > 0.5 ? floored + 1.0 : floored;
}

// numpy minimum / maximum: NaN propagates
inline double Minimum(double a, double b) {
  return std::isnan(a) || std::isnan(b) ? kNan : (a < b ? a : b);
}
inline double Maximum(double a, double b) {
  return std::isnan(a) || std::isnan(b) ? kNan : (a > b ? a : b);
}
// Python's min(a, b) / max(a, b): the first argument wins unless the second is
// strictly smaller / larger (so NaN in the second place is ignored)
inline double PyMin(double a, double b) { return b < a ? b : a; }
inline double PyMax(double a, double b) { return b > a ? b : a; }

inline double Sign(double x) {
  return std::isnan(x) ? kNan : static_cast<double>((x > 0) - (x < 0));
}
inline double Round(double x) { return std::nearbyint(x); }  // half to even, as numpy
inline double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

// Branch-free selection for loops that should vectorise: GCC turns a
// conditional expression into a jump that, under the default
// -ftrapping-math, it will not undo (it may not move a floating-point
// compare, which can trap, into straight-line code), and the loop stays
// scalar (the native tier's kernels are built with -fno-trapping-math, but
// the interpreter is not). These use 64-bit integer +, -, shifts and logic
// only, which even SSE2 has (it has no 64-bit compares; a build for the
// x86-64 baseline, with REWARDC_ARCH=none, targets SSE2 in both tiers).
// All ones when x < y, else 0, for x and y below 2^63 (the sign of x - y).
inline uint64_t LessMask(uint64_t x, uint64_t y) { return uint64_t{0} - ((x - y) >> 63); }
// x where mask is set, else y.
inline double Select(uint64_t mask, double x, double y) {
  return __builtin_bit_cast(
      double, (__builtin_bit_cast(uint64_t, x) & mask) | (__builtin_bit_cast(uint64_t, y) & ~mask));
}

// tanh, written out so that a loop of it vectorises (libm's is a call per
// value and was most of a tanh-heavy reward's time) and every tier gets the
// same bits from plain +, -, *, / (no fused multiply-add, no libm): within
// 2 ulp of the exact value over the whole double range (tests/runtime check
// it against libm). Both branches are computed and one kept, so the compiler
// can blend them. For |x| < 0.55: |x| + |x|^3 q(x^2), q the degree-10
// Chebyshev economisation on [0, 0.55^2] of tanh's Taylor series (error
// below 1e-17 of the result). Above: 1 - 2 / (exp(2|x|) + 1), at least 0.5
// there, so the division's rounding costs under 1 ulp of the result; exp by
// 2^k exp(r), |r| <= ln(2) / 2, with exp(r) its Taylor series to r^13 and
// 2^k made from the bits of k (|x| is clamped at 20, where tanh rounds to 1).
// The sign is copied back, so tanh(-0) = -0; NaN takes the first branch
// and stays NaN.
// Tanh's parts, for |x| = a (its bits a_bits): whether the first branch is
// taken (a below 0.55, or NaN), the first branch and the second. Tanh is
// built from these, so a loop that takes one branch for a whole block of
// values gets the same bits.
inline uint64_t TanhSmallMask(uint64_t a_bits) {
  // the bits of a non-negative double are ordered as its values (NaN above inf)
  return LessMask(a_bits, __builtin_bit_cast(uint64_t, 0.55)) |
         LessMask(__builtin_bit_cast(uint64_t, kInf), a_bits);  // NaN
}
inline double TanhSmall(double a) {
  const double s = a * a;
  double q = -0x1.59f2307ec30edp-16;
  q = q * s + 0x1.65198d19dcf37p-14;
  q = q * s + -0x1.ec19962dcef09p-13;
  q = q * s + 0x1.34c676766c3a5p-11;
  q = q * s + -0x1.7d97e5fe1dd21p-10;
  q = q * s + 0x1.d6d33aadf0c94p-9;
  q = q * s + -0x1.226e32f7be214p-7;
  q = q * s + 0x1.664f4877412f3p-6;
  q = q * s + -0x1.ba1ba1b9ff53dp-5;
  q = q * s + 0x1.1111111111037p-3;
  q = q * s + -0x1.5555555555555p-2;
  return a + a * s * q;
}
inline double TanhLarge(double a) {
  const uint64_t a_bits = __builtin_bit_cast(uint64_t, a);
  const double y = 2.0 * Select(LessMask(a_bits, __builtin_bit_cast(uint64_t, 20.0)), a, 20.0);
  // k = round(y / ln 2) in the low bits of kd (0x1.8p52 + k: the addition rounds)
  const double kd = y * 0x1.71547652b82fep0 + 0x1.8p52;
  const double k = kd - 0x1.8p52;
  // r = y - k ln 2 in two steps (ln 2's leading part times k is exact)
  const double r = (y - k * 0x1.62e42fee00000p-1) - k * 0x1.a39ef35793c76p-33;
  double p = 1.0 / 6227020800.0;  // 1/13!
  p = p * r + 1.0 / 479001600.0;
  p = p * r + 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  // the exponent field of 2^k (0 <= k <= 58)
  const double scale = __builtin_bit_cast(double, (__builtin_bit_cast(uint64_t, kd) + 1023) << 52);
  return 1.0 - 2.0 / (p * scale + 1.0);
}
inline double Tanh(double x) {
  const double a = std::fabs(x);
  const uint64_t take_small = TanhSmallMask(__builtin_bit_cast(uint64_t, a));
  return std::copysign(Select(take_small, TanhSmall(a), TanhLarge(a)), x);
}
inline double Relu(double x) { return x > 0 ? x : (std::isnan(x) ? kNan : 0.0); }
inline double Truth(double x) { return x != 0 ? 1.0 : 0.0; }  // NaN is true, as in Python
inline double Clip(double x, double lo, double hi) { return Minimum(Maximum(x, lo), hi); }
// x ** 2 is x * x, the correctly rounded square, as numpy's and torch's `**`
// give for an exponent of 2; pow can round a tie the other way (by one ulp:
// (-99999997.0) ** 2). Every other exponent goes to pow.
inline double Pow(double a, double b) { return b == 2.0 ? a * a : std::pow(a, b); }

// True when x * (1 / b) equals x / b for every x: b is a power of two whose
// reciprocal is a normal number (both sides are then the one rounding of
// the same exact value). Batched kernels divide by such a uniform by
// multiplying. Bits only: zero mantissa, biased exponent in [1, 2045].
inline bool ExactReciprocal(double b) {
  uint64_t bits;
  std::memcpy(&bits, &b, sizeof bits);
  const uint64_t exponent = (bits >> 52) & 0x7ff;
  return (bits & 0x000fffffffffffffull) == 0 && exponent >= 1 && exponent <= 2045;
}

}  // namespace rewardc::runtime::ops
