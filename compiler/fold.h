// Constant folding of the language's scalar operations, with Python and
// numpy float64 semantics. Shared by the checker (compile-time constants) and
// the lowering's reference semantics.
#pragma once

#include "compiler/ast.h"
#include "compiler/builtins.h"

namespace rewardc::compiler {

// a op b for arithmetic operators (floor division and modulo as in Python).
double FoldBinary(Op op, double a, double b);
// A one-argument builtin applied to a scalar.
double FoldUnary(BuiltinOp op, double x);
// A two-argument elementwise builtin applied to scalars.
double FoldBinaryBuiltin(BuiltinOp op, double a, double b);
// The value of a constant builtin (pi, e, inf, nan).
double ConstantValue(BuiltinOp op);

}  // namespace rewardc::compiler
