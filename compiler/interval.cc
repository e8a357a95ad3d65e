#include "compiler/interval.h"

#include <algorithm>
#include <cmath>

namespace rewardc::compiler::interval {

Range Full() { return Range{}; }
Range Sanitize(Range r) {
  if (std::isnan(r.lo) || std::isnan(r.hi) || r.lo > r.hi) return Full();
  return r;
}
Range Add(Range a, Range b) { return Sanitize({a.lo + b.lo, a.hi + b.hi}); }
Range Neg(Range a) { return Range{-a.hi, -a.lo}; }
Range Mul(Range a, Range b) {
  const double c[] = {a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi};
  for (double x : c) {
    if (std::isnan(x)) return Full();
  }
  return Range{*std::min_element(c, c + 4), *std::max_element(c, c + 4)};
}
// Away from 0, x / y is monotone in x and in y, so the extremes lie at the
// corners; each corner is divided directly (not multiplied by a reciprocal,
// which rounds twice), so that rounding, being monotone, keeps every
// quotient of inner values between them.
Range Div(Range a, Range b) {
  if (b.lo <= 0 && b.hi >= 0) return Full();
  const double c[] = {a.lo / b.lo, a.lo / b.hi, a.hi / b.lo, a.hi / b.hi};
  for (double x : c) {
    if (std::isnan(x)) return Full();
  }
  return Range{*std::min_element(c, c + 4), *std::max_element(c, c + 4)};
}
Range Union(Range a, Range b) { return Range{std::min(a.lo, b.lo), std::max(a.hi, b.hi)}; }
Range Abs(Range a) {
  if (a.lo >= 0) return a;
  if (a.hi <= 0) return Neg(a);
  return Range{0, std::max(-a.lo, a.hi)};
}
Range Monotone(Range a, double (*f)(double)) { return Sanitize({f(a.lo), f(a.hi)}); }

}  // namespace rewardc::compiler::interval
