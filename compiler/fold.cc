#include "compiler/fold.h"

#include <cmath>
#include <limits>

#include "runtime/scalar_ops.h"

namespace rewardc::compiler {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Python's float floor division and modulo (numpy gives the same for floats).
double PyMod(double a, double b) {
  if (b == 0) return kNan;
  double m = std::fmod(a, b);
  if (m != 0 && ((m < 0) != (b < 0))) m += b;
  return m;
}
double PyFloorDiv(double a, double b) {
  if (b == 0)
    return a == 0 || std::isnan(a) ? kNan : std::copysign(kInf, a) * std::copysign(1.0, b);
  const double m = std::fmod(a, b);
  double div = (a - m) / b;
  if (m != 0 && ((b < 0) != (m < 0))) div -= 1;
  if (div == 0) return std::copysign(0.0, a / b);
  const double floored = std::floor(div);
  return (div - floored > 0.5) ? floored + 1 : floored;
}
// numpy's round: half to even
double RoundHalfEven(double x) { return std::nearbyint(x); }

}  // namespace

double FoldBinary(Op op, double a, double b) {
  switch (op) {
    case Op::kAdd: return a + b;
    case Op::kSub: return a - b;
    case Op::kMul: return a * b;
    case Op::kDiv:
      return b == 0
                 ? (a == 0 || std::isnan(a) ? kNan : std::copysign(kInf, a) * std::copysign(1.0, b))
                 : a / b;
    case Op::kFloorDiv: return PyFloorDiv(a, b);
    case Op::kMod: return PyMod(a, b);
    case Op::kPow: return runtime::ops::Pow(a, b);
    default: return kNan;
  }
}

double FoldUnary(BuiltinOp op, double x) {
  switch (op) {
    case BuiltinOp::kAbs: return std::fabs(x);
    case BuiltinOp::kExp: return std::exp(x);
    case BuiltinOp::kLog: return std::log(x);
    case BuiltinOp::kLog2: return std::log2(x);
    case BuiltinOp::kLog10: return std::log10(x);
    case BuiltinOp::kLog1p: return std::log1p(x);
    case BuiltinOp::kExpm1: return std::expm1(x);
    case BuiltinOp::kSqrt: return std::sqrt(x);
    case BuiltinOp::kSquare: return x * x;
    case BuiltinOp::kTanh: return runtime::ops::Tanh(x);
    case BuiltinOp::kSinh: return std::sinh(x);
    case BuiltinOp::kCosh: return std::cosh(x);
    case BuiltinOp::kSin: return std::sin(x);
    case BuiltinOp::kCos: return std::cos(x);
    case BuiltinOp::kTan: return std::tan(x);
    case BuiltinOp::kArcsin: return std::asin(x);
    case BuiltinOp::kArccos: return std::acos(x);
    case BuiltinOp::kArctan: return std::atan(x);
    case BuiltinOp::kSign: return std::isnan(x) ? kNan : (x > 0) - (x < 0);
    case BuiltinOp::kFloor: return std::floor(x);
    case BuiltinOp::kCeil: return std::ceil(x);
    case BuiltinOp::kRound: return RoundHalfEven(x);
    case BuiltinOp::kSigmoid: return 1 / (1 + std::exp(-x));
    case BuiltinOp::kRelu: return x > 0 ? x : 0;
    case BuiltinOp::kNegative: return -x;
    case BuiltinOp::kReciprocal: return 1 / x;
    case BuiltinOp::kDeg2Rad: return x * (M_PI / 180);
    case BuiltinOp::kRad2Deg: return x * (180 / M_PI);
    case BuiltinOp::kIsNan: return std::isnan(x);
    case BuiltinOp::kIsInf: return std::isinf(x);
    case BuiltinOp::kIsFinite: return std::isfinite(x);
    case BuiltinOp::kLogicalNot: return x == 0;
    case BuiltinOp::kFloat: return x;
    case BuiltinOp::kBool: return x != 0;
    default: return kNan;
  }
}

double FoldBinaryBuiltin(BuiltinOp op, double a, double b) {
  switch (op) {
    case BuiltinOp::kArctan2: return std::atan2(a, b);
    case BuiltinOp::kMinimum: return std::isnan(a) || std::isnan(b) ? kNan : std::fmin(a, b);
    case BuiltinOp::kMaximum: return std::isnan(a) || std::isnan(b) ? kNan : std::fmax(a, b);
    case BuiltinOp::kPow: return runtime::ops::Pow(a, b);
    case BuiltinOp::kHypot: return std::hypot(a, b);
    case BuiltinOp::kLogicalAnd: return (a != 0) && (b != 0);
    case BuiltinOp::kLogicalOr: return (a != 0) || (b != 0);
    case BuiltinOp::kLogicalXor: return (a != 0) != (b != 0);
    case BuiltinOp::kCopysign: return std::copysign(a, b);
    case BuiltinOp::kFmod: return std::fmod(a, b);
    case BuiltinOp::kFullLike: return b;
    default: return kNan;
  }
}

double ConstantValue(BuiltinOp op) {
  switch (op) {
    case BuiltinOp::kPi: return M_PI;
    case BuiltinOp::kE: return M_E;
    case BuiltinOp::kInf: return kInf;
    default: return kNan;
  }
}

}  // namespace rewardc::compiler
