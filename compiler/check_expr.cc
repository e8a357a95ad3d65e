// Checking expressions: names and literals, attributes, calls, unary and
// binary operators with numpy's broadcasting, comparisons and subscripts.
#include "compiler/check_internal.h"

#include "compiler/components.h"
#include "compiler/slice.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "compiler/fold.h"

namespace rewardc::compiler::check_internal {

Type Checker::CheckExpr(Expr& e, State& st, bool as_callee) {
  if (OverBudget(e.span)) return e.type = Type::Error();
  e.type = CheckExprInner(e, st, as_callee);
  return e.type;
}

bool Checker::OverBudget(Span at) {
  if (over_budget_) return true;
  if (++checked_expressions_ <= kMaxCheckedExpressions) return false;
  over_budget_ = true;
  Diagnostic& d = Error(Code::E0306, unrolling_.empty() ? at : unrolling_.front(),
                        fmt::format("unrolled, the reward has more than {} expressions to check",
                                    kMaxCheckedExpressions));
  d.notes.push_back(
      "loops are unrolled and helpers checked once per call, so nested loops multiply");
  return true;
}

Type Checker::CheckExprInner(Expr& e, State& st, bool as_callee) {
  switch (e.kind) {
    case ExprKind::kNumber: return e.is_int ? Type::Int(e.number) : Type::Constant(e.number);
    case ExprKind::kBool: {
      Type t = Type::Bool();
      t.constant = e.number;
      t.range = Range{e.number, e.number};
      return t;
    }
    case ExprKind::kNone: return Type::Make(TypeKind::kNone, 0);
    case ExprKind::kString: return Type::Make(TypeKind::kString, 0);
    case ExprKind::kEllipsis: return Type::Make(TypeKind::kEllipsis, 0);
    case ExprKind::kName: return ReadName(e, st, as_callee);
    case ExprKind::kAttribute: return CheckAttribute(e, st);
    case ExprKind::kCall: return CheckCall(e, st);
    case ExprKind::kSubscript: return CheckSubscript(e, st);
    case ExprKind::kSlice:
      Error(Code::E0207, e.span, "a slice can only appear inside `[...]`");
      return Type::Error();
    case ExprKind::kUnary: return CheckUnary(e, st);
    case ExprKind::kBinary: {
      const Type a = CheckExpr(*e.args[0], st);
      const Type b = CheckExpr(*e.args[1], st);
      if (e.op == Op::kMul && (a.is_error() || b.is_error())) {
        // `0.0 * term` is worth a word even when `term` itself is in error
        const Expr* zero =
            e.args[0]->kind == ExprKind::kNumber && e.args[0]->number == 0   ? e.args[0].get()
            : e.args[1]->kind == ExprKind::kNumber && e.args[1]->number == 0 ? e.args[1].get()
                                                                             : nullptr;
        if (zero != nullptr) {
          const Expr& other = zero == e.args[0].get() ? *e.args[1] : *e.args[0];
          Warn(Code::W0203, e.span, fmt::format("`{}` is multiplied by zero", TextOf(other)))
              .notes.push_back("the term contributes nothing to the reward");
        }
      }
      return BinaryType(e.op, a, b, *e.args[0], *e.args[1], e.span, &e);
    }
    case ExprKind::kCompare: return CheckCompare(e, st);
    case ExprKind::kAnd:
    case ExprKind::kOr: {
      Type out;
      bool all_bool = true;
      bool error = false;
      for (ExprPtr& a : e.args) {
        const Type t = CheckExpr(*a, st);
        if (t.is_error()) {
          error = true;
          continue;
        }
        RequireScalarCondition(
            t, *a, e.kind == ExprKind::kAnd ? "an operand of `and`" : "an operand of `or`");
        if (!t.is_scalar()) error = true;
        all_bool = all_bool && t.kind == TypeKind::kBool;
      }
      if (error) return Type::Error();
      out = all_bool ? Type::Bool() : Type::Float();
      out.from_observable = true;
      return out;
    }
    case ExprKind::kNot: {
      const Type t = CheckExpr(*e.args[0], st);
      if (t.is_error()) return t;
      RequireScalarCondition(t, *e.args[0], "the operand of `not`");
      if (!t.is_scalar()) return Type::Error();
      Type out = Type::Bool();
      if (t.constant) out.constant = *t.constant == 0 ? 1 : 0;
      out.from_observable = t.from_observable;
      return out;
    }
    case ExprKind::kIfExp: {
      const Type c = CheckExpr(*e.args[0], st);
      RequireScalarCondition(c, *e.args[0], "the condition of `... if ... else ...`");
      const Type a = CheckExpr(*e.args[1], st);
      const Type b = CheckExpr(*e.args[2], st);
      if (c.is_error() || a.is_error() || b.is_error()) return Type::Error();
      if (!a.is_array() || !b.is_array()) {
        return a.kind == b.kind
                   ? a
                   : (Error(Code::E0207, e.span, "the two branches have different kinds"),
                      Type::Error());
      }
      Type out = Broadcast(a, b, e.span, "the branches of `... if ... else ...`");
      if (out.is_error()) return out;
      out.kind =
          (a.kind == TypeKind::kBool && b.kind == TypeKind::kBool) ? TypeKind::kBool : out.kind;
      if (out.kind == TypeKind::kInt) out.kind = TypeKind::kFloat;
      out.range = interval::Union(a.range, b.range);
      out.constant = std::nullopt;
      if (c.constant) out = *c.constant != 0 ? a : b;
      out.from_observable = a.from_observable || b.from_observable || c.from_observable;
      return out;
    }
    case ExprKind::kTuple:
    case ExprKind::kList: {
      Type t = Type::Make(TypeKind::kTuple, 0);
      for (ExprPtr& a : e.args) t.elems.push_back(CheckExpr(*a, st));
      return t;
    }
    case ExprKind::kDict: {
      for (size_t i = 0; i + 1 < e.args.size(); i += 2) {
        const Type k = CheckExpr(*e.args[i], st);
        const Type v = CheckExpr(*e.args[i + 1], st);
        if (!k.is_error() && k.kind != TypeKind::kString) {
          Error(Code::E0207, e.args[i]->span, "component names must be strings");
        }
        if (e.args[i]->kind == ExprKind::kString) CheckComponentName(*e.args[i]);
        if (!v.is_error() && !v.is_scalar()) {
          Error(Code::E0205, e.args[i + 1]->span,
                fmt::format("component {} must be a scalar, but it is a {}",
                            e.args[i]->kind == ExprKind::kString ? QuotedName(e.args[i]->text)
                                                                 : Quote(TextOf(*e.args[i])),
                            TypeName(v)));
        }
      }
      return Type::Make(TypeKind::kDict, 0);
    }
    case ExprKind::kLambda:
      Error(Code::E0302, e.span, "`lambda` is not part of the language");
      return Type::Error();
    case ExprKind::kComprehension: {
      Diagnostic& d = Error(Code::E0303, e.span, "comprehensions are not part of the language");
      d.helps.push_back(
          "use vector operations such as `np.sum(np.abs(x))`, or a `for i in range(N)` loop");
      return Type::Error();
    }
    case ExprKind::kUnsupported:
      Error(Code::E0305, e.span, fmt::format("{} is not part of the language", Quote(e.text)));
      return Type::Error();
    case ExprKind::kError: return Type::Error();
  }
  return Type::Error();
}

Type Checker::CheckAttribute(Expr& e, State& st) {
  Expr& base = *e.args[0];
  if (base.kind == ExprKind::kName && base.text == "self" && !st.vars.count("self")) {
    Diagnostic& d = Error(Code::E0103, e.span,
                          fmt::format("`self.{}` is not available in a reward function", e.text));
    if (const tasks::Observable* o = task_.FindObservable(e.text)) {
      d.helps.push_back(fmt::format(
          "`{}` is an observable: add it to the parameters and write `{}`", o->name, o->name));
      NoteObservableRead(o->name);
      return ObservableType(*o);  // go on with the observable's type: one mistake, one message
    }
    d.notes.push_back("a reward is a plain function of the task's observables");
    NoteObservables(d);
    return Type::Error();
  }
  const Type b = CheckExpr(base, st);
  if (b.is_error()) return b;
  if (b.kind == TypeKind::kModule) {
    Library m;
    const std::string root = b.name.substr(0, b.name.find('.'));
    ModuleFromName(root, &m);
    const std::string prefix =
        b.name.size() > root.size() ? b.name.substr(root.size() + 1) + "." : "";
    const std::string full = prefix + e.text;
    if (IsSubmodule(m, full)) {
      Type t = Type::Make(TypeKind::kModule, 0);
      t.name = root + "." + full;
      return t;
    }
    if (const Builtin* f = FindBuiltin(m, full)) return BuiltinType(f);
    // the whole dotted chain, as written, names the mistake best
    const Expr* outer = &e;
    for (const Expr* link = outer_attribute_; link && link->kind == ExprKind::kAttribute;
         link = link->args[0].get()) {
      if (link == &e) {
        outer = outer_attribute_;
        break;
      }
    }
    Diagnostic& d = Error(Code::E0102, outer->span,
                          fmt::format("`{}` is not a function of `{}`", TextOf(*outer), root));
    if (sink_.Dropped(d)) return Type::Error();  // reported before (an unrolled loop's body)
    std::vector<std::string> names;
    for (const std::string& n : BuiltinNames(m)) {
      if (prefix.empty() || n.rfind(prefix, 0) == 0) names.push_back(n);
    }
    // `torch.normtorch.norm`: the last name alone is often the intended function
    std::vector<std::string> close;
    if (outer != &e && outer->kind == ExprKind::kAttribute && FindBuiltin(m, outer->text)) {
      close.push_back(outer->text);
    }
    for (const std::string& c : Suggest(full, names)) {
      if (std::find(close.begin(), close.end(), c) == close.end()) close.push_back(c);
    }
    const std::string alias = TextOf(base).substr(0, TextOf(base).find('.'));
    if (!close.empty()) {
      std::string s;
      for (size_t i = 0; i < close.size() && i < 3; ++i) {
        s += (i == 0                                       ? ""
              : i + 1 == std::min<size_t>(close.size(), 3) ? " or "
                                                           : ", ") +
             Quote(alias + "." + close[i]);
      }
      d.helps.push_back("did you mean " + s + "?");
    }
    d.notes.push_back("`rewardc builtins` lists every function a reward can call");
    return Type::Error();
  }
  if (b.is_array()) {
    if (const Builtin* f = FindBuiltin(Library::kMethod, e.text)) {
      Type t = Type::Make(TypeKind::kBuiltin, 0);
      t.builtin = f;
      t.elems.push_back(b);  // the receiver
      return t;
    }
    if (e.text == "T" && b.kind == TypeKind::kMat) {
      Error(Code::E0207, e.span,
            fmt::format("`{}` transposes a {}, which the language does not do yet", TextOf(e),
                        TypeName(b)))
          .helps.push_back("index the rows or columns it needs (`m[:, j]` is column j)");
      return Type::Error();
    }
    if (e.text == "T" || e.text == "real") return b;
    if (e.text == "device") {
      // `device=x.device`: where a tensor lives says nothing about its values
      // (every value here is a float64 of the host), so it is read and ignored
      Type t = Type::Make(TypeKind::kString, 0);
      t.name = "device";
      return t;
    }
    Diagnostic& d = Error(Code::E0102, e.span,
                          fmt::format("a {} has no method or attribute `{}`", TypeName(b), e.text));
    AddSuggestions(d, e.text, BuiltinNames(Library::kMethod), "");
    return Type::Error();
  }
  Error(Code::E0207, e.span, fmt::format("a {} has no attribute `{}`", TypeName(b), e.text));
  return Type::Error();
}

// Torch calls that reshape or multiply the whole batch of environments: one
// error for the call (its arguments are not checked: their reshapes are the
// same construct), or false when the call is not one of them.
bool Checker::BatchOperation(const Expr& call) {
  const Expr& callee = *call.args[0];
  if (callee.kind != ExprKind::kAttribute) return false;
  static const std::set<std::string> kReshapes = {"view",    "reshape",   "expand", "repeat",
                                                  "permute", "transpose", "view_as"};
  const Expr& base = *callee.args[0];
  const bool torch_call = base.kind == ExprKind::kName && aliases_.count(base.text) &&
                          aliases_.at(base.text).module == Library::kTorch &&
                          aliases_.at(base.text).prefix.empty();
  const bool product = torch_call && (callee.text == "bmm" || callee.text == "matmul");
  if (!product && (torch_call || !kReshapes.count(callee.text))) return false;
  // numpy's per-env `v.reshape(-1)` and `v.transpose()` reshape nothing but the vector
  if (!product && !TorchCode() && (callee.text == "reshape" || callee.text == "transpose"))
    return false;
  // `torch.bmm(a.view(n, 1, 3), ...)`: the reshape names the construct best
  const Expr* reshape = nullptr;
  for (size_t i = 1; product && i < call.args.size() && !reshape; ++i) {
    const Expr& a = *call.args[i];
    if (a.kind == ExprKind::kCall && a.args[0]->kind == ExprKind::kAttribute &&
        kReshapes.count(a.args[0]->text))
      reshape = &a;
  }
  // `view(num_envs, 1, 3)` of `axis1`: the method first, as a reader searches for it
  auto method_of = [this](const Expr& c) {
    const std::string whole = TextOf(c);
    const std::string receiver = TextOf(*c.args[0]->args[0]);
    return fmt::format("`{}` of `{}`", whole.substr(std::min(whole.size(), receiver.size() + 1)),
                       receiver);
  };
  std::string message =
      !product  ? fmt::format("{} reshapes the batch of environments", method_of(call))
      : reshape ? fmt::format("{} reshapes the batch of environments into matrices for `torch.{}`",
                              method_of(*reshape), callee.text)
                : fmt::format("`torch.{}` multiplies matrices across the batch of environments",
                              callee.text);
  Diagnostic& d = Error(Code::E0309, call.span, message);
  d.notes.push_back(
      "a reward is written for one environment: the batch is implicit, and cannot be reshaped");
  if (product) {
    d.helps.push_back(
        "`torch.bmm(a.view(n, 1, 3), b.view(n, 3, 1))` of two vectors is their dot product: "
        "write `torch.sum(a * b, dim=-1)`");
  } else {
    d.helps.push_back("use the per-environment value as it is");
  }
  return true;
}

Type Checker::CheckCall(Expr& e, State& st) {
  Expr& callee = *e.args[0];
  if (BatchOperation(e)) return Type::Error();
  // an attribute chain: remember the outermost link for messages about the chain
  const Expr* saved = outer_attribute_;
  outer_attribute_ = callee.kind == ExprKind::kAttribute ? &callee : nullptr;
  const Type f = CheckExpr(callee, st, /*as_callee=*/true);
  outer_attribute_ = saved;
  std::vector<Type> args;
  bool error = f.is_error();
  for (size_t i = 1; i < e.args.size(); ++i) {
    args.push_back(CheckExpr(*e.args[i], st));
    error = error || args.back().is_error();
  }
  for (ExprPtr& k : e.kwargs) {
    const Type t = CheckExpr(*k, st);
    error = error || t.is_error();
  }
  if (f.is_error()) return f;
  if (f.kind == TypeKind::kFunction) {
    if (error) return Type::Error();
    return CallUser(*f.function, e, args);
  }
  if (f.kind != TypeKind::kBuiltin) {
    Error(Code::E0207, callee.span,
          fmt::format("`{}` is a {}, not a function", TextOf(callee), TypeName(f)));
    return Type::Error();
  }
  if (error) return Type::Error();
  const Type* receiver = f.elems.empty() ? nullptr : &f.elems[0];
  if (f.builtin->library == Library::kTorch) torch_style_ = true;
  return CheckBuiltin(*f.builtin, receiver, e, args);
}

Type Checker::CheckUnary(Expr& e, State& st) {
  const Type t = CheckExpr(*e.args[0], st);
  if (t.is_error()) return t;
  if (e.op == Op::kInvert) {
    if (t.kind == TypeKind::kBool || (!t.is_scalar() && t.is_array() && t.elem_bool)) return t;
    Error(Code::E0207, e.span,
          fmt::format("`~` applies to truth values, not to a {}", TypeName(t)));
    return Type::Error();
  }
  if (!t.is_array()) {
    Error(Code::E0207, e.span, fmt::format("cannot negate a {}", TypeName(t)));
    return Type::Error();
  }
  Type out = t;
  if (out.kind == TypeKind::kBool) out = Type::Float(), out.from_observable = t.from_observable;
  out.elem_bool = false;
  out.unit_norm = false;
  out.indices.clear();
  if (e.op == Op::kNeg) {
    out.range = interval::Neg(t.range);
    if (t.constant) out.constant = -*t.constant;
  } else {
    out.range = t.range;
    out.constant = t.constant;
  }
  return out;
}

Type Checker::Broadcast(const Type& a, const Type& b, Span span, const std::string& what) {
  if (a.kind == TypeKind::kMat || b.kind == TypeKind::kMat) {
    // a matrix with a scalar, a vec1, a matrix of its shape, or a vector as long as its rows
    // (numpy and torch broadcast the vector along the rows)
    // a 1x1 matrix (`s.unsqueeze(-1).unsqueeze(-1)`) broadcasts like a scalar
    auto one = [](const Type& t) { return t.kind == TypeKind::kMat && t.rows == 1 && t.dim == 1; };
    const bool a_first = a.kind == TypeKind::kMat && !(one(a) && b.kind == TypeKind::kMat);
    const Type& m = a_first ? a : b;
    const Type& o = a_first ? b : a;
    const bool fits =
        o.is_scalar() || (o.kind == TypeKind::kVec && (o.dim == 1 || o.dim == m.dim)) ||
        (o.kind == TypeKind::kMat && ((o.rows == m.rows && o.dim == m.dim) || one(o)));
    if (!fits) {
      Diagnostic& d =
          Error(Code::E0201, span,
                fmt::format("{}: a {} and a {} do not broadcast", what, TypeName(a), TypeName(b)));
      if (o.kind == TypeKind::kVec)
        d.notes.push_back(fmt::format(
            "a vector combines with each row of a matrix, so its length must be {}", m.dim));
      return Type::Error();
    }
    Type out = Type::Mat(m.rows, m.dim);
    out.from_observable = a.from_observable || b.from_observable;
    return out;
  }
  // numpy's broadcasting: a vec1 (torch's `x.unsqueeze(-1)`) stretches to the other length
  if (a.kind == TypeKind::kVec && b.kind == TypeKind::kVec && a.dim != b.dim && a.dim != 1 &&
      b.dim != 1) {
    Error(Code::E0201, span,
          fmt::format("{}: a {} and a {} have different lengths", what, TypeName(a), TypeName(b)));
    return Type::Error();
  }
  const int a_dim = a.kind == TypeKind::kVec ? a.dim : 0;
  const int b_dim = b.kind == TypeKind::kVec ? b.dim : 0;
  Type out = a_dim + b_dim > 0 ? Type::Vec(std::max(a_dim, b_dim)) : Type::Float();
  if (a.kind == TypeKind::kInt && b.kind == TypeKind::kInt) out = Type::Make(TypeKind::kInt, 0);
  out.from_observable = a.from_observable || b.from_observable;
  return out;
}

void Checker::WarnBatchBroadcast(const Type& a, const Type& b, const Expr& lhs, const Expr& rhs,
                                 Span span, const char* sym) {
  const bool a_scalar = a.is_scalar() && a.from_observable;
  const bool b_scalar = b.is_scalar() && b.from_observable;
  if (a_scalar == b_scalar) return;
  const Type& v = a_scalar ? b : a;
  const bool wide = (v.kind == TypeKind::kVec && v.dim > 1) || v.kind == TypeKind::kMat;
  if (!wide || !TorchCode()) return;
  const Expr& s = a_scalar ? lhs : rhs;
  const Expr& other = a_scalar ? rhs : lhs;
  auto shape = [](const Type& t) {
    const std::string batch = t.from_observable ? "num_envs, " : "";
    if (t.kind == TypeKind::kMat) return fmt::format("({}{}, {})", batch, t.rows, t.dim);
    return t.from_observable ? fmt::format("(num_envs, {})", t.dim) : fmt::format("({},)", t.dim);
  };
  // an operand as written in a product: parenthesised unless it binds tighter
  auto operand = [this](const Expr& x) {
    const bool simple = x.kind == ExprKind::kName || x.kind == ExprKind::kSubscript ||
                        x.kind == ExprKind::kCall || x.kind == ExprKind::kAttribute ||
                        x.kind == ExprKind::kNumber;
    return simple ? TextOf(x) : "(" + TextOf(x) + ")";
  };
  const std::string s_text = TextOf(s);
  const std::string fixed = operand(s);
  const std::string other_text = operand(other);
  Diagnostic& d =
      Warn(Code::W0207, span,
           fmt::format("`{}` is a (num_envs,) tensor in torch code and `{}` a {}: torch does not "
                       "combine them per environment",
                       s_text, TextOf(other), shape(v)));
  d.notes.push_back(
      "torch aligns shapes from the last axis: this raises a shape error, or, with as many "
      "environments as components, scales along the wrong axis; rewardc computes it per "
      "environment");
  const std::string col = fixed + ".unsqueeze(-1)";
  const std::string idx = fixed + "[:, None]";
  d.helps.push_back(a_scalar ? fmt::format("write `{} {} {}` or `{} {} {}`", col, sym, other_text,
                                           idx, sym, other_text)
                             : fmt::format("write `{} {} {}` or `{} {} {}`", other_text, sym, col,
                                           other_text, sym, idx));
  if (v.kind == TypeKind::kMat)
    d.helps.back() = fmt::format(
        "write `{}.unsqueeze(-1).unsqueeze(-1)` for a scalar per "
        "environment that scales a matrix",
        fixed);
}

Type Checker::BinaryType(Op op, const Type& a, const Type& b, const Expr& lhs, const Expr& rhs,
                         Span span, const Expr* whole) {
  if (a.is_error() || b.is_error()) return Type::Error();
  const char* sym = OpText(op);
  if (op == Op::kLShift || op == Op::kRShift) {
    Error(Code::E0305, span, fmt::format("`{}` is not part of the language", sym));
    return Type::Error();
  }
  if (!a.is_array() || !b.is_array()) {
    Diagnostic& d =
        Error(Code::E0207, span,
              fmt::format("`{}` cannot combine a {} and a {}", sym, TypeName(a), TypeName(b)));
    if (a.kind == TypeKind::kTuple || b.kind == TypeKind::kTuple) {
      d.helps.push_back("write a vector as `np.array([...])`");
    }
    return Type::Error();
  }
  if (op == Op::kBitAnd || op == Op::kBitOr || op == Op::kBitXor) {
    const bool abool = a.kind == TypeKind::kBool || (!a.is_scalar() && a.elem_bool);
    const bool bbool = b.kind == TypeKind::kBool || (!b.is_scalar() && b.elem_bool);
    if (!abool || !bbool) {
      Error(Code::E0207, span,
            fmt::format("`{}` applies to truth values (comparisons), not to a {} and a {}", sym,
                        TypeName(a), TypeName(b)));
      return Type::Error();
    }
    Type out = Broadcast(a, b, span, fmt::format("`{}`", sym));
    if (out.is_error()) return out;
    if (out.kind == TypeKind::kVec || out.kind == TypeKind::kMat)
      out.elem_bool = true;
    else
      out.kind = TypeKind::kBool;
    out.range = Range{0, 1};
    return out;
  }
  if (op == Op::kMatMul) {
    if (a.kind == TypeKind::kVec && b.kind == TypeKind::kVec && a.dim == b.dim) {
      Type out = Type::Float();
      out.from_observable = a.from_observable || b.from_observable;
      return out;
    }
    Error(Code::E0201, span,
          fmt::format("`@` needs two vectors of equal length, not a {} and a {}", TypeName(a),
                      TypeName(b)));
    return Type::Error();
  }
  Type out = Broadcast(a, b, span, fmt::format("`{}`", sym));
  if (out.is_error()) return out;
  WarnBatchBroadcast(a, b, lhs, rhs, span, sym);
  // constant folding and value ranges
  if (a.constant && b.constant && a.is_scalar() && b.is_scalar()) {
    const double v = FoldBinary(op, *a.constant, *b.constant);
    const bool int_result = a.kind != TypeKind::kFloat && b.kind != TypeKind::kFloat &&
                            op != Op::kDiv && !(op == Op::kPow && *b.constant < 0) &&
                            a.kind == TypeKind::kInt && b.kind == TypeKind::kInt;
    out = int_result ? Type::Int(v) : Type::Constant(v);
    if (!std::isfinite(v) && op != Op::kPow &&
        (op == Op::kDiv || op == Op::kFloorDiv || op == Op::kMod) && *b.constant == 0) {
      Warn(Code::W0205, rhs.span, "division by zero");
    }
    return out;
  }
  if (out.kind == TypeKind::kInt) out.kind = TypeKind::kFloat;
  switch (op) {
    case Op::kAdd: out.range = interval::Add(a.range, b.range); break;
    case Op::kSub: out.range = interval::Add(a.range, interval::Neg(b.range)); break;
    case Op::kMul: out.range = interval::Mul(a.range, b.range); break;
    case Op::kDiv: out.range = interval::Div(a.range, b.range); break;
    case Op::kPow:
      if (b.constant && std::floor(*b.constant) == *b.constant && std::fmod(*b.constant, 2) == 0 &&
          *b.constant > 0) {
        out.range = Range{0, kInf};
        if (a.range.lo > 0 || a.range.hi < 0) out.range.lo = 0;  // still >= 0
      } else if (a.range.lo >= 0) {
        out.range = Range{0, kInf};
      }
      break;
    default: break;
  }
  // lint
  if (whole != nullptr && (op == Op::kSub || op == Op::kDiv) && SameExpr(&lhs, &rhs) &&
      a.from_observable) {
    Warn(Code::W0201, span,
         fmt::format("`{}` is always {}", TextOf(*whole), op == Op::kSub ? "zero" : "one"))
        .notes.push_back(
            "both operands are the same expression; one of them is probably the wrong variable");
    out.constant = op == Op::kSub ? 0 : 1;
    out.range = Range{*out.constant, *out.constant};
  }
  if (op == Op::kMul && whole != nullptr) {
    const bool zero_a = a.constant && *a.constant == 0 && b.from_observable;
    const bool zero_b = b.constant && *b.constant == 0 && a.from_observable;
    if (zero_a || zero_b) {
      Warn(Code::W0203, span, fmt::format("`{}` is multiplied by zero", TextOf(zero_a ? rhs : lhs)))
          .notes.push_back("the term contributes nothing to the reward");
      out.constant = 0;
      out.range = Range{0, 0};
    }
  }
  if ((op == Op::kDiv || op == Op::kFloorDiv || op == Op::kMod) && MayBeZeroNonneg(b)) {
    Warn(Code::W0205, rhs.span,
         fmt::format("`{}` can be zero, and the division then gives inf or NaN", TextOf(rhs)))
        .helps.push_back(fmt::format("add a small epsilon: `({} + 1e-6)`", TextOf(rhs)));
  }
  return out;
}

Type Checker::CheckCompare(Expr& e, State& st) {
  std::vector<Type> ts;
  bool error = false;
  for (ExprPtr& a : e.args) {
    ts.push_back(CheckExpr(*a, st));
    error = error || ts.back().is_error();
  }
  if (error) return Type::Error();
  Type out = Type::Bool();
  std::optional<bool> all_known = true;
  for (size_t i = 0; i < e.ops.size(); ++i) {
    const Op op = e.ops[i];
    const Type& a = ts[i];
    const Type& b = ts[i + 1];
    if (op == Op::kIn || op == Op::kNotIn || op == Op::kIs || op == Op::kIsNot) {
      Error(Code::E0305, Join(e.args[i]->span, e.args[i + 1]->span),
            fmt::format("`{}` is not part of the language", OpText(op)));
      return Type::Error();
    }
    if (!a.is_array() || !b.is_array()) {
      Error(Code::E0207, Join(e.args[i]->span, e.args[i + 1]->span),
            fmt::format("cannot compare a {} and a {}", TypeName(a), TypeName(b)));
      return Type::Error();
    }
    Type pair = Broadcast(a, b, e.span, fmt::format("`{}`", OpText(op)));
    if (pair.is_error()) return pair;
    if (pair.kind == TypeKind::kVec || pair.kind == TypeKind::kMat) {
      if (e.ops.size() > 1) {
        Error(Code::E0209, e.span,
              "a chained comparison needs scalars; compare vectors one pair at a time");
        return Type::Error();
      }
      out = pair.kind == TypeKind::kMat ? Type::Mat(pair.rows, pair.dim) : Type::Vec(pair.dim);
      out.elem_bool = true;
    }
    // decided at compile time?
    std::optional<bool> known;
    const Range ra = a.range;
    const Range rb = b.range;
    switch (op) {
      case Op::kLt:
        if (ra.hi < rb.lo)
          known = true;
        else if (ra.lo >= rb.hi)
          known = false;
        break;
      case Op::kLe:
        if (ra.hi <= rb.lo)
          known = true;
        else if (ra.lo > rb.hi)
          known = false;
        break;
      case Op::kGt:
        if (ra.lo > rb.hi)
          known = true;
        else if (ra.hi <= rb.lo)
          known = false;
        break;
      case Op::kGe:
        if (ra.lo >= rb.hi)
          known = true;
        else if (ra.hi < rb.lo)
          known = false;
        break;
      case Op::kEq:
        if (ra.IsPoint() && rb.IsPoint())
          known = ra.lo == rb.lo;
        else if (ra.hi < rb.lo || rb.hi < ra.lo)
          known = false;
        break;
      case Op::kNe:
        if (ra.IsPoint() && rb.IsPoint())
          known = ra.lo != rb.lo;
        else if (ra.hi < rb.lo || rb.hi < ra.lo)
          known = true;
        break;
      default: break;
    }
    if (known && (a.from_observable || b.from_observable || (a.constant && b.constant))) {
      const Span s = Join(e.args[i]->span, e.args[i + 1]->span);
      Warn(Code::W0204, s,
           fmt::format("`{}` is always {}", src_.Text(s), *known ? "true" : "false"));
    }
    if (!known)
      all_known = std::nullopt;
    else if (all_known && !*known)
      all_known = false;
  }
  out.range = Range{0, 1};
  if (all_known && out.kind == TypeKind::kBool) {
    out.constant = *all_known ? 1 : 0;
    out.range = Range{*out.constant, *out.constant};
  }
  for (const Type& t : ts) out.from_observable = out.from_observable || t.from_observable;
  return out;
}

// `states["cubeA_pos"]` of a group of observables (the observable), or
// `rew_scales["lin_vel"]` of a dict constant (its number): the key a string.
Type Checker::ReadEntry(const Type& dict, const std::vector<Expr*>& idx, Expr& e) {
  const bool group = !dict.elems.empty();
  std::vector<std::string> keys;
  if (group) {
    for (const tasks::Observable& o : task_.observables) {
      if (o.group == dict.name) keys.push_back(o.name);
    }
  } else if (const tasks::Constant* c = task_.FindConstant(dict.name)) {
    keys = c->keys;
  }
  if (idx.size() != 1 || idx[0]->kind != ExprKind::kString) {
    Error(Code::E0208, e.span,
          fmt::format("`{}` is read with a string key, e.g. `{}[\"{}\"]`", dict.name, dict.name,
                      keys.empty() ? "name" : keys[0]));
    return Type::Error();
  }
  const std::string& key = idx[0]->text;
  for (size_t i = 0; i < keys.size(); ++i) {
    if (keys[i] != key) continue;
    if (group) {
      NoteObservableRead(key);
      return ReadObservable(*task_.FindObservable(key), e.span);
    }
    return Type::Constant(task_.FindConstant(dict.name)->values[i]);
  }
  Diagnostic& d =
      Error(Code::E0101, idx[0]->span, fmt::format("`{}` has no entry `{}`", dict.name, key));
  std::string list;
  for (const std::string& k : keys) list += (list.empty() ? "" : ", ") + Quote(k);
  d.notes.push_back(fmt::format("the task declares {}", list));
  AddSuggestions(d, key, keys, "");
  return Type::Error();
}

bool Checker::PickAxis(Expr* index, long n, State& st, const std::string& what, AxisPick& out,
                       const Type* checked) {
  out = AxisPick{};
  if (!index || index->kind == ExprKind::kEllipsis) {
    for (long k = 0; k < n; ++k) out.picks.push_back(k);
    return true;
  }
  if (index->kind == ExprKind::kSlice) {
    std::optional<long> bounds[3];
    for (int i = 0; i < 3; ++i) {
      if (!index->args[i]) continue;
      const Type t = CheckExpr(*index->args[i], st);
      if (t.is_error()) return false;
      if (t.kind != TypeKind::kInt || !t.constant || std::isnan(*t.constant)) {
        Error(Code::E0208, index->args[i]->span, "slice bounds must be integer constants");
        return false;
      }
      const double bound = *t.constant;
      bounds[i] = ExactLong(bound).value_or(bound < 0 ? -(n + 1) : n + 1);
    }
    if (bounds[2] && *bounds[2] == 0) {
      Error(Code::E0208, index->span, "slice step cannot be zero");
      return false;
    }
    out.picks = SliceIndices(n, bounds[0], bounds[1], bounds[2].value_or(1));
    if (out.picks.empty()) {
      Error(Code::E0202, index->span, fmt::format("the slice selects nothing of {}", what));
      return false;
    }
    return true;
  }
  const Type t = checked ? *checked : CheckExpr(*index, st);
  if (t.is_error()) return false;
  std::vector<double> values;
  if (t.kind == TypeKind::kInt && t.constant) {
    values = {*t.constant};
    out.keep = false;
  } else if (t.kind == TypeKind::kVec && !t.indices.empty()) {
    values = t.indices;  // a task's index list
  } else if (t.kind == TypeKind::kTuple && !t.elems.empty()) {
    for (const Type& el : t.elems) {
      if (el.kind != TypeKind::kInt || !el.constant) {
        values.clear();
        break;
      }
      values.push_back(*el.constant);
    }
  }
  if (values.empty()) {
    Diagnostic& d =
        Error(Code::E0208, index->span, "an index must be an integer constant or a list of them");
    if (t.kind == TypeKind::kFloat && t.constant)
      d.notes.push_back("this is a float; write an integer");
    if (t.kind == TypeKind::kVec)
      d.notes.push_back("an index list is a [constants] entry of whole numbers, or a literal list");
    return false;
  }
  for (double v : values) {
    const long k = ExactLong(v).value_or(n);  // too large: out of range
    if (k < -n || k >= n) {
      Diagnostic& d =
          Error(Code::E0202, index->span, fmt::format("index {} is out of range for {}", v, what));
      d.notes.push_back(fmt::format("valid indices are 0 to {} (or -{} to -1)", n - 1, n));
      return false;
    }
    out.picks.push_back(k < 0 ? k + n : k);
  }
  return true;
}

Type Checker::IndexMatrix(const Type& base, Expr& e, State& st) {
  std::vector<Expr*> idx;
  for (size_t i = 1; i < e.args.size(); ++i) idx.push_back(e.args[i].get());
  auto whole = [](const Expr* x) {
    return x->kind == ExprKind::kEllipsis ||
           (x->kind == ExprKind::kSlice && !x->args[0] && !x->args[1] && !x->args[2]);
  };
  const std::string what = fmt::format(
      "{} (a {})",
      e.args[0]->kind == ExprKind::kName ? Quote(e.args[0]->text) : std::string("the matrix"),
      TypeName(base));
  // the batched forms: three indices, the first the batch's `:` or `...`; `m[:, i]` of an
  // observable (row i of the batched (num_envs, rows, cols) tensor); `m[..., j]`
  if (idx.size() == 3) {
    if (!whole(idx[0])) {
      Diagnostic& d = Error(Code::E0309, idx[0]->span,
                            fmt::format("`{}` picks environments of the batch", TextOf(e)));
      d.notes.push_back(
          "a reward is written for one environment: the first of three indices is the batch");
      d.helps.push_back("write `:` for the batch, as in `contact_forces[:, feet_indices, 2]`");
      return Type::Error();
    }
    idx.erase(idx.begin());
    torch_style_ = true;
  } else if (idx.size() == 2 && idx[0]->kind == ExprKind::kEllipsis) {
    idx[0] = nullptr;  // `m[..., j]`: column j
  } else if (idx.size() == 2 && whole(idx[0]) && base.from_observable && TorchCode()) {
    // `m[:, i]`: as for vectors, a leading `:` before another index is the batch in torch
    // code; a task constant has no batch axis, and numpy code holds one env's (rows, cols)
    // array, so there it selects every row (column i)
    idx.erase(idx.begin());
    torch_style_ = true;
  }
  if (idx.size() + 1 == e.args.size() && idx[0] && !whole(idx[0]) && base.from_observable &&
      TorchCode()) {
    // torch code holds the batch: `m[i]` and `m[i, j]` of a (num_envs, rows, cols) tensor
    // pick env i
    Diagnostic& d =
        Error(Code::E0309, e.span,
              fmt::format("`{}` in torch code picks environments of the batch", TextOf(e)));
    d.notes.push_back(
        fmt::format("`{}` is a {} per environment: in torch it is a (num_envs, {}, {}) tensor, "
                    "whose first axis is the batch",
                    TextOf(*e.args[0]), TypeName(base), base.rows, base.dim));
    d.helps.push_back(fmt::format("write `{}[:, {}]` for the {}", TextOf(*e.args[0]),
                                  TextOf(*idx[0]) + (idx.size() > 1 ? ", " + TextOf(*idx[1]) : ""),
                                  idx.size() > 1 ? "number" : "rows"));
    return Type::Error();
  }
  if (idx.size() > 2) {
    Error(Code::E0207, e.span,
          fmt::format("{} takes at most two indices (three with the batch's `:`)", what));
    return Type::Error();
  }
  AxisPick rows, cols;
  if (!PickAxis(idx[0], base.rows, st, what, rows) ||
      !PickAxis(idx.size() > 1 ? idx[1] : nullptr, base.dim, st, what, cols))
    return Type::Error();
  e.gather.clear();
  for (long r : rows.picks) {
    for (long c : cols.picks) e.gather.push_back(static_cast<int>(r * base.dim + c));
  }
  Type out = rows.keep && cols.keep ? Type::Mat(static_cast<int>(rows.picks.size()),
                                                static_cast<int>(cols.picks.size()))
             : rows.keep            ? Type::Vec(static_cast<int>(rows.picks.size()))
             : cols.keep            ? Type::Vec(static_cast<int>(cols.picks.size()))
                                    : (base.elem_bool ? Type::Bool() : Type::Float());
  if (out.kind == TypeKind::kVec || out.kind == TypeKind::kMat) out.elem_bool = base.elem_bool;
  out.from_observable = base.from_observable;
  out.range = base.range;
  return out;
}

bool Checker::TorchCode() {
  if (torch_style_) return true;
  if (!torch_file_) {
    // the whole file, once: a `torch.` call after the subscript counts too
    // (`torch` is bound without an import, so the bare alias tells nothing)
    const std::map<std::string, int> count = IdentifierCounts(src_.text());
    bool torch = false;
    for (const auto& [alias, target] : aliases_)
      torch = torch || (target.module == Library::kTorch && count.count(alias));
    for (const auto& [name, builtin] : imported_builtins_)  // Isaac Gym's helpers are torch's
      torch =
          torch || builtin->library == Library::kTorch || builtin->library == Library::kIsaacGym;
    torch_file_ = torch;
  }
  return *torch_file_;
}

// `x[i]` of a (num_envs, k) tensor is environment i's row, not component i;
// so are `x[0:3]` and `x[feet_indices]`: read per environment they would
// silently mean something else than in torch. A vector that depends on no
// observable (`torch.tensor([0., 0., 1.])`, a task constant) has no batch axis,
// and its `v[i]` is component i in both readings.
bool Checker::RefuseEnvIndex(const Type& base, const Expr& subscript, const Expr& index, bool one) {
  if (!base.from_observable || !TorchCode()) return false;
  const std::string name = TextOf(*subscript.args[0]);
  const std::string picks = TextOf(index);
  Diagnostic& d =
      Error(Code::E0309, subscript.span,
            one ? fmt::format("`{}` in torch code picks environment {} of the batch, not "
                              "component {}",
                              TextOf(subscript), picks, picks)
                : fmt::format("`{}` in torch code picks environments of the batch, not "
                              "components",
                              TextOf(subscript)));
  d.notes.push_back(fmt::format(
      "`{}` is a {} per environment: in torch it is a (num_envs, {}) tensor, whose first axis is "
      "the batch",
      name, TypeName(base), base.dim));
  d.helps.push_back(
      fmt::format("write `{}[:, {}]` for the {}", name, picks, one ? "component" : "components"));
  return true;
}

Type Checker::CheckSubscript(Expr& e, State& st) {
  const Type base = CheckExpr(*e.args[0], st);
  e.gather.clear();  // (a helper is checked once per call, with its arguments' types)
  if (base.kind == TypeKind::kMat) return IndexMatrix(base, e, st);
  std::vector<Expr*> idx;
  for (size_t i = 1; i < e.args.size(); ++i) idx.push_back(e.args[i].get());
  // the batched forms: a leading `:` or `...` selects every env
  bool batched = false;
  while (idx.size() > 1 && (idx[0]->kind == ExprKind::kEllipsis ||
                            (idx[0]->kind == ExprKind::kSlice && !idx[0]->args[0] &&
                             !idx[0]->args[1] && !idx[0]->args[2]))) {
    idx.erase(idx.begin());
    batched = true;
  }
  if (batched) torch_style_ = true;
  if (base.is_error()) {
    for (Expr* x : idx) {
      if (x->kind != ExprKind::kSlice) CheckExpr(*x, st);
    }
    return base;
  }
  if (base.kind == TypeKind::kDict && !base.name.empty()) return ReadEntry(base, idx, e);
  if (idx.size() != 1) {
    Error(Code::E0207, e.span, fmt::format("a {} takes one index", TypeName(base)));
    return Type::Error();
  }
  Expr& index = *idx[0];
  if (base.kind == TypeKind::kTuple) {
    const Type t = CheckExpr(index, st);
    if (t.is_error()) return t;
    if (t.kind != TypeKind::kInt || !t.constant) {
      Error(Code::E0208, index.span, "a tuple index must be an integer constant");
      return Type::Error();
    }
    const long n = static_cast<long>(base.elems.size());
    long k = ExactLong(*t.constant).value_or(n);  // too large: out of range
    if (k < 0) k += n;
    if (k < 0 || k >= n) {
      Error(Code::E0202, index.span,
            fmt::format("index {} is out of range for a tuple of {}", *t.constant, n));
      return Type::Error();
    }
    return base.elems[k];
  }
  if (base.kind != TypeKind::kVec) {
    if (base.is_scalar() &&
        (index.kind == ExprKind::kEllipsis ||
         (index.kind == ExprKind::kSlice && !index.args[0] && !index.args[1]))) {
      return base;  // x[:] / x[...] of a per-env scalar is the scalar
    }
    if (base.is_scalar() && batched && index.kind == ExprKind::kNone) {
      // `s[:, None]`, `s[..., None]`: torch's (num_envs, 1), a vec1 (as `s.unsqueeze(-1)`)
      Type out = Type::Vec(1);
      out.elem_bool = base.kind == TypeKind::kBool;
      out.range = base.range;
      out.from_observable = base.from_observable;
      return out;
    }
    Diagnostic& d =
        Error(Code::E0207, e.span, fmt::format("a {} cannot be indexed", TypeName(base)));
    if (base.is_scalar() && e.args[0]->kind == ExprKind::kName) {
      d.notes.push_back(fmt::format("`{}` is one number per environment", e.args[0]->text));
    }
    return Type::Error();
  }
  const long n = base.dim;
  const bool whole =
      index.kind == ExprKind::kEllipsis ||
      (index.kind == ExprKind::kSlice && !index.args[0] && !index.args[1] && !index.args[2]);
  if (!batched && index.kind == ExprKind::kSlice && !whole &&
      RefuseEnvIndex(base, e, index, /*one=*/false))
    return Type::Error();
  Type comp = base.elem_bool ? Type::Bool() : Type::Float();
  comp.from_observable = base.from_observable;
  comp.range = base.range;
  if (index.kind == ExprKind::kSlice) {
    long bounds[3] = {0, n, 1};
    bool given[3] = {false, false, false};
    for (int i = 0; i < 3; ++i) {
      if (!index.args[i]) continue;
      const Type t = CheckExpr(*index.args[i], st);
      if (t.is_error()) return t;
      if (t.kind != TypeKind::kInt || !t.constant) {
        Error(Code::E0208, index.args[i]->span, "slice bounds must be integer constants");
        return Type::Error();
      }
      // Python clamps slice bounds to the vector; so does a bound past 2^53
      const double bound = *t.constant;
      if (std::isnan(bound)) {
        Error(Code::E0208, index.args[i]->span, "slice bounds must be integer constants");
        return Type::Error();
      }
      bounds[i] = ExactLong(bound).value_or(bound < 0 ? -(n + 1) : n + 1);
      given[i] = true;
    }
    long step = bounds[2];
    if (step == 0) {
      Error(Code::E0208, index.span, "slice step cannot be zero");
      return Type::Error();
    }
    const long count = static_cast<long>(
        SliceIndices(n, given[0] ? std::optional<long>(bounds[0]) : std::nullopt,
                     given[1] ? std::optional<long>(bounds[1]) : std::nullopt, step)
            .size());
    if (count == 0) {
      Error(Code::E0202, index.span,
            fmt::format("the slice selects no component of a {}", TypeName(base)));
      return Type::Error();
    }
    Type out = Type::Vec(static_cast<int>(count));
    out.elem_bool = base.elem_bool;
    out.from_observable = base.from_observable;
    out.range = base.range;
    return out;
  }
  const Type t = CheckExpr(index, st);
  if (t.is_error()) return t;
  if (!batched && !whole && RefuseEnvIndex(base, e, index, /*one=*/t.kind == TypeKind::kInt))
    return Type::Error();
  if ((t.kind == TypeKind::kVec && !t.indices.empty()) || t.kind == TypeKind::kTuple) {
    // `v[feet_indices]`, `v[[0, 2]]`: the listed components
    AxisPick pick;
    const std::string what = e.args[0]->kind == ExprKind::kName
                                 ? fmt::format("`{}` (a {})", e.args[0]->text, TypeName(base))
                                 : fmt::format("a {}", TypeName(base));
    if (!PickAxis(&index, n, st, what, pick, &t)) return Type::Error();
    e.gather.assign(pick.picks.begin(), pick.picks.end());
    Type out = Type::Vec(static_cast<int>(pick.picks.size()));
    out.elem_bool = base.elem_bool;
    out.from_observable = base.from_observable;
    out.range = base.range;
    return out;
  }
  if (t.kind != TypeKind::kInt || !t.constant) {
    Diagnostic& d = Error(Code::E0208, index.span, "an index must be an integer constant");
    if (t.kind == TypeKind::kFloat && t.constant)
      d.notes.push_back("this is a float; write an integer");
    return Type::Error();
  }
  const long k = ExactLong(*t.constant).value_or(n);  // too large: out of range
  if (k < -n || k >= n) {
    const std::string what =
        e.args[0]->kind == ExprKind::kName ? Quote(e.args[0]->text) : std::string("the vector");
    Diagnostic& d = Error(
        Code::E0202, index.span,
        fmt::format("index {} is out of range: {} is a {}", *t.constant, what, TypeName(base)));
    d.notes.push_back(fmt::format("valid indices are 0 to {} (or -{} to -1)", n - 1, n));
    return Type::Error();
  }
  return comp;
}

}  // namespace rewardc::compiler::check_internal
