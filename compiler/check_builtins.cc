// Checking calls of builtin functions: the argument count and keywords, then
// the shape rule of the builtin (compiler/builtins.h), one function per rule.
#include "compiler/check_internal.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "compiler/fold.h"

namespace rewardc::compiler::check_internal {
namespace {

// A float value of x's shape (no facts): a scalar, vector or matrix.
Type ShapeOf(const Type& x) {
  if (x.kind == TypeKind::kVec) return Type::Vec(x.dim);
  if (x.kind == TypeKind::kMat) return Type::Mat(x.rows, x.dim);
  return Type::Float();
}

// Whether argument i of a builtin may be a matrix: the elementwise functions,
// clip and where, the reductions (their first argument) and zeros_like. Not
// Python's float / bool / round of one, nor `.item()` and `.flatten()` (which
// in batched torch code would flatten the batch into the matrix).
bool TakesMatrix(const Builtin& b, size_t i) {
  switch (b.rule) {
    case ShapeRule::kElementwise1:
      if (b.library == Library::kBuiltins && b.op != BuiltinOp::kAbs) return false;
      return std::string_view(b.name) != "item" && std::string_view(b.name) != "flatten";
    case ShapeRule::kElementwise2:
    case ShapeRule::kElementwise3:
    case ShapeRule::kLike: return true;
    case ShapeRule::kReduce: return i == 0;
    default: return false;
  }
}

}  // namespace

Type Checker::BuiltinType(const Builtin* b) {
  if (b->rule == ShapeRule::kConstant) return Type::Constant(ConstantValue(b->op));
  Type t = Type::Make(TypeKind::kBuiltin, 0);
  t.builtin = b;
  return t;
}

Type Checker::CheckBuiltin(const Builtin& b, const Type* receiver, Expr& call,
                           std::vector<Type> args) {
  const std::string name = CalleeText(call);
  // keywords
  std::optional<double> axis;
  bool has_axis = false;
  Span axis_span = call.span;
  std::optional<double> order;
  Type kw_min, kw_max;
  bool has_min = false, has_max = false;
  for (size_t k = 0; k < call.keywords.size(); ++k) {
    const std::string& kw = call.keywords[k];
    const Type& kt = call.kwargs[k]->type;
    if (std::find(b.keywords.begin(), b.keywords.end(), kw) == b.keywords.end()) {
      Diagnostic& d = Error(Code::E0204, call.keyword_spans[k],
                            fmt::format("`{}` has no keyword `{}`", name, kw));
      if (!b.keywords.empty()) {
        std::string list;
        for (const std::string& a : b.keywords) list += (list.empty() ? "" : ", ") + Quote(a);
        d.notes.push_back("it accepts " + list);
      } else {
        d.notes.push_back("it takes no keyword arguments");
      }
      return Type::Error();
    }
    if (kw == "axis" || kw == "dim") {
      has_axis = true;
      axis_span = Join(call.keyword_spans[k], call.kwargs[k]->span);
      if (kt.kind == TypeKind::kNone) continue;
      if (kt.kind != TypeKind::kInt || !kt.constant) {
        Error(Code::E0208, call.kwargs[k]->span,
              fmt::format("`{}` must be an integer constant", kw));
        return Type::Error();
      }
      axis = *kt.constant;
    } else if (kw == "ord" || kw == "p") {
      if (!kt.constant) {
        Error(Code::E0204, call.kwargs[k]->span,
              fmt::format("`{}` must be a constant (1, 2 or inf)", kw));
        return Type::Error();
      }
      order = *kt.constant;
    } else if (kw == "min") {
      kw_min = kt;
      has_min = kt.kind != TypeKind::kNone;
    } else if (kw == "max") {
      kw_max = kt;
      has_max = kt.kind != TypeKind::kNone;
    } else if (kw == "keepdims" || kw == "keepdim") {
      if (kt.kind != TypeKind::kBool || !kt.constant) {
        Error(Code::E0208, call.kwargs[k]->span, fmt::format("`{}` must be True or False", kw));
        return Type::Error();
      }
    }
  }
  // positional arity (methods: the receiver comes first)
  const int given = static_cast<int>(args.size());
  if (given < b.min_args || given > b.max_args) {
    const std::string want = b.min_args == b.max_args
                                 ? std::to_string(b.min_args)
                                 : fmt::format("{} to {}", b.min_args, b.max_args);
    Diagnostic& d =
        Error(Code::E0203, call.span,
              fmt::format("`{}` takes {} positional argument{} but {} {} given", name, want,
                          b.max_args == 1 ? "" : "s", given, given == 1 ? "was" : "were"));
    d.notes.push_back(fmt::format("signature: {}", b.signature));
    return Type::Error();
  }
  if (receiver) args.insert(args.begin(), *receiver);
  for (size_t i = 0; i < args.size(); ++i) {
    const bool numeric_ok =
        args[i].is_numeric() || (args[i].kind == TypeKind::kMat && TakesMatrix(b, i)) ||
        (b.rule == ShapeRule::kArray && args[i].kind == TypeKind::kTuple) ||
        (b.rule == ShapeRule::kFill && args[i].kind == TypeKind::kTuple) ||
        (b.rule == ShapeRule::kPySum && args[i].kind == TypeKind::kTuple) ||
        (b.rule == ShapeRule::kLen && args[i].kind == TypeKind::kTuple) ||
        (b.rule == ShapeRule::kStack && i == 0 && args[i].kind == TypeKind::kTuple) ||
        (b.op == BuiltinOp::kFloat && args[i].kind == TypeKind::kString) ||
        (b.rule == ShapeRule::kReduce && i == 1 && args[i].kind == TypeKind::kNone) ||
        // torch.clip(x, 0.0, None) / x.clamp(None, 1.0): a bound left open
        (b.op == BuiltinOp::kClip && i >= 1 && args[i].kind == TypeKind::kNone);
    if (!numeric_ok) {
      Error(Code::E0207, ArgSpan(call, receiver, i),
            fmt::format("`{}` cannot take a {}", name, TypeName(args[i])));
      return Type::Error();
    }
  }
  BuiltinCall bc{b,         receiver, call,   std::move(args), name,    axis,   has_axis,
                 axis_span, order,    kw_min, kw_max,          has_min, has_max};
  switch (b.rule) {
    case ShapeRule::kElementwise1: return CheckElementwise1(bc);
    case ShapeRule::kElementwise2: return CheckElementwise2(bc);
    case ShapeRule::kElementwise3: return CheckElementwise3(bc);
    case ShapeRule::kReduce: return CheckReduce(bc);
    case ShapeRule::kDot: return CheckDotOrCross(bc);
    case ShapeRule::kCross: return CheckDotOrCross(bc);
    case ShapeRule::kArray: return CheckArray(bc);
    case ShapeRule::kFill: return CheckFill(bc);
    case ShapeRule::kLike: return CheckLike(bc);
    case ShapeRule::kVariadicMinMax: return CheckVariadicMinMax(bc);
    case ShapeRule::kPySum: return CheckPySum(bc);
    case ShapeRule::kLen: return CheckLen(bc);
    case ShapeRule::kConstant: return CheckConstantCall(bc);
    case ShapeRule::kIsaacGym: return CheckIsaacGym(bc);
    case ShapeRule::kAxis: return CheckAxis(bc);
    case ShapeRule::kStack: return CheckStack(bc);
  }
  return Type::Error();
}

// f(x): the shape of x
Type Checker::CheckElementwise1(BuiltinCall& bc) {
  const Builtin& b = bc.builtin;
  Expr& call = bc.call;
  std::vector<Type>& args = bc.args;
  const Type& x = args[0];
  if (b.op == BuiltinOp::kFloat && x.kind == TypeKind::kString) {
    const std::string& s = call.args[1]->text;
    if (s == "inf" || s == "+inf" || s == "infinity") return Type::Constant(kInf);
    if (s == "-inf" || s == "-infinity") return Type::Constant(-kInf);
    if (s == "nan") return Type::Constant(std::nan(""));
    Error(Code::E0207, call.span, "`float` of a string is only supported for \"inf\" and \"nan\"");
    return Type::Error();
  }
  Type out = ShapeOf(x);
  const bool to_bool = b.op == BuiltinOp::kIsNan || b.op == BuiltinOp::kIsInf ||
                       b.op == BuiltinOp::kIsFinite || b.op == BuiltinOp::kLogicalNot ||
                       b.op == BuiltinOp::kBool;
  if (to_bool) {
    if (!out.is_scalar())
      out.elem_bool = true;
    else
      out.kind = TypeKind::kBool;
    out.range = Range{0, 1};
  }
  out.from_observable = x.from_observable;
  if (x.is_scalar() && x.constant) {
    const double v = FoldUnary(b.op, *x.constant);
    out.constant = v;
    out.range = std::isnan(v) ? Range{} : Range{v, v};
    return out;
  }
  if (!to_bool) out.range = UnaryRange(b.op, x.range);
  return out;
}

// f(x, y): the broadcast shape
Type Checker::CheckElementwise2(BuiltinCall& bc) {
  const Builtin& b = bc.builtin;
  Expr& call = bc.call;
  std::vector<Type>& args = bc.args;
  const std::string& name = bc.name;
  Type out = Broadcast(args[0], args[1], call.span, Quote(name));
  if (out.is_error()) return out;
  if (out.kind == TypeKind::kInt) out.kind = TypeKind::kFloat;
  const bool logical = b.op == BuiltinOp::kLogicalAnd || b.op == BuiltinOp::kLogicalOr ||
                       b.op == BuiltinOp::kLogicalXor;
  if (logical) {
    if (!out.is_scalar())
      out.elem_bool = true;
    else
      out.kind = TypeKind::kBool;
    out.range = Range{0, 1};
  } else if (b.op == BuiltinOp::kMinimum) {
    out.range = Range{std::min(args[0].range.lo, args[1].range.lo),
                      std::min(args[0].range.hi, args[1].range.hi)};
  } else if (b.op == BuiltinOp::kMaximum) {
    out.range = Range{std::max(args[0].range.lo, args[1].range.lo),
                      std::max(args[0].range.hi, args[1].range.hi)};
  } else if (b.op == BuiltinOp::kHypot) {
    out.range = Range{0, kInf};
  } else if (b.op == BuiltinOp::kFullLike) {
    if (args[0].is_scalar() && !args[1].is_scalar()) {
      Error(Code::E0201, call.span,
            fmt::format("`{}` of a scalar cannot be filled with a {}", name, TypeName(args[1])));
      return Type::Error();
    }
    out = ShapeOf(args[0]);
    out.range = args[1].range;
  }
  if (args[0].is_scalar() && args[1].is_scalar() && args[0].constant && args[1].constant) {
    const double v = FoldBinaryBuiltin(b.op, *args[0].constant, *args[1].constant);
    out.constant = v;
    out.range = std::isnan(v) ? Range{} : Range{v, v};
  }
  return out;
}

// f(x, lo, hi) and where(c, a, b): the broadcast shape
Type Checker::CheckElementwise3(BuiltinCall& bc) {
  const Builtin& b = bc.builtin;
  Expr& call = bc.call;
  std::vector<Type>& args = bc.args;
  const std::string& name = bc.name;
  const Type& kw_min = bc.kw_min;
  const Type& kw_max = bc.kw_max;
  const bool has_min = bc.has_min;
  const bool has_max = bc.has_max;
  if (b.op == BuiltinOp::kWhere) {
    const Type& c = args[0];
    if (c.kind == TypeKind::kVec && !c.elem_bool && c.from_observable) {
      // a float vector as a condition is legal numpy (nonzero = true); keep it
    }
    Type out = Broadcast(args[1], args[2], call.span, Quote(name));
    if (out.is_error()) return out;
    out = Broadcast(c, out, call.span, Quote(name));
    if (out.is_error()) return out;
    if (out.kind == TypeKind::kInt) out.kind = TypeKind::kFloat;
    out.range = interval::Union(args[1].range, args[2].range);
    out.from_observable = bc.FromObservable();
    if (c.constant) {
      Warn(Code::W0204, call.args[1]->span,
           fmt::format("the condition of `{}` is always {}", name,
                       *c.constant != 0 ? "true" : "false"));
    }
    return out;
  }
  // clip / clamp: (x, lo, hi) positionally or min= / max=
  Type lo = args.size() > 1 ? args[1] : kw_min;
  Type hi = args.size() > 2 ? args[2] : kw_max;
  const bool have_lo = args.size() > 1 ? args[1].kind != TypeKind::kNone : has_min;
  const bool have_hi = args.size() > 2 ? args[2].kind != TypeKind::kNone : has_max;
  if (!have_lo && !have_hi) {
    Error(Code::E0203, call.span, fmt::format("`{}` needs at least one bound", name));
    return Type::Error();
  }
  Type out = ShapeOf(args[0]);
  for (const Type* bound : {&lo, &hi}) {
    if (bound->kind == TypeKind::kNone || bound->kind == TypeKind::kError) continue;
    if (!bound->is_numeric()) {
      Error(Code::E0207, call.span, fmt::format("the bounds of `{}` must be numbers", name));
      return Type::Error();
    }
    out = Broadcast(out, *bound, call.span, Quote(name));
    if (out.is_error()) return out;
  }
  if (out.kind == TypeKind::kInt) out.kind = TypeKind::kFloat;
  out.range = args[0].range;
  if (have_lo && lo.constant) out.range.lo = std::max(out.range.lo, *lo.constant);
  if (have_hi && hi.constant) out.range.hi = std::min(out.range.hi, *hi.constant);
  out.range = interval::Sanitize(out.range);
  out.from_observable = args[0].from_observable;
  if (have_lo && have_hi && lo.constant && hi.constant && *lo.constant > *hi.constant) {
    Warn(Code::W0201, call.span,
         fmt::format("`{}` has its lower bound above its upper bound", name));
  }
  return out;
}

// sum, mean, norm, min, max, ... over the components: a scalar
// torch.sum(a) without `dim` reduces every element of the batched tensor,
// the environments too; per environment it is a's own value (a scalar) or
// the sum of its components (a vector). The compiled reward keeps the per-env
// meaning, which is what a reward can mean; the warning says where it differs.
void Checker::WarnBatchReduction(const Expr& call, const Type& x) {
  Diagnostic& d = Warn(Code::W0206, call.span,
                       fmt::format("`{}` has no `dim`: in batched torch code it reduces over "
                                   "the batch of environments",
                                   TextOf(call)));
  if (x.is_scalar()) {
    d.notes.push_back(
        "rewardc reads a reward per environment, where this is the value itself (so `a - "
        "torch.mean(a)` is 0 here, and a batch-centred value in torch)");
    d.helps.push_back("drop the reduction if the per-environment value is meant");
  } else {
    d.notes.push_back(
        "rewardc reads a reward per environment, where this reduces the vector's components");
    d.helps.push_back("write `dim=-1` to say so");
  }
}

// A reduction of a matrix: over all of it without an axis, else along its rows
// (the last axis: one result per row) or its columns. The checker records the
// groups in call.gather for lowering.
Type Checker::ReduceMatrix(BuiltinCall& bc) {
  const Builtin& b = bc.builtin;
  Expr& call = bc.call;
  const Type& x = bc.args[0];
  const std::string& name = bc.name;
  call.gather.clear();
  const bool logical = b.op == BuiltinOp::kAll || b.op == BuiltinOp::kAny;
  for (size_t k = 0; k < call.keywords.size(); ++k) {
    const Type& kt = call.kwargs[k]->type;
    if ((call.keywords[k] == "keepdim" || call.keywords[k] == "keepdims") && kt.constant &&
        *kt.constant != 0) {
      Diagnostic& d = Error(Code::E0204, call.keyword_spans[k],
                            fmt::format("`{}` of a {} with `{}=True` is not supported", name,
                                        TypeName(x), call.keywords[k]));
      d.notes.push_back("the kept axis would change how the result broadcasts");
      d.helps.push_back("reduce without it, and index the result");
      return Type::Error();
    }
  }
  if (!bc.has_axis || !bc.axis) {
    if (b.op == BuiltinOp::kNorm && bc.order) {
      Error(Code::E0204, call.span,
            fmt::format("`{}` of a {} with an order is a matrix norm, which is not supported", name,
                        TypeName(x)))
          .helps.push_back("give the axis of the vector norm, e.g. `dim=-1`");
      return Type::Error();
    }
    if (x.from_observable &&
        (b.library == Library::kTorch || (b.library == Library::kMethod && torch_style_)) &&
        b.op != BuiltinOp::kNorm)
      WarnBatchReduction(call, x);
    Type out = logical ? Type::Bool() : Type::Float();
    if (b.op == BuiltinOp::kNorm) out.range = Range{0, kInf};
    out.from_observable = x.from_observable;
    return out;
  }
  const bool batched = b.library == Library::kTorch || torch_style_;
  const int rank = batched ? 3 : 2;
  const double given = *bc.axis;
  const double a = given < 0 ? given + rank : given;
  if (a != rank - 1 && a != rank - 2) {
    Diagnostic& d =
        Error(Code::E0204, bc.axis_span,
              fmt::format("`{}` over axis {} of a {} is not supported", name, given, TypeName(x)));
    if (batched && a == 0)
      d.notes.push_back("in batched (torch-style) code, axis 0 is the batch of environments");
    d.helps.push_back(fmt::format("`dim=-1` reduces each row, `dim=-2` each column{}",
                                  batched ? " (2 and 1 in torch's numbering)" : ""));
    return Type::Error();
  }
  const bool per_row = a == rank - 1;
  const int groups = per_row ? x.rows : x.dim;
  if (per_row) {
    for (int k = 0; k < x.rows * x.dim; ++k) call.gather.push_back(k);
  } else {
    for (int c = 0; c < x.dim; ++c) {
      for (int r = 0; r < x.rows; ++r) call.gather.push_back(r * x.dim + c);
    }
  }
  Type out = Type::Vec(groups);
  out.elem_bool = logical;
  if (logical) out.range = Range{0, 1};
  if (b.op == BuiltinOp::kNorm) out.range = Range{0, kInf};
  if (b.op == BuiltinOp::kMin || b.op == BuiltinOp::kMax) out.range = x.range;
  out.from_observable = x.from_observable;
  if (b.library == Library::kTorch && (b.op == BuiltinOp::kMax || b.op == BuiltinOp::kMin)) {
    Type pair = Type::Make(TypeKind::kTuple, 0);  // (values, indices)
    pair.elems = {out, Type::Vec(groups)};
    pair.elems[1].from_observable = x.from_observable;
    return pair;
  }
  return out;
}

Type Checker::CheckReduce(BuiltinCall& bc) {
  const Builtin& b = bc.builtin;
  const Type* receiver = bc.receiver;
  Expr& call = bc.call;
  std::vector<Type>& args = bc.args;
  const std::string& name = bc.name;
  std::optional<double>& axis = bc.axis;
  bool& has_axis = bc.has_axis;
  Span& axis_span = bc.axis_span;
  std::optional<double>& order = bc.order;
  const Type& x = args[0];
  // a second positional is the norm order, or the axis
  if (args.size() > 1) {
    const Type& second = args[1];
    if (b.op == BuiltinOp::kNorm) {
      if (second.kind != TypeKind::kNone) {
        if (!second.constant) {
          Error(Code::E0204, ArgSpan(call, receiver, 1),
                "the norm order must be a constant (1, 2 or inf)");
          return Type::Error();
        }
        order = *second.constant;
      }
    } else if (b.library == Library::kTorch &&
               (b.op == BuiltinOp::kMax || b.op == BuiltinOp::kMin) &&
               !(second.kind == TypeKind::kInt && second.constant)) {
      // torch.max(a, b): elementwise
      Type out = Broadcast(x, second, call.span, Quote(name));
      if (out.kind == TypeKind::kInt) out.kind = TypeKind::kFloat;
      return out;
    } else if (second.kind != TypeKind::kNone) {
      if (second.kind != TypeKind::kInt || !second.constant) {
        Error(Code::E0208, ArgSpan(call, receiver, 1), "the axis must be an integer constant");
        return Type::Error();
      }
      axis = *second.constant;
      has_axis = true;
      axis_span = ArgSpan(call, receiver, 1);
    }
  }
  if (order && !(*order == 1 || *order == 2 || std::isinf(*order))) {
    Error(Code::E0204, call.span,
          fmt::format("norm order {} is not supported; use 1, 2 or inf", *order));
    return Type::Error();
  }
  if (x.kind == TypeKind::kMat) return ReduceMatrix(bc);
  if (has_axis && axis) {
    const bool batched_lib = b.library == Library::kTorch || torch_style_ ||
                             (b.library == Library::kMethod && torch_style_);
    const double a = *axis;
    const bool ok = a == -1 || (batched_lib ? a == 1 : a == 0);
    if (!ok) {
      Diagnostic& d =
          Error(Code::E0204, axis_span, fmt::format("`{}` over axis {} is not supported", name, a));
      if (a == 0 && batched_lib) {
        d.notes.push_back("in batched (torch-style) code, axis 0 is the batch of environments");
      }
      d.helps.push_back("reduce over the vector's components with `dim=-1` (`axis=-1`)");
      return Type::Error();
    }
  }
  Type out = (b.op == BuiltinOp::kAll || b.op == BuiltinOp::kAny) ? Type::Bool() : Type::Float();
  out.from_observable = x.from_observable;
  if (!has_axis && b.op != BuiltinOp::kNorm && x.from_observable &&
      (b.library == Library::kTorch || (b.library == Library::kMethod && torch_style_))) {
    WarnBatchReduction(call, x);
  }
  if (b.library == Library::kTorch && (b.op == BuiltinOp::kMax || b.op == BuiltinOp::kMin) &&
      has_axis) {
    // torch.max(x, dim=...) gives (values, indices)
    Type pair = Type::Make(TypeKind::kTuple, 0);
    pair.elems = {out, Type::Float()};
    return pair;
  }
  if (b.op == BuiltinOp::kNorm) {
    if (x.unit_norm && !order.has_value()) {
      Warn(Code::W0202, call.span,
           fmt::format("`{}` is always 1: {} is a unit quaternion", TextOf(call),
                       call.args.size() > 1 ? TextOf(*ArgExpr(call, receiver, 0))
                                            : std::string("its argument")))
          .helps.push_back("compare it with a reference orientation instead, e.g. `1 - abs(q[0])`");
      return Type::Constant(1);
    }
    out.range = Range{0, kInf};
    if (x.range.lo > 0 || x.range.hi < 0) out.range.lo = 0;
    return out;
  }
  if (x.is_scalar()) {
    out.range = x.range;
    out.constant = x.constant;
    return out;
  }
  const int n = x.dim;
  switch (b.op) {
    case BuiltinOp::kSum:
      out.range = interval::Mul(x.range, Range{static_cast<double>(n), static_cast<double>(n)});
      break;
    case BuiltinOp::kMean:
    case BuiltinOp::kMin:
    case BuiltinOp::kMax: out.range = x.range; break;
    case BuiltinOp::kAll:
    case BuiltinOp::kAny: out.range = Range{0, 1}; break;
    default: break;
  }
  out.range = interval::Sanitize(out.range);
  return out;
}

// dot(a, b) of equal-length vectors, a scalar; cross(a, b) of 3-vectors, a 3-vector
Type Checker::CheckDotOrCross(BuiltinCall& bc) {
  const Builtin& b = bc.builtin;
  Expr& call = bc.call;
  std::vector<Type>& args = bc.args;
  const std::string& name = bc.name;
  const Type& x = args[0];
  const Type& y = args[1];
  if (x.kind != TypeKind::kVec || y.kind != TypeKind::kVec || x.dim != y.dim ||
      (b.rule == ShapeRule::kCross && x.dim != 3)) {
    Error(Code::E0201, call.span,
          fmt::format("`{}` needs two {}, not a {} and a {}", name,
                      b.rule == ShapeRule::kCross ? "3-vectors" : "vectors of equal length",
                      TypeName(x), TypeName(y)));
    return Type::Error();
  }
  Type out = b.rule == ShapeRule::kDot ? Type::Float() : Type::Vec(3);
  out.from_observable = bc.FromObservable();
  return out;
}

// array([scalars]): a vector
Type Checker::CheckArray(BuiltinCall& bc) {
  Expr& call = bc.call;
  std::vector<Type>& args = bc.args;
  const std::string& name = bc.name;
  const Type& x = args[0];
  if (x.kind == TypeKind::kVec) return x;
  if (x.is_scalar()) {
    Type out = x.kind == TypeKind::kBool ? Type::Bool() : Type::Float();
    out.constant = x.constant;
    out.range = x.range;
    out.from_observable = x.from_observable;
    return out;
  }
  if (x.elems.empty() || static_cast<int>(x.elems.size()) > kMaxVectorLength) {
    Error(Code::E0207, call.span,
          fmt::format("`{}` needs 1 to {} numbers", name, kMaxVectorLength));
    return Type::Error();
  }
  Type out = Type::Vec(static_cast<int>(x.elems.size()));
  bool first = true;
  for (const Type& el : x.elems) {
    if (el.is_error()) return el;
    if (!el.is_scalar()) {
      Error(Code::E0207, call.span,
            fmt::format("`{}` takes a flat list of numbers, not a {}", name, TypeName(el)));
      return Type::Error();
    }
    out.range = first ? el.range : interval::Union(out.range, el.range);
    first = false;
    out.from_observable = out.from_observable || el.from_observable;
  }
  return out;
}

// zeros(n), ones(n) with a constant n: a vector
Type Checker::CheckFill(BuiltinCall& bc) {
  const Builtin& b = bc.builtin;
  const Type* receiver = bc.receiver;
  Expr& call = bc.call;
  std::vector<Type>& args = bc.args;
  const std::string& name = bc.name;
  const Type& x = args[0];
  double n = 0;
  if (x.kind == TypeKind::kInt && x.constant) {
    n = *x.constant;
  } else if (x.kind == TypeKind::kTuple && x.elems.size() == 1 &&
             x.elems[0].kind == TypeKind::kInt && x.elems[0].constant) {
    n = *x.elems[0].constant;
  } else {
    Error(Code::E0208, ArgSpan(call, receiver, 0),
          fmt::format("the length for `{}` must be an integer constant", name));
    return Type::Error();
  }
  if (!(n >= 1 && n <= kMaxVectorLength)) {  // NaN too
    Error(Code::E0207, ArgSpan(call, receiver, 0),
          fmt::format("the length must be 1 to {}", kMaxVectorLength));
    return Type::Error();
  }
  Type out = Type::Vec(static_cast<int>(n));
  const double v = b.op == BuiltinOp::kZeros ? 0 : 1;
  out.range = Range{v, v};
  return out;
}

// zeros_like(x), ...: the shape of x
Type Checker::CheckLike(BuiltinCall& bc) {
  const Builtin& b = bc.builtin;
  std::vector<Type>& args = bc.args;
  Type out = ShapeOf(args[0]);
  const double v = b.op == BuiltinOp::kZerosLike ? 0 : 1;
  out.range = Range{v, v};
  // the shape of an observable's value: in torch it has the batch axis (unsqueeze)
  out.from_observable = args[0].from_observable;
  if (out.kind == TypeKind::kFloat) out.constant = v;
  return out;
}

// min(a, b, ...) broadcast; min(vector) a scalar
Type Checker::CheckVariadicMinMax(BuiltinCall& bc) {
  const Builtin& b = bc.builtin;
  const Type* receiver = bc.receiver;
  Expr& call = bc.call;
  std::vector<Type>& args = bc.args;
  const std::string& name = bc.name;
  if (args.size() == 1) {
    if (args[0].kind != TypeKind::kVec) {
      Error(Code::E0207, call.span,
            fmt::format("`{}` of a single {} needs a vector", name, TypeName(args[0])));
      return Type::Error();
    }
    Type out = Type::Float();
    out.range = args[0].range;
    out.from_observable = args[0].from_observable;
    return out;
  }
  Type out = Type::Float();
  bool first = true;
  std::optional<double> folded;
  bool all_const = true;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i].kind == TypeKind::kVec) {
      Diagnostic& d = Error(Code::E0207, ArgSpan(call, receiver, i),
                            fmt::format("Python's `{}` of several values needs scalars, not a {}",
                                        name, TypeName(args[i])));
      d.helps.push_back(fmt::format("use `np.{}imum(...)` for an elementwise result",
                                    name == "min" ? "min" : "max"));
      return Type::Error();
    }
    const Range r = args[i].range;
    if (first) {
      out.range = r;
    } else if (b.op == BuiltinOp::kPyMin) {
      out.range = Range{std::min(out.range.lo, r.lo), std::min(out.range.hi, r.hi)};
    } else {
      out.range = Range{std::max(out.range.lo, r.lo), std::max(out.range.hi, r.hi)};
    }
    if (args[i].constant) {
      folded = first ? *args[i].constant
                     : (b.op == BuiltinOp::kPyMin ? std::min(*folded, *args[i].constant)
                                                  : std::max(*folded, *args[i].constant));
    } else {
      all_const = false;
    }
    first = false;
  }
  if (all_const) out.constant = folded;
  out.from_observable = bc.FromObservable();
  return out;
}

