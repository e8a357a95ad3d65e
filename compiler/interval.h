// Interval arithmetic on value ranges: what the checker knows of the values
// an expression can take (a closed interval, possibly unbounded), which its
// warnings use (a divisor that may be zero, a term that is always zero, a
// comparison that is always true). Never used for code generation.
//
// Every operation returns an interval that contains every result of the
// operation on values of its inputs, as computed in doubles (its bounds are
// the operation on the inputs' bounds, and round-to-nearest is monotone); a
// NaN bound or an empty result widens to the whole line.
#pragma once

#include "compiler/types.h"

namespace rewardc::compiler::interval {

// (-inf, inf)
Range Full();
// r, or Full() when a bound is NaN or lo > hi.
Range Sanitize(Range r);
Range Add(Range a, Range b);
Range Neg(Range a);
Range Mul(Range a, Range b);
// Full() when b contains 0.
Range Div(Range a, Range b);
// The smallest interval holding both.
Range Union(Range a, Range b);
Range Abs(Range a);
// f applied to the bounds, for a non-decreasing f.
Range Monotone(Range a, double (*f)(double));

}  // namespace rewardc::compiler::interval
