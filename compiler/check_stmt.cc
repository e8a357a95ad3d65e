// Checking statements and control flow: blocks, conditionals, `for` loops
// (unrolled, one iteration at a time), and the merge of the states of two
// branches.
#include "compiler/check_internal.h"

#include <algorithm>
#include <cmath>

namespace rewardc::compiler::check_internal {

void Checker::CheckBlock(const Block& block, State& st) {
  for (const StmtPtr& s : block) {
    if (over_budget_) return;
    if (st.returned) {
      Warn(Code::W0302, s->span, "this code is never run: it follows a `return`");
      return;
    }
    CheckStmt(*s, st);
  }
}

void Checker::CheckStmt(Stmt& s, State& st) {
  switch (s.kind) {
    case StmtKind::kExpr:
      if (s.value) CheckExpr(*s.value, st);
      return;
    case StmtKind::kAssign: {
      const Type t = CheckExpr(*s.value, st);
      for (ExprPtr& target : s.targets) Assign(*target, t, s.value.get(), st);
      return;
    }
    case StmtKind::kAnnAssign: {
      if (!s.value) return;  // a bare annotation declares nothing
      const Type t = CheckExpr(*s.value, st);
      Assign(*s.targets[0], t, s.value.get(), st);
      return;
    }
    case StmtKind::kAugAssign: {
      Expr& target = *s.targets[0];
      if (target.kind != ExprKind::kName) {
        Assign(target, Type::Error(), nullptr, st);  // reports the bad target
        return;
      }
      const Type lhs = CheckExpr(target, st);
      const Type rhs = CheckExpr(*s.value, st);
      const Type t = BinaryType(s.op, lhs, rhs, target, *s.value, s.span);
      Assign(target, t, nullptr, st);
      return;
    }
    case StmtKind::kIf: {
      const Type c = CheckExpr(*s.value, st);
      RequireScalarCondition(c, *s.value, "an `if` condition");
      State then_state = st;
      CheckBlock(s.body, then_state);
      State else_state = st;
      CheckBlock(s.orelse, else_state);
      st = Merge(std::move(then_state), std::move(else_state), s.keyword);
      return;
    }
    case StmtKind::kFor: CheckFor(s, st); return;
    case StmtKind::kWhile: {
      Diagnostic& d = Error(Code::E0301, s.keyword, "`while` loops are not part of the language");
      d.notes.push_back(
          "a reward must always terminate; loop with `for i in range(N)` and a constant N");
      // its parts still read names (no cascade of "unused" warnings)
      ++quiet_warnings_;
      State inside = st;
      if (s.value) CheckExpr(*s.value, inside);
      CheckBlock(s.body, inside);
      st = Merge(std::move(st), std::move(inside), s.keyword);
      --quiet_warnings_;
      return;
    }
    case StmtKind::kUnsupported:
      Error(Code::E0301, s.keyword, fmt::format("`{}` is not part of the language", s.text));
      // `try:` / `with ...:` bodies are read as straight-line code, so the
      // names they assign are known afterwards (one mistake, one message)
      ++quiet_warnings_;
      CheckBlock(s.body, st);
      --quiet_warnings_;
      return;
    case StmtKind::kReturn: {
      Type t = Type::Make(TypeKind::kNone, 0);
      if (s.value) t = CheckExpr(*s.value, st);
      ValidateReturn(t, s);
      if (ctx_) {
        ctx_->returns.push_back(t);
        ctx_->last_return = &s;
        ctx_->defs_at_last_return.clear();
        for (const auto& [n, v] : st.vars) ctx_->defs_at_last_return[n] = v.defs;
      }
      st.returned = true;
      return;
    }
    case StmtKind::kPass:
    case StmtKind::kError: return;
    case StmtKind::kImport:
    case StmtKind::kFromImport: Import(s); return;
    case StmtKind::kFunctionDef: {
      Diagnostic& d = Error(Code::E0304, s.function->header,
                            fmt::format("nested definition of `{}`", s.function->name));
      if (ctx_ && ctx_->fn && ctx_->fn->name == s.function->name) {
        d.notes.push_back(
            "it repeats the enclosing function's `def` line: the header was probably pasted "
            "twice");
      }
      d.notes.push_back("functions can only be defined at the top level of the file");
      // the name is bound here, as in Python: later calls refer to it, silently
      Def def;
      def.name = s.function->name;
      def.span = s.function->name_span;
      def.used = true;
      st.vars[s.function->name] = Var{Type::Error(), true, {NewDef(std::move(def))}};
      return;
    }
  }
}

void Checker::CheckFor(Stmt& s, State& st) {
  if (!s.orelse.empty()) {
    Error(Code::E0301, s.keyword, "`for ... else` is not part of the language");
  }
  // iterations: values bound to the loop target
  std::vector<Type> items;
  Expr& iter = *s.value;
  bool ok = false;
  if (iter.kind == ExprKind::kCall && iter.args[0]->kind == ExprKind::kName &&
      iter.args[0]->text == "range" && !st.vars.count("range")) {
    std::vector<double> bounds;
    bool constant = true;
    for (size_t i = 1; i < iter.args.size(); ++i) {
      const Type t = CheckExpr(*iter.args[i], st);
      if (t.is_error()) return;
      if (t.kind != TypeKind::kInt || !t.constant) {
        Error(Code::E0208, iter.args[i]->span, "`range` bounds must be integer constants");
        constant = false;
      } else {
        bounds.push_back(*t.constant);
      }
    }
    if (!constant) return;
    if (bounds.empty() || bounds.size() > 3 || !iter.kwargs.empty()) {
      Error(Code::E0203, iter.span, "`range` takes 1 to 3 integer arguments");
      return;
    }
    const double start = bounds.size() >= 2 ? bounds[0] : 0;
    const double stop = bounds.size() >= 2 ? bounds[1] : bounds[0];
    const double step = bounds.size() == 3 ? bounds[2] : 1;
    if (step == 0) {
      Error(Code::E0306, iter.span, "`range` step must not be zero");
      return;
    }
    for (double v = start; step > 0 ? v < stop : v > stop; v += step) {
      if (static_cast<int>(items.size()) >= kMaxLoopIterations) {
        Error(Code::E0306, iter.span,
              fmt::format("the loop runs more than {} times; loops are unrolled",
                          kMaxLoopIterations));
        return;
      }
      items.push_back(Type::Int(v));
    }
    ok = true;
    iter.type = Type::Make(TypeKind::kTuple, 0);
  } else {
    const Type t = CheckExpr(iter, st);
    if (t.is_error()) return;
    if (t.kind == TypeKind::kVec) {
      Type c = t.elem_bool ? Type::Bool() : Type::Float();
      c.from_observable = t.from_observable;
      items.assign(t.dim, c);
      ok = true;
    } else if (t.kind == TypeKind::kTuple) {
      items = t.elems;
      ok = true;
    }
  }
  if (!ok) {
    Error(Code::E0306, iter.span,
          "a loop must run over `range(...)` with constant bounds, or over a vector");
    return;
  }
  // unrolled: the body is checked once per iteration (repeated diagnostics
  // are dropped; warnings about values only if every iteration raised them)
  State before = st;
  unrolling_.push_back(s.keyword);
  unrolled_warnings_.emplace_back();
  int iterations = 0;
  for (const Type& item : items) {
    Assign(*s.targets[0], item, nullptr, st);
    CheckBlock(s.body, st);
    ++iterations;
    UnrolledWarnings& loop = unrolled_warnings_.back();
    for (const WarningKey& key : loop.this_iteration) ++loop.iterations[key];
    loop.this_iteration.clear();
    if (st.returned || over_budget_) break;
  }
  for (const auto& [key, n] : unrolled_warnings_.back().iterations) {
    if (n < iterations)
      sink_.Remove(std::get<0>(key), Span{std::get<1>(key), std::get<2>(key)}, std::get<3>(key));
  }
  unrolled_warnings_.pop_back();
  unrolling_.pop_back();
  if (items.empty()) st = before;
}

State Checker::Merge(State a, State b, Span at) {
  if (a.returned && b.returned) return a;
  if (a.returned) return b;
  if (b.returned) return a;
  State out;
  for (auto& [name, va] : a.vars) {
    auto it = b.vars.find(name);
    if (it == b.vars.end()) {
      va.definitely = false;
      out.vars.emplace(name, std::move(va));
      continue;
    }
    Var v;
    v.type = JoinTypes(va.type, it->second.type, at, name);
    v.definitely = va.definitely && it->second.definitely;
    v.defs = std::move(va.defs);
    for (int d : it->second.defs) {
      if (std::find(v.defs.begin(), v.defs.end(), d) == v.defs.end()) v.defs.push_back(d);
    }
    out.vars.emplace(name, std::move(v));
  }
  for (auto& [name, vb] : b.vars) {
    if (!a.vars.count(name)) {
      vb.definitely = false;
      out.vars.emplace(name, std::move(vb));
    }
  }
  return out;
}

Type Checker::JoinTypes(const Type& a, const Type& b, Span at, const std::string& name) {
  if (a.is_error() || b.is_error()) return Type::Error();
  Type out;
  if (a.is_scalar() && b.is_scalar()) {
    out = a.kind == b.kind ? a : Type::Float();
  } else if ((a.kind == TypeKind::kVec || a.kind == TypeKind::kMat) && a.kind == b.kind &&
             a.dim == b.dim && a.rows == b.rows) {
    out = a;
    out.unit_norm = a.unit_norm && b.unit_norm;
    out.elem_bool = a.elem_bool && b.elem_bool;
    if (a.indices != b.indices) out.indices.clear();  // an index list only when both agree
  } else if (a.kind == b.kind && a.kind != TypeKind::kVec && a.kind != TypeKind::kMat &&
             a.kind != TypeKind::kTuple) {
    return a;
  } else if (a.kind == TypeKind::kTuple && b.kind == TypeKind::kTuple &&
             a.elems.size() == b.elems.size()) {
    out = a;
    for (size_t i = 0; i < a.elems.size(); ++i)
      out.elems[i] = JoinTypes(a.elems[i], b.elems[i], at, name);
    return out;
  } else {
    Error(Code::E0201, at,
          name.empty() ? fmt::format("the branches give a {} and a {}", TypeName(a), TypeName(b))
                       : fmt::format("`{}` is a {} on one path and a {} on another", name,
                                     TypeName(a), TypeName(b)));
    return Type::Error();
  }
  out.constant =
      (a.constant && b.constant && *a.constant == *b.constant) ? a.constant : std::nullopt;
  out.range = interval::Union(a.range, b.range);
  out.from_observable = a.from_observable || b.from_observable;
  return out;
}

void Checker::RequireScalarCondition(const Type& t, const Expr& e, const char* what) {
  if (t.is_error() || t.is_scalar()) return;
  Diagnostic& d = Error(Code::E0209, e.span,
                        fmt::format("{} must be one truth value, not a {}", what, TypeName(t)));
  if (t.kind == TypeKind::kVec)
    d.helps.push_back("reduce it first, e.g. `np.all(...)` or `np.any(...)`");
}

}  // namespace rewardc::compiler::check_internal