// Python's sum(vector): a scalar
Type Checker::CheckPySum(BuiltinCall& bc) {
  Expr& call = bc.call;
  std::vector<Type>& args = bc.args;
  const Type& x = args[0];
  if (x.kind == TypeKind::kTuple) {
    for (const Type& el : x.elems) {
      if (!el.is_scalar()) {
        Error(Code::E0207, call.span, "`sum` of a list needs numbers");
        return Type::Error();
      }
    }
  } else if (x.kind != TypeKind::kVec) {
    Error(Code::E0207, call.span, fmt::format("`sum` needs a vector, not a {}", TypeName(x)));
    return Type::Error();
  }
  Type out = Type::Float();
  out.from_observable = x.from_observable;
  if (x.kind == TypeKind::kVec)
    out.range = interval::Sanitize(interval::Mul(x.range, Range{1.0 * x.dim, 1.0 * x.dim}));
  return out;
}

// len(vector): an integer constant
Type Checker::CheckLen(BuiltinCall& bc) {
  Expr& call = bc.call;
  std::vector<Type>& args = bc.args;
  const Type& x = args[0];
  if (x.kind == TypeKind::kVec) return Type::Int(x.dim);
  if (x.kind == TypeKind::kTuple) return Type::Int(static_cast<double>(x.elems.size()));
  Error(Code::E0207, call.span, fmt::format("`len` of a {} is not defined", TypeName(x)));
  return Type::Error();
}

