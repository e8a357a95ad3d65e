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
