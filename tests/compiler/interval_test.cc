// Tests for compiler/interval.h: every operation's result holds the results
// of the operation on every value of its inputs (checked on samples), and
// the edge cases the checker's warnings rely on.
#include "compiler/interval.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace rewardc::compiler::interval {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool Holds(Range r, double x) { return std::isnan(x) || r.Contains(x); }

// Random intervals, some of them points, some unbounded on one side.
Range RandomRange(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-5, 5);
  double a = u(rng), b = u(rng);
  if (a > b) std::swap(a, b);
  switch (rng() % 6) {
    case 0: return Range{a, a};
    case 1: return Range{-kInf, b};
    case 2: return Range{a, kInf};
    default: return Range{a, b};
  }
}

double Sample(std::mt19937& rng, Range r) {
  const double lo = std::isinf(r.lo) ? r.hi - 1e6 : r.lo;
  const double hi = std::isinf(r.hi) ? lo + 2e6 : r.hi;
  switch (rng() % 4) {
    case 0: return lo;
    case 1: return hi;
    default: return std::uniform_real_distribution<double>(lo, hi)(rng);
  }
}

TEST(Interval, ResultsHoldEverySampledResult) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 2000; ++trial) {
    const Range a = RandomRange(rng), b = RandomRange(rng);
    const Range sum = Add(a, b), prod = Mul(a, b), quot = Div(a, b), un = Union(a, b);
    const Range neg = Neg(a), abs = Abs(a), ex = Monotone(a, [](double x) { return std::exp(x); });
    for (int k = 0; k < 20; ++k) {
      const double x = Sample(rng, a), y = Sample(rng, b);
      EXPECT_TRUE(Holds(sum, x + y));
      EXPECT_TRUE(Holds(prod, x * y)) << a.lo << " " << a.hi << " * " << b.lo << " " << b.hi;
      if (y != 0) {
        EXPECT_TRUE(Holds(quot, x / y))
            << a.lo << " " << a.hi << " / " << b.lo << " " << b.hi << ": " << x << " / " << y
            << " = " << x / y << " not in " << quot.lo << " " << quot.hi;
      }
      EXPECT_TRUE(Holds(un, x));
      EXPECT_TRUE(Holds(un, y));
      EXPECT_TRUE(Holds(neg, -x));
      EXPECT_TRUE(Holds(abs, std::fabs(x)));
      EXPECT_TRUE(Holds(ex, std::exp(x)));
    }
  }
}

TEST(Interval, EdgeCasesTheWarningsUse) {
  // a divisor that may be zero: nothing is known of the quotient
  const Range q = Div(Range{1, 2}, Range{0, 3});
  EXPECT_TRUE(std::isinf(q.lo) && std::isinf(q.hi));
  // 0 * inf is NaN: the product is unknown, not [0, 0]
  const Range p = Mul(Range{0, 0}, Range{1, kInf});
  EXPECT_TRUE(std::isinf(p.lo) && std::isinf(p.hi));
  EXPECT_EQ(Mul(Range{0, 0}, Range{-3, 4}).lo, 0);
  EXPECT_EQ(Mul(Range{0, 0}, Range{-3, 4}).hi, 0);
  // |[-3, 2]| = [0, 3]
  EXPECT_EQ(Abs(Range{-3, 2}).lo, 0);
  EXPECT_EQ(Abs(Range{-3, 2}).hi, 3);
  EXPECT_EQ(Abs(Range{-3, -1}).lo, 1);
  // NaN bounds and empty intervals widen to the whole line
  const Range s = Sanitize(Range{std::nan(""), 1});
  EXPECT_TRUE(std::isinf(s.lo) && std::isinf(s.hi));
  const Range e = Sanitize(Range{2, 1});
  EXPECT_TRUE(std::isinf(e.lo) && std::isinf(e.hi));
  EXPECT_TRUE(Full().Contains(-1e300) && Full().Contains(1e300));
  // inf + -inf is NaN: the sum is unknown
  const Range u = Add(Range{-kInf, 0}, Range{0, kInf});
  EXPECT_TRUE(std::isinf(u.lo) && u.lo < 0 && std::isinf(u.hi));
}

}  // namespace
}  // namespace rewardc::compiler::interval