// Isaac Gym's helpers: quaternions are vec4 in the task's quaternion order, vectors vec3
Type Checker::CheckIsaacGym(BuiltinCall& bc) {
  const Builtin& b = bc.builtin;
  Expr& call = bc.call;
  std::vector<Type>& args = bc.args;
  const std::string& name = bc.name;
  const auto need = [&](size_t i, int dim, const char* what) {
    const Type& a = args[i];
    const bool ok = dim == 0 ? a.is_scalar() : a.kind == TypeKind::kVec && a.dim == dim;
    if (ok) return true;
    Diagnostic& d = Error(
        Code::E0201, ArgSpan(call, nullptr, i),
        fmt::format("argument {} of `{}` must be {}, not a {}", i + 1, name, what, TypeName(a)));
    d.notes.push_back(fmt::format("signature: {}", b.signature));
    return false;
  };
  const auto vec = [&](int dim, bool unit) {
    Type t = Type::Vec(dim);
    t.unit_norm = unit;
    t.from_observable = bc.FromObservable();
    return t;
  };
  const auto scalar = [&](Range r) {
    Type t = Type::Float();
    t.range = r;
    t.from_observable = bc.FromObservable();
    return t;
  };
  constexpr const char* kQuat = "a quaternion (4 numbers)";
  constexpr const char* kVec3 = "a 3-vector";
  constexpr const char* kScalar = "a scalar";
  switch (b.op) {
    case BuiltinOp::kQuatMul:
      if (!need(0, 4, kQuat) || !need(1, 4, kQuat)) return Type::Error();
      return vec(4, args[0].unit_norm && args[1].unit_norm);
    case BuiltinOp::kQuatConjugate:
      if (!need(0, 4, kQuat)) return Type::Error();
      return vec(4, args[0].unit_norm);
    case BuiltinOp::kQuatApply:
    case BuiltinOp::kQuatRotate:
    case BuiltinOp::kQuatRotateInverse:
      if (!need(0, 4, kQuat) || !need(1, 3, kVec3)) return Type::Error();
      return vec(3, false);
    case BuiltinOp::kTfApply:
      if (!need(0, 4, kQuat) || !need(1, 3, kVec3) || !need(2, 3, kVec3)) return Type::Error();
      return vec(3, false);
    case BuiltinOp::kQuatAxis: {
      if (!need(0, 4, kQuat)) return Type::Error();
      std::optional<double> axis = bc.axis;
      Span where = bc.axis_span;
      if (args.size() > 1) {
        if (bc.has_axis) {
          Error(Code::E0204, call.span, fmt::format("`{}` is given its axis twice", name));
          return Type::Error();
        }
        axis = args[1].kind == TypeKind::kInt ? args[1].constant : std::nullopt;
        where = ArgSpan(call, nullptr, 1);
      } else if (!bc.has_axis) {
        axis = 0;  // upstream's default
      }
      if (!axis || (*axis != 0 && *axis != 1 && *axis != 2)) {
        Error(Code::E0208, where,
              fmt::format("the axis of `{}` must be the constant 0, 1 or 2 (x, y or z)", name));
        return Type::Error();
      }
      Type out = vec(3, false);
      out.range = Range{-1, 1};
      return out;
    }
    case BuiltinOp::kNormalize:
      if (args[0].kind != TypeKind::kVec) return need(0, 3, "a vector"), Type::Error();
      if (args.size() > 1 && !need(1, 0, kScalar)) return Type::Error();
      return vec(args[0].dim, false);
    case BuiltinOp::kQuatUnit:
      if (!need(0, 4, kQuat)) return Type::Error();
      return vec(4, false);
    case BuiltinOp::kTensorClamp:
    case BuiltinOp::kScale:
    case BuiltinOp::kUnscale: {
      Type out = Broadcast(args[0], args[1], call.span, Quote(name));
      if (!out.is_error()) out = Broadcast(out, args[2], call.span, Quote(name));
      if (out.is_error()) return out;
      if (out.kind == TypeKind::kInt) out.kind = TypeKind::kFloat;
      out.range = interval::Full();
      return out;
    }
    case BuiltinOp::kNormalizeAngle: {
      if (args[0].kind == TypeKind::kVec) return vec(args[0].dim, false);
      Type out = scalar(Range{-std::numbers::pi, std::numbers::pi});
      return out;
    }
    case BuiltinOp::kQuatDiffRad:
      if (!need(0, 4, kQuat) || !need(1, 4, kQuat)) return Type::Error();
      return scalar(Range{0, std::numbers::pi});
    case BuiltinOp::kGetEulerXyz: {
      if (!need(0, 4, kQuat)) return Type::Error();
      Type out = Type::Make(TypeKind::kTuple, 0);
      out.elems.assign(3, scalar(Range{0, 2 * std::numbers::pi}));
      return out;
    }
    case BuiltinOp::kQuatFromEulerXyz:
      if (!need(0, 0, kScalar) || !need(1, 0, kScalar) || !need(2, 0, kScalar))
        return Type::Error();
      return vec(4, false);
    case BuiltinOp::kQuatFromAngleAxis:
      if (!need(0, 0, kScalar) || !need(1, 3, kVec3)) return Type::Error();
      return vec(4, false);
    default: break;
  }
  return Type::Error();
}

