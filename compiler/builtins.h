// The builtin table: the single source of truth for every function and
// constant a reward may use.
//
// The checker reads it to type calls, the CLI prints it (`rewardc builtins`),
// the LLM prompt lists it, and lowering maps each entry's op to a kernel.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace rewardc::compiler {

// What a builtin computes (one kernel each in lowering).
enum class BuiltinOp {
  // elementwise, one argument
  kAbs, kExp, kLog, kLog2, kLog10, kLog1p, kExpm1, kSqrt, kSquare, kTanh, kSinh, kCosh,
  kSin, kCos, kTan, kArcsin, kArccos, kArctan, kSign, kFloor, kCeil, kRound, kSigmoid,
  kRelu, kNegative, kReciprocal, kDeg2Rad, kRad2Deg, kIsNan, kIsInf, kIsFinite, kLogicalNot,
  kFloat, kBool,
  // elementwise, two arguments
  kArctan2, kMinimum, kMaximum, kPow, kHypot, kLogicalAnd, kLogicalOr, kLogicalXor, kCopysign,
  kFmod,
  // three arguments
  kClip, kWhere,
  // reductions over the components of a vector
  kSum, kMean, kProd, kMin, kMax, kNorm, kAll, kAny,
  // vector algebra
  kDot, kCross,
  // constructors
  kArray, kZeros, kOnes, kZerosLike, kOnesLike, kFullLike,
  // joining values: stack along a new axis, concatenate along an existing one
  kStack, kCat,
  // Python builtins with their own rules
  kPyMin, kPyMax, kPySum, kLen,
  // Isaac Gym's quaternion and vector helpers (torch_utils / torch_jit_utils), per env
  kQuatMul, kQuatConjugate, kQuatApply, kQuatRotate, kQuatRotateInverse, kQuatAxis,
  kNormalize, kQuatUnit, kTfApply, kTensorClamp, kScale, kUnscale, kNormalizeAngle,
  kQuatDiffRad, kGetEulerXyz, kQuatFromEulerXyz, kQuatFromAngleAxis,
  // torch's axis insertion and removal, as it acts on one env's value
  kUnsqueeze, kSqueeze,
  // constants
  kPi, kE, kInf, kNan,
};

// How the checker types a call.
enum class ShapeRule {
  kElementwise1,   // f(x) -> shape of x
  kElementwise2,   // f(x, y) -> broadcast shape
  kElementwise3,   // f(x, lo, hi) / where(c, a, b) -> broadcast shape
  kReduce,         // f(x, axis=-1) -> scalar
  kDot,            // f(vec<n>, vec<n>) -> scalar
  kCross,          // f(vec3, vec3) -> vec3
  kArray,          // f([scalars]) -> vec<n>
  kFill,           // f(n) with constant n -> vec<n>
  kLike,           // f(x) -> shape of x
  kVariadicMinMax, // min(a, b, ...) -> broadcast; min(vec) -> scalar
  kPySum,          // sum(vec) -> scalar
  kLen,            // len(vec) -> int constant
  kIsaacGym,       // the Isaac Gym helpers: each its own signature (quat, vec3, ...)
  kAxis,           // unsqueeze(x, dim) / squeeze(x, dim): scalar <-> vec1, or no change
  kStack,          // stack([a, b], dim) / cat([u, v], dim): scalars -> vec, vectors -> mat or vec
  kConstant,       // not called: a value
};

// Libraries a reward may use.
enum class Library {
  kBuiltins,  // Python's own: abs, min, max, ...
  kNumpy,
  kTorch,
  kMath,
  kMethod,    // methods on values: x.sum(-1), x.abs(), ...
  kIsaacGym,  // Isaac Gym's torch_utils helpers, called by bare name: quat_mul(a, b), ...
};

struct Builtin {
  Library library;
  const char* name;        // within the module: "linalg.norm", "clamp", "sum"
  BuiltinOp op;
  ShapeRule rule;
  int min_args;            // positional arguments (for methods: besides the receiver)
  int max_args;
  std::vector<std::string> keywords;  // accepted keyword arguments
  const char* signature;   // as a user would write it
  const char* doc;         // one line
};

const std::vector<Builtin>& AllBuiltins();
// Looks up `name` in a module ("linalg.norm" in kNumpy); nullptr if absent.
const Builtin* FindBuiltin(Library module, std::string_view name);
// Names defined in a module, for "did you mean" suggestions.
std::vector<std::string> BuiltinNames(Library module);
// "numpy" / "torch" / "math" -> Module; false for anything else.
bool ModuleFromName(std::string_view name, Library* out);
// "numpy", "torch", "math", "builtins", "method", "isaacgym.torch_utils"
const char* ModuleName(Library module);
// How a library's functions are written in a reward: "np.", "torch.", "math.", "x." (methods), "".
const char* LibraryPrefix(Library library);
// Whether `prefix` names a submodule ("linalg" in numpy).
bool IsSubmodule(Library module, std::string_view prefix);

}  // namespace rewardc::compiler
