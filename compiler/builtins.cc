#include "compiler/builtins.h"

#include <array>
#include <deque>
#include <string>
#include <string_view>
#include <unordered_map>

namespace rewardc::compiler {
namespace {

using M = Library;
using O = BuiltinOp;
using R = ShapeRule;

std::vector<Builtin> MakeTable() {
  const std::vector<std::string> none;
  const std::vector<std::string> axis = {"axis", "keepdims", "dtype"};
  const std::vector<std::string> dim = {"dim", "keepdim", "dtype"};
  std::vector<Builtin> t;
  // Elementwise functions exist under the same name in numpy and torch; most in math too.
  struct Unary {
    const char* name;
    O op;
    const char* doc;
    bool in_math;
    bool in_torch;
  };
  const Unary unary[] = {
      {"abs", O::kAbs, "absolute value", false, true},
      {"exp", O::kExp, "e to the power x", true, true},
      {"log", O::kLog, "natural logarithm", true, true},
      {"log2", O::kLog2, "base-2 logarithm", true, true},
      {"log10", O::kLog10, "base-10 logarithm", true, true},
      {"log1p", O::kLog1p, "log(1 + x), accurate near 0", true, true},
      {"expm1", O::kExpm1, "exp(x) - 1, accurate near 0", true, true},
      {"sqrt", O::kSqrt, "square root", true, true},
      {"square", O::kSquare, "x * x", false, true},
      {"tanh", O::kTanh, "hyperbolic tangent", true, true},
      {"sinh", O::kSinh, "hyperbolic sine", true, true},
      {"cosh", O::kCosh, "hyperbolic cosine", true, true},
      {"sin", O::kSin, "sine (radians)", true, true},
      {"cos", O::kCos, "cosine (radians)", true, true},
      {"tan", O::kTan, "tangent (radians)", true, true},
      {"arcsin", O::kArcsin, "inverse sine", false, false},
      {"arccos", O::kArccos, "inverse cosine", false, false},
      {"arctan", O::kArctan, "inverse tangent", false, false},
      {"sign", O::kSign, "-1, 0 or 1 by the sign of x", false, true},
      {"floor", O::kFloor, "round down", true, true},
      {"ceil", O::kCeil, "round up", true, true},
      {"negative", O::kNegative, "-x", false, false},
      {"reciprocal", O::kReciprocal, "1 / x", false, true},
      {"deg2rad", O::kDeg2Rad, "degrees to radians", false, true},
      {"rad2deg", O::kRad2Deg, "radians to degrees", false, true},
      {"isnan", O::kIsNan, "true where x is NaN", true, true},
      {"isinf", O::kIsInf, "true where x is infinite", true, true},
      {"isfinite", O::kIsFinite, "true where x is finite", true, true},
      {"logical_not", O::kLogicalNot, "elementwise not", false, true},
  };
  for (const Unary& u : unary) {
    t.push_back({M::kNumpy, u.name, u.op, R::kElementwise1, 1, 1, none, "", u.doc});
    if (u.in_torch) t.push_back({M::kTorch, u.name, u.op, R::kElementwise1, 1, 1, none, "", u.doc});
    if (u.in_math) t.push_back({M::kMath, u.name, u.op, R::kElementwise1, 1, 1, none, "", u.doc});
  }
  // spellings that differ between the libraries
  t.push_back({M::kNumpy, "absolute", O::kAbs, R::kElementwise1, 1, 1, none, "", "absolute value"});
  t.push_back({M::kNumpy, "round", O::kRound, R::kElementwise1, 1, 1, none, "", "round half to even"});
  t.push_back({M::kTorch, "round", O::kRound, R::kElementwise1, 1, 1, none, "", "round half to even"});
  t.push_back({M::kMath, "fabs", O::kAbs, R::kElementwise1, 1, 1, none, "", "absolute value"});
  t.push_back({M::kMath, "asin", O::kArcsin, R::kElementwise1, 1, 1, none, "", "inverse sine"});
  t.push_back({M::kMath, "acos", O::kArccos, R::kElementwise1, 1, 1, none, "", "inverse cosine"});
  t.push_back({M::kMath, "atan", O::kArctan, R::kElementwise1, 1, 1, none, "", "inverse tangent"});
  t.push_back({M::kMath, "radians", O::kDeg2Rad, R::kElementwise1, 1, 1, none, "", "degrees to radians"});
  t.push_back({M::kMath, "degrees", O::kRad2Deg, R::kElementwise1, 1, 1, none, "", "radians to degrees"});
  t.push_back({M::kTorch, "asin", O::kArcsin, R::kElementwise1, 1, 1, none, "", "inverse sine"});
  t.push_back({M::kTorch, "acos", O::kArccos, R::kElementwise1, 1, 1, none, "", "inverse cosine"});
  t.push_back({M::kTorch, "atan", O::kArctan, R::kElementwise1, 1, 1, none, "", "inverse tangent"});
  t.push_back({M::kTorch, "sigmoid", O::kSigmoid, R::kElementwise1, 1, 1, none, "", "1 / (1 + exp(-x))"});
  t.push_back({M::kTorch, "relu", O::kRelu, R::kElementwise1, 1, 1, none, "", "max(x, 0)"});
  t.push_back({M::kTorch, "neg", O::kNegative, R::kElementwise1, 1, 1, none, "", "-x"});

  // two-argument elementwise functions
  t.push_back({M::kNumpy, "arctan2", O::kArctan2, R::kElementwise2, 2, 2, none, "", "angle of (x, y): arctan2(y, x)"});
  t.push_back({M::kTorch, "atan2", O::kArctan2, R::kElementwise2, 2, 2, none, "", "angle of (x, y): atan2(y, x)"});
  t.push_back({M::kTorch, "arctan2", O::kArctan2, R::kElementwise2, 2, 2, none, "", "angle of (x, y): arctan2(y, x)"});
  t.push_back({M::kMath, "atan2", O::kArctan2, R::kElementwise2, 2, 2, none, "", "angle of (x, y): atan2(y, x)"});
  t.push_back({M::kNumpy, "minimum", O::kMinimum, R::kElementwise2, 2, 2, none, "", "elementwise minimum"});
  t.push_back({M::kNumpy, "maximum", O::kMaximum, R::kElementwise2, 2, 2, none, "", "elementwise maximum"});
  t.push_back({M::kTorch, "minimum", O::kMinimum, R::kElementwise2, 2, 2, none, "", "elementwise minimum"});
  t.push_back({M::kTorch, "maximum", O::kMaximum, R::kElementwise2, 2, 2, none, "", "elementwise maximum"});
  t.push_back({M::kNumpy, "power", O::kPow, R::kElementwise2, 2, 2, none, "", "x ** y"});
  t.push_back({M::kTorch, "pow", O::kPow, R::kElementwise2, 2, 2, none, "", "x ** y"});
  t.push_back({M::kMath, "pow", O::kPow, R::kElementwise2, 2, 2, none, "", "x ** y"});
  t.push_back({M::kNumpy, "hypot", O::kHypot, R::kElementwise2, 2, 2, none, "", "sqrt(x*x + y*y)"});
  t.push_back({M::kMath, "hypot", O::kHypot, R::kElementwise2, 2, 2, none, "", "sqrt(x*x + y*y)"});
  t.push_back({M::kNumpy, "copysign", O::kCopysign, R::kElementwise2, 2, 2, none, "", "|x| with the sign of y"});
  t.push_back({M::kMath, "copysign", O::kCopysign, R::kElementwise2, 2, 2, none, "", "|x| with the sign of y"});
  t.push_back({M::kNumpy, "fmod", O::kFmod, R::kElementwise2, 2, 2, none, "", "remainder with the sign of x"});
  t.push_back({M::kMath, "fmod", O::kFmod, R::kElementwise2, 2, 2, none, "", "remainder with the sign of x"});
  for (M m : {M::kNumpy, M::kTorch}) {
    t.push_back({m, "logical_and", O::kLogicalAnd, R::kElementwise2, 2, 2, none, "", "elementwise and"});
    t.push_back({m, "logical_or", O::kLogicalOr, R::kElementwise2, 2, 2, none, "", "elementwise or"});
    t.push_back({m, "logical_xor", O::kLogicalXor, R::kElementwise2, 2, 2, none, "", "elementwise exclusive or"});
  }

  // clip / clamp / where
  t.push_back({M::kNumpy, "clip", O::kClip, R::kElementwise3, 3, 3, none, "np.clip(x, lo, hi)", "limit x to [lo, hi]"});
  t.push_back({M::kTorch, "clamp", O::kClip, R::kElementwise3, 1, 3, {"min", "max"}, "torch.clamp(x, min=lo, max=hi)", "limit x to [min, max]; either bound may be left out"});
  t.push_back({M::kTorch, "clip", O::kClip, R::kElementwise3, 1, 3, {"min", "max"}, "torch.clip(x, min=lo, max=hi)", "same as torch.clamp"});
  t.push_back({M::kNumpy, "where", O::kWhere, R::kElementwise3, 3, 3, none, "np.where(cond, a, b)", "a where cond holds, else b"});
  t.push_back({M::kTorch, "where", O::kWhere, R::kElementwise3, 3, 3, none, "torch.where(cond, a, b)", "a where cond holds, else b"});

  // reductions
  struct Reduce {
    const char* name;
    O op;
    const char* doc;
  };
  const Reduce reduce[] = {
      {"sum", O::kSum, "sum of the components"},     {"mean", O::kMean, "mean of the components"},
      {"prod", O::kProd, "product of the components"}, {"min", O::kMin, "smallest component"},
      {"max", O::kMax, "largest component"},         {"all", O::kAll, "true if every component is true"},
      {"any", O::kAny, "true if some component is true"},
  };
  for (const Reduce& r : reduce) {
    t.push_back({M::kNumpy, r.name, r.op, R::kReduce, 1, 2, axis, "", r.doc});
    t.push_back({M::kTorch, r.name, r.op, R::kReduce, 1, 2, dim, "", r.doc});
    t.push_back({M::kMethod, r.name, r.op, R::kReduce, 0, 1, {"axis", "dim", "keepdims", "keepdim"}, "", r.doc});
  }
  t.push_back({M::kNumpy, "amin", O::kMin, R::kReduce, 1, 2, axis, "", "smallest component"});
  t.push_back({M::kNumpy, "amax", O::kMax, R::kReduce, 1, 2, axis, "", "largest component"});
  t.push_back({M::kNumpy, "linalg.norm", O::kNorm, R::kReduce, 1, 2, {"ord", "axis", "keepdims"},
               "np.linalg.norm(x, ord=2, axis=-1)", "vector norm (ord 1, 2 or inf)"});
  t.push_back({M::kTorch, "norm", O::kNorm, R::kReduce, 1, 2, {"p", "dim", "keepdim"},
               "torch.norm(x, p=2, dim=-1)", "vector norm (p 1, 2 or inf)"});
  t.push_back({M::kTorch, "linalg.norm", O::kNorm, R::kReduce, 1, 2, {"ord", "dim", "keepdim"},
               "torch.linalg.norm(x, ord=2, dim=-1)", "vector norm (ord 1, 2 or inf)"});
  t.push_back({M::kTorch, "linalg.vector_norm", O::kNorm, R::kReduce, 1, 2, {"ord", "dim", "keepdim"},
               "torch.linalg.vector_norm(x, ord=2, dim=-1)", "vector norm (ord 1, 2 or inf)"});
  t.push_back({M::kMethod, "norm", O::kNorm, R::kReduce, 0, 1, {"p", "dim", "keepdim"}, "x.norm(p=2, dim=-1)", "vector norm"});

  // vector algebra
  t.push_back({M::kNumpy, "dot", O::kDot, R::kDot, 2, 2, none, "np.dot(a, b)", "dot product of two vectors of equal length"});
  t.push_back({M::kNumpy, "inner", O::kDot, R::kDot, 2, 2, none, "np.inner(a, b)", "dot product"});
  t.push_back({M::kNumpy, "vdot", O::kDot, R::kDot, 2, 2, none, "np.vdot(a, b)", "dot product"});
  t.push_back({M::kTorch, "dot", O::kDot, R::kDot, 2, 2, none, "torch.dot(a, b)", "dot product"});
  t.push_back({M::kMethod, "dot", O::kDot, R::kDot, 1, 1, none, "a.dot(b)", "dot product"});
  t.push_back({M::kNumpy, "cross", O::kCross, R::kCross, 2, 2, none, "np.cross(a, b)", "cross product of two 3-vectors"});
  t.push_back({M::kTorch, "cross", O::kCross, R::kCross, 2, 2, {"dim"}, "torch.cross(a, b, dim=-1)", "cross product of two 3-vectors"});

  // constructors
  t.push_back({M::kNumpy, "array", O::kArray, R::kArray, 1, 1, {"dtype"}, "np.array([a, b, c])", "a vector from scalars"});
  t.push_back({M::kNumpy, "asarray", O::kArray, R::kArray, 1, 1, {"dtype"}, "np.asarray([a, b, c])", "a vector from scalars"});
  t.push_back({M::kTorch, "tensor", O::kArray, R::kArray, 1, 1, {"dtype", "device"}, "torch.tensor([a, b, c])", "a vector from scalars"});
  t.push_back({M::kNumpy, "zeros", O::kZeros, R::kFill, 1, 1, {"dtype"}, "np.zeros(n)", "a vector of n zeros (n constant)"});
  t.push_back({M::kNumpy, "ones", O::kOnes, R::kFill, 1, 1, {"dtype"}, "np.ones(n)", "a vector of n ones (n constant)"});
  t.push_back({M::kTorch, "zeros", O::kZeros, R::kFill, 1, 1, {"dtype", "device"}, "torch.zeros(n)", "a vector of n zeros"});
  t.push_back({M::kTorch, "ones", O::kOnes, R::kFill, 1, 1, {"dtype", "device"}, "torch.ones(n)", "a vector of n ones"});
  // joining per-env values; the checker rules out the axes that would join the batch
  t.push_back({M::kTorch, "stack", O::kStack, R::kStack, 1, 2, {"dim"}, "torch.stack([a, b], dim=-1)",
               "scalars as a vector, vectors as the rows (dim=1) or columns (dim=-1) of a matrix"});
  t.push_back({M::kTorch, "cat", O::kCat, R::kStack, 1, 2, {"dim"}, "torch.cat([u, v], dim=-1)",
               "vectors joined end to end"});
  t.push_back({M::kTorch, "concat", O::kCat, R::kStack, 1, 2, {"dim"}, "torch.concat([u, v], dim=-1)",
               "vectors joined end to end"});
  t.push_back({M::kNumpy, "stack", O::kStack, R::kStack, 1, 2, {"axis"}, "np.stack([a, b])",
               "scalars as a vector, vectors as the rows (axis=0) or columns (axis=-1) of a matrix"});
  t.push_back({M::kNumpy, "concatenate", O::kCat, R::kStack, 1, 2, {"axis"},
               "np.concatenate([u, v])", "vectors joined end to end"});
  for (M m : {M::kNumpy, M::kTorch}) {
    t.push_back({m, "zeros_like", O::kZerosLike, R::kLike, 1, 1, {"dtype", "device"}, "", "zeros of the same shape"});
    t.push_back({m, "ones_like", O::kOnesLike, R::kLike, 1, 1, {"dtype", "device"}, "", "ones of the same shape"});
    t.push_back({m, "full_like", O::kFullLike, R::kElementwise2, 2, 2, {"dtype", "device"}, "", "the value broadcast to the shape of x"});
  }

  // methods beyond the reductions (torch tensors and numpy arrays)
  const Unary methods[] = {
      {"abs", O::kAbs, "absolute value", false, false},
      {"exp", O::kExp, "e to the power x", false, false},
      {"log", O::kLog, "natural logarithm", false, false},
      {"sqrt", O::kSqrt, "square root", false, false},
      {"square", O::kSquare, "x * x", false, false},
      {"tanh", O::kTanh, "hyperbolic tangent", false, false},
      {"sin", O::kSin, "sine", false, false},
      {"cos", O::kCos, "cosine", false, false},
      {"sign", O::kSign, "sign", false, false},
      {"sigmoid", O::kSigmoid, "logistic function", false, false},
      {"neg", O::kNegative, "-x", false, false},
      {"float", O::kFloat, "as float (no-op for values)", false, false},
      {"double", O::kFloat, "as float64 (no-op)", false, false},
      {"item", O::kFloat, "the scalar value (no-op)", false, false},
      {"detach", O::kFloat, "the value itself (no gradients here)", false, false},
      {"clone", O::kFloat, "the value itself (values are never shared)", false, false},
      {"flatten", O::kFloat, "no-op for per-env vectors", false, false},
      {"relu", O::kRelu, "max(x, 0)", false, false},
  };
  for (const Unary& u : methods) t.push_back({M::kMethod, u.name, u.op, R::kElementwise1, 0, 0, none, "", u.doc});
  t.push_back({M::kMethod, "clamp", O::kClip, R::kElementwise3, 0, 2, {"min", "max"}, "x.clamp(min=lo, max=hi)", "limit x"});
  t.push_back({M::kMethod, "clip", O::kClip, R::kElementwise3, 0, 2, {"min", "max"}, "x.clip(lo, hi)", "limit x"});
  t.push_back({M::kMethod, "pow", O::kPow, R::kElementwise2, 1, 1, none, "x.pow(y)", "x ** y"});
  // torch's unsqueeze / squeeze on one env's value: x.unsqueeze(-1) of a scalar is a vec1
  // (a (num_envs, 1) tensor), which broadcasts against vectors; x.unsqueeze(0) of a task
  // constant adds the axis the batch broadcasts along (no change per env)
  const std::vector<std::string> dim_kw = {"dim"};
  t.push_back({M::kMethod, "unsqueeze", O::kUnsqueeze, R::kAxis, 0, 1, dim_kw, "x.unsqueeze(-1)",
               "a scalar as a vec1 (to broadcast against vectors)"});
  t.push_back({M::kTorch, "unsqueeze", O::kUnsqueeze, R::kAxis, 1, 2, dim_kw,
               "torch.unsqueeze(x, -1)", "a scalar as a vec1 (to broadcast against vectors)"});
  t.push_back({M::kMethod, "squeeze", O::kSqueeze, R::kAxis, 0, 1, dim_kw, "x.squeeze(-1)",
               "a vec1 as a scalar; other values unchanged"});
  t.push_back({M::kTorch, "squeeze", O::kSqueeze, R::kAxis, 1, 2, dim_kw, "torch.squeeze(x, -1)",
               "a vec1 as a scalar; other values unchanged"});

  // Python builtins
  t.push_back({M::kBuiltins, "abs", O::kAbs, R::kElementwise1, 1, 1, none, "abs(x)", "absolute value"});
  t.push_back({M::kBuiltins, "min", O::kPyMin, R::kVariadicMinMax, 1, 16, none, "min(a, b, ...)", "smallest argument, or smallest component of one vector"});
  t.push_back({M::kBuiltins, "max", O::kPyMax, R::kVariadicMinMax, 1, 16, none, "max(a, b, ...)", "largest argument, or largest component of one vector"});
  t.push_back({M::kBuiltins, "sum", O::kPySum, R::kPySum, 1, 1, none, "sum(v)", "sum of a vector's components"});
  t.push_back({M::kBuiltins, "len", O::kLen, R::kLen, 1, 1, none, "len(v)", "number of components (a constant)"});
  t.push_back({M::kBuiltins, "float", O::kFloat, R::kElementwise1, 1, 1, none, "float(x)", "as a float"});
  t.push_back({M::kBuiltins, "bool", O::kBool, R::kElementwise1, 1, 1, none, "bool(x)", "as a truth value"});
  t.push_back({M::kBuiltins, "pow", O::kPow, R::kElementwise2, 2, 2, none, "pow(x, y)", "x ** y"});
  t.push_back({M::kBuiltins, "round", O::kRound, R::kElementwise1, 1, 1, none, "round(x)", "round half to even"});

  // Isaac Gym's helpers (isaacgym/torch_utils.py, IsaacGymEnvs' torch_jit_utils.py), which
  // Isaac Gym rewards call by bare name. Upstream they take (num_envs, 4) quaternions in
  // the order x, y, z, w; here they take one env's quaternion in the task's
  // quaternion_order, and compute what upstream computes, in its order of operations.
  const std::vector<std::string> axis_kw = {"axis"};
  const std::vector<std::string> eps_kw = {"eps"};
  struct Helper {
    const char* name;
    O op;
    int min_args, max_args;
    const std::vector<std::string>* keywords;
    const char* signature;
    const char* doc;
  };
  const Helper helpers[] = {
      {"quat_mul", O::kQuatMul, 2, 2, &none, "quat_mul(a, b)", "quaternion product a * b"},
      {"quat_conjugate", O::kQuatConjugate, 1, 1, &none, "quat_conjugate(q)",
       "the conjugate (inverse of a unit quaternion)"},
      {"quat_apply", O::kQuatApply, 2, 2, &none, "quat_apply(q, v)", "v rotated by q (3-vector)"},
      {"tf_vector", O::kQuatApply, 2, 2, &none, "tf_vector(q, v)", "v rotated by q (3-vector)"},
      {"quat_rotate", O::kQuatRotate, 2, 2, &none, "quat_rotate(q, v)",
       "v rotated by q (3-vector)"},
      {"my_quat_rotate", O::kQuatRotate, 2, 2, &none, "my_quat_rotate(q, v)",
       "v rotated by q (3-vector)"},
      {"get_basis_vector", O::kQuatRotate, 2, 2, &none, "get_basis_vector(q, v)",
       "v rotated by q (3-vector)"},
      {"quat_rotate_inverse", O::kQuatRotateInverse, 2, 2, &none, "quat_rotate_inverse(q, v)",
       "v rotated by the inverse of q: a world vector in q's frame"},
      {"quat_axis", O::kQuatAxis, 1, 2, &axis_kw, "quat_axis(q, axis=0)",
       "q's local x, y or z axis (axis 0, 1, 2) in the world frame"},
      {"normalize", O::kNormalize, 1, 2, &eps_kw, "normalize(v, eps=1e-9)", "v / max(|v|, eps)"},
      {"quat_unit", O::kQuatUnit, 1, 1, &none, "quat_unit(q)", "q / max(|q|, 1e-9)"},
      {"tf_apply", O::kTfApply, 3, 3, &none, "tf_apply(q, t, v)",
       "v rotated by q, then moved by t"},
      {"tensor_clamp", O::kTensorClamp, 3, 3, &none, "tensor_clamp(x, lo, hi)",
       "max(min(x, hi), lo)"},
      {"saturate", O::kTensorClamp, 3, 3, &none, "saturate(x, lo, hi)", "max(min(x, hi), lo)"},
      {"scale", O::kScale, 3, 3, &none, "scale(x, lo, hi)", "[-1, 1] mapped to [lo, hi]"},
      {"unscale", O::kUnscale, 3, 3, &none, "unscale(x, lo, hi)", "[lo, hi] mapped to [-1, 1]"},
      {"normalize_angle", O::kNormalizeAngle, 1, 1, &none, "normalize_angle(x)",
       "the angle wrapped to [-pi, pi]"},
      {"quat_diff_rad", O::kQuatDiffRad, 2, 2, &none, "quat_diff_rad(a, b)",
       "the angle (radians) of the rotation between a and b"},
      {"get_euler_xyz", O::kGetEulerXyz, 1, 1, &none, "roll, pitch, yaw = get_euler_xyz(q)",
       "Euler angles x, y, z of q, each in [0, 2 pi)"},
      {"quat_from_euler_xyz", O::kQuatFromEulerXyz, 3, 3, &none,
       "quat_from_euler_xyz(roll, pitch, yaw)", "the quaternion of Euler angles x, y, z"},
      {"quat_from_angle_axis", O::kQuatFromAngleAxis, 2, 2, &none,
       "quat_from_angle_axis(angle, axis)",
       "the unit quaternion turning by angle about axis (3-vector)"},
  };
  for (const Helper& h : helpers)
    t.push_back({M::kIsaacGym, h.name, h.op, R::kIsaacGym, h.min_args, h.max_args, *h.keywords,
                 h.signature, h.doc});

  // constants
  for (M m : {M::kNumpy, M::kTorch, M::kMath}) {
    t.push_back({m, "pi", O::kPi, R::kConstant, 0, 0, none, "", "3.14159..."});
    t.push_back({m, "e", O::kE, R::kConstant, 0, 0, none, "", "2.71828..."});
    t.push_back({m, "inf", O::kInf, R::kConstant, 0, 0, none, "", "positive infinity"});
    t.push_back({m, "nan", O::kNan, R::kConstant, 0, 0, none, "", "not a number"});
  }

  // default signature text: name(x) / name(x, y) / name(x, axis)
  for (Builtin& b : t) {
    if (b.signature[0] != '\0') continue;
    static std::deque<std::string> storage;  // stable addresses: keeps the text alive with the table
    const std::string prefix = LibraryPrefix(b.library);
    std::string args;
    if (b.rule == R::kConstant) {
      storage.push_back(prefix + b.name);
    } else {
      const int shown = b.max_args;
      const char* names[] = {"x", "y", "z"};
      for (int i = 0; i < shown && i < 3; ++i) args += std::string(i ? ", " : "") + names[i];
      if (b.rule == R::kReduce) args = b.library == M::kMethod ? "dim=-1" : b.library == M::kTorch ? "x, dim=-1" : "x, axis=-1";
      storage.push_back(prefix + b.name + "(" + args + ")");
    }
    b.signature = storage.back().c_str();
  }
  return t;
}

}  // namespace

const std::vector<Builtin>& AllBuiltins() {
  static const std::vector<Builtin> table = MakeTable();
  return table;
}

const Builtin* FindBuiltin(Library module, std::string_view name) {
  // The checker looks up every name it reads: an index instead of a scan of
  // the table. The first entry of a (module, name) pair wins, as in a scan.
  using Index = std::unordered_map<std::string_view, const Builtin*>;
  constexpr size_t kModules = static_cast<size_t>(Library::kIsaacGym) + 1;
  static const std::array<Index, kModules> index = [] {
    std::array<Index, kModules> by_module;
    for (const Builtin& b : AllBuiltins())
      by_module[static_cast<size_t>(b.library)].emplace(b.name, &b);
    return by_module;
  }();
  const Index& names = index[static_cast<size_t>(module)];
  const auto it = names.find(name);
  return it == names.end() ? nullptr : it->second;
}

std::vector<std::string> BuiltinNames(Library module) {
  std::vector<std::string> names;
  for (const Builtin& b : AllBuiltins()) {
    if (b.library == module) names.emplace_back(b.name);
  }
  return names;
}

bool ModuleFromName(std::string_view name, Library* out) {
  if (name == "numpy") *out = Library::kNumpy;
  else if (name == "torch") *out = Library::kTorch;
  else if (name == "math") *out = Library::kMath;
  else return false;
  return true;
}

const char* ModuleName(Library module) {
  switch (module) {
    case Library::kBuiltins: return "builtins";
    case Library::kNumpy: return "numpy";
    case Library::kTorch: return "torch";
    case Library::kMath: return "math";
    case Library::kMethod: return "method";
    case Library::kIsaacGym: return "isaacgym.torch_utils";
  }
  return "?";
}

const char* LibraryPrefix(Library library) {
  switch (library) {
    case Library::kNumpy: return "np.";
    case Library::kTorch: return "torch.";
    case Library::kMath: return "math.";
    case Library::kMethod: return "x.";
    case Library::kBuiltins:
    case Library::kIsaacGym: return "";
  }
  return "";
}

bool IsSubmodule(Library module, std::string_view prefix) {
  return (module == Library::kNumpy || module == Library::kTorch) && prefix == "linalg";
}

}  // namespace rewardc::compiler