bool Checker::DimArgument(BuiltinCall& bc, std::optional<double>& dim, Span& where) {
  dim = bc.axis;
  where = bc.axis_span;
  if (bc.args.size() <= 1) return true;
  if (bc.has_axis) {
    Error(Code::E0204, bc.call.span, fmt::format("`{}` is given its dim twice", bc.name));
    return false;
  }
  dim = bc.args[1].kind == TypeKind::kInt ? bc.args[1].constant : std::nullopt;
  where = ArgSpan(bc.call, bc.receiver, 1);
  if (!dim) {
    Error(Code::E0208, where, fmt::format("the dim of `{}` must be an integer constant", bc.name));
    return false;
  }
  return true;
}

// x.unsqueeze(dim) / x.squeeze(dim) as torch computes them on the batched
// tensor: a value read from the observables is (num_envs, ...), a task
// constant (or a literal) has no batch axis.
Type Checker::CheckAxis(BuiltinCall& bc) {
  const Builtin& b = bc.builtin;
  Expr& call = bc.call;
  std::vector<Type>& args = bc.args;
  const std::string& name = bc.name;
  const Type& x = args[0];
  std::optional<double> dim;
  Span where;
  if (!DimArgument(bc, dim, where)) return Type::Error();
  const bool batched = x.from_observable;
  const int rank = (x.kind == TypeKind::kVec   ? 1
                    : x.kind == TypeKind::kMat ? 2
                                               : 0) +
                   (batched ? 1 : 0);  // torch's ndim
  if (b.op == BuiltinOp::kSqueeze) {
    // squeeze() drops every size-1 axis, squeeze(d) axis d if its size is 1: per env, a
    // vec1 becomes a scalar (the batch axis has the batch's size)
    const bool last = !dim || *dim == -1 || *dim == rank - 1;
    if (x.kind == TypeKind::kVec && x.dim == 1 && last) {
      Type out = x.elem_bool ? Type::Bool() : Type::Float();
      out.range = x.range;
      out.from_observable = x.from_observable;
      return out;
    }
    return x;
  }
  if (!dim) {
    Error(Code::E0203, call.span, fmt::format("`{}` needs the dim to insert", name));
    return Type::Error();
  }
  // the new axis's position among rank + 1 axes
  const int at = *dim < 0 ? static_cast<int>(*dim) + rank + 1 : static_cast<int>(*dim);
  if (at < 0 || at > rank) {
    Error(Code::E0208, where,
          fmt::format("dim {} is out of range for `{}` of a tensor with {} dimension{}", *dim,
                      TextOf(call), rank, rank == 1 ? "" : "s"));
    return Type::Error();
  }
  if (batched && at == 0) {
    Diagnostic& d =
        Error(Code::E0309, call.span,
              fmt::format("`{}` adds an axis before the batch of environments", TextOf(call)));
    d.notes.push_back(
        "a reward is written for one environment: the batch is implicit, and cannot be reshaped");
    d.helps.push_back("`unsqueeze(-1)` makes a per-env scalar broadcast against vectors");
    return Type::Error();
  }
  if (at == rank && x.is_scalar()) {  // a scalar as a vec1
    Type out = Type::Vec(1);
    out.elem_bool = x.kind == TypeKind::kBool;
    out.range = x.range;
    out.from_observable = x.from_observable;
    return out;
  }
  if (!batched && at == 0) return x;  // a constant: the axis the batch broadcasts along
  if (at == rank && x.kind == TypeKind::kVec && x.dim == 1) {
    // `s.unsqueeze(-1).unsqueeze(-1)`: (num_envs, 1, 1), one number per env that scales a
    // matrix's every component
    Type out = Type::Mat(1, 1);
    out.elem_bool = x.elem_bool;
    out.range = x.range;
    out.from_observable = x.from_observable;
    return out;
  }
  Diagnostic& d =
      Error(Code::E0201, call.span,
            x.kind == TypeKind::kMat
                ? fmt::format("`{}` gives a {} a third axis, which a reward cannot hold",
                              TextOf(call), TypeName(x))
                : fmt::format("`{}` makes a {} a matrix, which is not supported", TextOf(call),
                              TypeName(x)));
  d.notes.push_back(
      x.kind == TypeKind::kMat
          ? "per environment a value is a scalar, a vector or a matrix, never three axes"
          : "`unsqueeze` and `[:, None]` add an axis only to a per-env scalar (to scale a vector "
            "or matrix); a reward's matrices are the task's matrix observables and what "
            "`stack` builds");
  return Type::Error();
}

// stack([...], dim) / cat([...], dim) as numpy computes them on one env's
// values, or torch on the batched tensors (an observable's value is
// (num_envs, ...)): the axis that would join or stack along the batch is E0309.
// call.gather records where each component of the result comes from among the
// elements' components, in order.
Type Checker::CheckStack(BuiltinCall& bc) {
  const Builtin& b = bc.builtin;
  Expr& call = bc.call;
  std::vector<Type>& args = bc.args;
  const std::string& name = bc.name;
  call.gather.clear();
  const Type& list = args[0];
  if (list.kind != TypeKind::kTuple || list.elems.empty()) {
    Error(Code::E0207, ArgSpan(call, bc.receiver, 0),
          fmt::format("`{}` takes a list of values, as in `{}`", name, b.signature));
    return Type::Error();
  }
  std::optional<double> dim;
  Span where;
  if (!DimArgument(bc, dim, where)) return Type::Error();
  if (!dim && !bc.has_axis && args.size() == 1) dim = 0;  // numpy's and torch's default
  if (!dim || std::isnan(*dim)) {
    Error(Code::E0208, where, fmt::format("the dim of `{}` must be an integer constant", name));
    return Type::Error();
  }
  // every element a scalar or a vector; stack wants one shape
  const Type& first = list.elems[0];
  bool all_bool = true, from_observable = false;
  int total = 0;
  for (size_t i = 0; i < list.elems.size(); ++i) {
    const Type& el = list.elems[i];
    if (el.is_error()) return el;
    const Span at = call.args.size() > 1 && call.args[1]->kind != ExprKind::kName &&
                            i < call.args[1]->args.size()
                        ? call.args[1]->args[i]->span
                        : call.span;
    if (!el.is_numeric()) {
      Error(Code::E0207, at,
            fmt::format("`{}` joins scalars and vectors, not a {}", name, TypeName(el)));
      return Type::Error();
    }
    if (b.op == BuiltinOp::kStack &&
        (el.width() != first.width() ||
         (el.kind == TypeKind::kVec) != (first.kind == TypeKind::kVec))) {
      Error(Code::E0201, at,
            fmt::format("`{}` needs values of one shape: a {} and a {}", name, TypeName(first),
                        TypeName(el)));
      return Type::Error();
    }
    all_bool =
        all_bool && (el.kind == TypeKind::kBool || (el.kind == TypeKind::kVec && el.elem_bool));
    from_observable = from_observable || el.from_observable;
    total += el.width();
  }
  const bool batched = b.library == Library::kTorch || torch_style_;
  const int per_env_rank = first.kind == TypeKind::kVec ? 1 : 0;
  const int rank = per_env_rank + (batched ? 1 : 0);  // of each element
  const bool stack = b.op == BuiltinOp::kStack;
  const int axes = stack ? rank + 1 : rank;  // the result's dims the axis may name
  const double at = *dim < 0 ? *dim + axes : *dim;
  if (!(at >= 0 && at < axes) || (!stack && rank == 0)) {
    if (!stack && rank == 0) {
      Diagnostic& d = Error(Code::E0201, call.span,
                            fmt::format("`{}` of scalars: zero-dimensional values cannot be "
                                        "concatenated",
                                        name));
      d.helps.push_back(fmt::format("`{}.stack([...])` makes a vector of them",
                                    b.library == Library::kTorch ? "torch" : "np"));
    } else {
      Error(Code::E0208, where,
            fmt::format("dim {} is out of range for `{}` of {}", *dim, name,
                        per_env_rank ? "vectors" : "scalars"));
    }
    return Type::Error();
  }
  if (batched && at == 0) {
    Diagnostic& d =
        Error(Code::E0309,
              where.begin == call.span.begin && where.end == call.span.end ? call.span : where,
              fmt::format("`{}` with dim={} {} the batch of environments", name, *dim,
                          stack ? "stacks along" : "concatenates"));
    d.notes.push_back(
        rank == 1 && !stack
            ? "in batched torch code a per-env scalar is a (num_envs,) tensor: its one axis is "
              "the batch"
            : "in batched torch code an observable's value is (num_envs, ...): axis 0 is the "
              "batch");
    d.helps.push_back(
        stack       ? fmt::format("`{}([...], dim=-1)` makes a vector of per-env values", name)
        : rank == 1 ? fmt::format("`torch.stack([...], dim=-1)` makes a "
                                  "vector of per-env scalars")
                    : fmt::format("`{}([...], dim=-1)` joins the vectors", name));
    return Type::Error();
  }
  const int p = static_cast<int>(at) - (batched ? 1 : 0);  // the per-env axis
  const int k = static_cast<int>(list.elems.size());
  const long size = stack ? static_cast<long>(k) * (per_env_rank ? first.dim : 1) : total;
  if (size > kMaxVectorLength) {
    Error(Code::E0207, call.span,
          fmt::format("`{}` would make {} numbers per environment (at most {}, as many as an "
                      "observable may have)",
                      name, size, kMaxVectorLength));
    return Type::Error();
  }
  Type out;
  if (!stack) {  // vectors end to end
    for (int c = 0; c < total; ++c) call.gather.push_back(c);
    out = Type::Vec(total);
  } else if (per_env_rank == 0) {  // scalars side by side
    for (int c = 0; c < k; ++c) call.gather.push_back(c);
    out = Type::Vec(k);
  } else {
    const int n = first.dim;
    if (p == 0) {  // element i is row i
      for (int c = 0; c < k * n; ++c) call.gather.push_back(c);
      out = Type::Mat(k, n);
    } else {  // element i is column i
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < k; ++i) call.gather.push_back(i * n + j);
      }
      out = Type::Mat(n, k);
    }
  }
  out.elem_bool = all_bool;
  out.from_observable = from_observable;
  bool first_range = true;
  for (const Type& el : list.elems) {
    out.range = first_range ? el.range : interval::Union(out.range, el.range);
    first_range = false;
  }
  return out;
}

// np.pi(...): a constant is not a function
Type Checker::CheckConstantCall(BuiltinCall& bc) {
  Expr& call = bc.call;
  const std::string& name = bc.name;
  Error(Code::E0207, call.span, fmt::format("`{}` is a constant, not a function", name));
  return Type::Error();
}

Range Checker::UnaryRange(BuiltinOp op, Range r) {
  switch (op) {
    case BuiltinOp::kAbs: return interval::Abs(r);
    case BuiltinOp::kSquare: return interval::Mul(interval::Abs(r), interval::Abs(r));
    case BuiltinOp::kSqrt:
      return r.lo >= 0 ? interval::Monotone(r, [](double x) { return std::sqrt(x); })
                       : Range{0, kInf};
    case BuiltinOp::kExp: return interval::Monotone(r, [](double x) { return std::exp(x); });
    case BuiltinOp::kTanh: return interval::Monotone(r, [](double x) { return std::tanh(x); });
    case BuiltinOp::kSigmoid:
      return interval::Monotone(r, [](double x) { return 1 / (1 + std::exp(-x)); });
    case BuiltinOp::kArctan: return interval::Monotone(r, [](double x) { return std::atan(x); });
    case BuiltinOp::kSin:
    case BuiltinOp::kCos: return Range{-1, 1};
    case BuiltinOp::kSign: return Range{-1, 1};
    case BuiltinOp::kRelu: return Range{std::max(0.0, r.lo), std::max(0.0, r.hi)};
    case BuiltinOp::kNegative: return interval::Neg(r);
    case BuiltinOp::kFloat: return r;
    case BuiltinOp::kCosh: return Range{1, kInf};
    default: return interval::Full();
  }
}

const Expr* Checker::ArgExpr(const Expr& call, const Type* receiver, size_t i) {
  if (receiver) {
    if (i == 0) return call.args[0]->args[0].get();
    return call.args[i].get();
  }
  return call.args[i + 1].get();
}

Span Checker::ArgSpan(const Expr& call, const Type* receiver, size_t i) {
  const Expr* e = ArgExpr(call, receiver, i);
  return e ? e->span : call.span;
}

}  // namespace rewardc::compiler::check_internal
