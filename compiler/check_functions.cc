// Checking functions: the reward's parameters (observables), helper calls
// checked at each call site with the argument types, returns, and the
// components the reward reports.
#include "compiler/check_internal.h"

#include <algorithm>
#include <set>

#include "compiler/components.h"

namespace rewardc::compiler::check_internal {

void Checker::CheckEntry(const Function& fn) {
  FnContext ctx;
  ctx.fn = &fn;
  CollectAssigned(fn.body, ctx.assigned);
  FnContext* saved = ctx_;
  ctx_ = &ctx;
  call_stack_.push_back(&fn);
  const int errors_before = sink_.error_count();
  State st;
  std::set<std::string> param_names;
  for (const Param& p : fn.params) {
    if (!param_names.insert(p.name).second) {
      Error(Code::E0110, p.span, fmt::format("parameter `{}` is declared twice", p.name));
      continue;
    }
    if (p.star) {
      Error(Code::E0305, p.span, fmt::format("`{}` parameters are not supported", p.name));
      continue;
    }
    Type t;
    bool observable = false;
    if (p.name == "self") {
      Diagnostic& d = Error(Code::E0103, p.span, "`self` is not available in a reward function");
      d.notes.push_back("a reward is a plain function of the observables, not a method");
      d.helps.push_back("remove `self` from the parameters");
      BindParam(st, p, Type::Error(), false);
      continue;
    }
    if (const tasks::Observable* o = task_.FindObservable(p.name)) {
      t = ReadObservable(*o, p.span);
      observable = true;
    } else if (task_.IsObservableGroup(p.name)) {
      // a dict of tensors: `states["cubeA_pos"]` reads the observable of that name
      t = Type::Make(TypeKind::kDict, 0);
      t.name = p.name;
      t.elems.push_back(Type::Bool());  // marks a group (a dict constant has none)
      observable = true;
    } else if (const tasks::Constant* c = task_.FindConstant(p.name)) {
      t = TaskConstantType(*c, p);
      observable = true;  // unused: W0101, as for an observable
    } else if (p.default_value) {
      t = CheckExpr(*p.default_value, st);
    } else {
      Diagnostic& d =
          Error(Code::E0104, p.span,
                fmt::format("parameter `{}` is not an observable of {}", p.name, task_.id));
      std::vector<std::string> names;
      for (const auto& o : task_.observables) names.push_back(o.name);
      AddSuggestions(d, p.name, names, "");
      if (task_.FindEvalSignal(p.name) != nullptr) {
        d.notes.push_back(
            fmt::format("`{}` is recorded for the task's success goals and metrics only; a "
                        "reward cannot read it",
                        p.name));
      }
      NoteObservables(d);
      t = Type::Error();
    }
    BindParam(st, p, t, observable && !t.is_error());  // no W0101 after an error
  }
  CheckBlock(fn.body, st);
  if (!st.returned && !over_budget_) {
    Diagnostic& d =
        Error(Code::E0206, fn.name_span,
              fmt::format("function `{}` can reach its end without returning a reward", fn.name));
    if (ctx.returns.empty()) d.notes.push_back("it has no `return` statement");
    // `final_reward = ...` as the last statement: the value computed and dropped
    if (!fn.body.empty() && fn.body.back()->kind == StmtKind::kAssign &&
        fn.body.back()->targets.size() == 1 &&
        fn.body.back()->targets[0]->kind == ExprKind::kName) {
      const std::string& last = fn.body.back()->targets[0]->text;
      d.helps.push_back(
          fmt::format("the last statement computes `{}`: add `return {}`", last, last));
      d.labels.push_back({fn.body.back()->targets[0]->span, "computed here, then dropped"});
    }
    for (const StmtPtr& s : fn.body) {
      if (s->kind == StmtKind::kFunctionDef) {
        d.notes.push_back("its body is a nested definition, which does not return anything");
        break;
      }
    }
  }
  call_stack_.pop_back();
  bool nested = false;
  for (const StmtPtr& s : fn.body) nested = nested || s->kind == StmtKind::kFunctionDef;
  bool errors_inside = sink_.error_count() > errors_before;
  for (const Diagnostic& d : sink_.diagnostics()) {
    errors_inside = errors_inside || (d.severity == Severity::kError &&
                                      d.span.begin >= fn.span.begin && d.span.begin < fn.span.end);
  }
  if (errors_inside) MarkTextualUses(fn);
  ReportUnused(/*params=*/!nested);  // a pasted-twice header: its parameters are not the point
  Components(ctx);
  result_.observables.clear();
  for (const tasks::Observable& o : task_.observables) {
    if (std::find(read_obs_.begin(), read_obs_.end(), o.name) != read_obs_.end()) {
      result_.observables.push_back(o.name);
    }
  }
  result_.torch_style = TorchCode();
  if (sink_.error_count() == 0) WarnUnreadGoalObservables(fn);
  ctx_ = saved;
}

void Checker::CheckQuietly(const Function& fn) {
  FnContext ctx;
  ctx.fn = &fn;
  ctx.quiet = true;
  CollectAssigned(fn.body, ctx.assigned);
  FnContext* saved = ctx_;
  ctx_ = &ctx;
  call_stack_.push_back(&fn);
  State st;
  for (const Param& p : fn.params) BindParam(st, p, Type::Error(), false);
  CheckBlock(fn.body, st);
  call_stack_.pop_back();
  ctx_ = saved;
}

void Checker::BindParam(State& st, const Param& p, const Type& t, bool observable) {
  Def def;
  def.name = p.name;
  def.span = p.span;
  def.is_param = true;
  def.observable_param = observable;
  def.used = t.is_error() && !observable;  // no warning for parameters already in error
  const int id = NewDef(std::move(def));
  st.vars[p.name] = Var{t, true, {id}};
}

Type Checker::CallUser(const Function& fn, Expr& call, const std::vector<Type>& args) {
  called_.insert(&fn);
  if (OverBudget(call.span)) return Type::Error();
  if (std::find(call_stack_.begin(), call_stack_.end(), &fn) != call_stack_.end()) {
    Error(Code::E0108, call.span, fmt::format("recursive call to `{}`", fn.name));
    return Type::Error();
  }
  if (static_cast<int>(call_stack_.size()) >= kMaxCallDepth) {
    Error(Code::E0108, call.span, fmt::format("calls nest more than {} deep", kMaxCallDepth));
    return Type::Error();
  }
  std::vector<Type> bound(fn.params.size());
  std::vector<bool> have(fn.params.size(), false);
  if (args.size() > fn.params.size()) {
    Error(Code::E0203, call.span,
          fmt::format("`{}` takes {} arguments but {} were given", fn.name, fn.params.size(),
                      args.size()));
    return Type::Error();
  }
  for (size_t i = 0; i < args.size(); ++i) {
    bound[i] = args[i];
    have[i] = true;
  }
  for (size_t k = 0; k < call.keywords.size(); ++k) {
    size_t i = 0;
    while (i < fn.params.size() && fn.params[i].name != call.keywords[k]) ++i;
    if (i == fn.params.size()) {
      Error(Code::E0204, call.keyword_spans[k],
            fmt::format("`{}` has no parameter `{}`", fn.name, call.keywords[k]));
      return Type::Error();
    }
    bound[i] = call.kwargs[k]->type;
    have[i] = true;
  }
  FnContext ctx;
  ctx.fn = &fn;
  CollectAssigned(fn.body, ctx.assigned);
  FnContext* saved = ctx_;
  ctx_ = &ctx;
  call_stack_.push_back(&fn);
  State st;
  for (size_t i = 0; i < fn.params.size(); ++i) {
    if (!have[i]) {
      if (fn.params[i].default_value) {
        bound[i] = CheckExpr(*fn.params[i].default_value, st);
      } else {
        Error(Code::E0203, call.span,
              fmt::format("`{}` is missing the argument `{}`", fn.name, fn.params[i].name));
        bound[i] = Type::Error();
      }
    }
    BindParam(st, fn.params[i], bound[i], false);
    defs_[st.vars[fn.params[i].name].defs[0]].used = true;  // helpers' params: no unused warning
  }
  CheckBlock(fn.body, st);
  call_stack_.pop_back();
  ctx_ = saved;
  // A helper that returns a value on some paths and falls off its end on
  // others gives None there, which no reward can use.
  if (!st.returned && !ctx.returns.empty() && !over_budget_) {
    Diagnostic& d = Error(Code::E0206, call.span,
                          fmt::format("`{}` can reach its end without returning a value", fn.name));
    d.labels.push_back({fn.name_span, "defined here"});
    d.notes.push_back("on that path Python returns None, which is not a number");
    return Type::Error();
  }
  Type out = Type::Error();
  bool first = true;
  for (const Type& r : ctx.returns) {
    out = first ? r : JoinTypes(out, r, call.span);
    first = false;
  }
  if (ctx.returns.empty()) out = Type::Make(TypeKind::kNone, 0);
  return out;
}

Type Checker::ReadObservable(const tasks::Observable& o, Span) { return ObservableType(o); }

Type Checker::TaskConstantType(const tasks::Constant& c, const Param&) {
  using K = tasks::Constant::Kind;
  switch (c.kind) {
    case K::kNumber: return c.integer ? Type::Int(c.values[0]) : Type::Constant(c.values[0]);
    case K::kBool: {
      Type t = Type::Bool();
      t.constant = c.values[0];
      t.range = Range{c.values[0], c.values[0]};
      return t;
    }
    case K::kVector: {
      Type t = Type::Vec(static_cast<int>(c.values.size()));
      if (c.integer) t.indices = c.values;  // an index list
      return t;
    }
    case K::kMatrix: return Type::Mat(c.rows, c.cols);
    case K::kDict: {  // named numbers: `rew_scales["lin_vel"]` is a constant
      Type t = Type::Make(TypeKind::kDict, 0);
      t.name = c.name;
      return t;
    }
  }
  return Type::Error();
}

// The entry's result: a scalar, `total, {name: term}`, or Isaac Gym's
// `reward, reset` (the second value a termination flag, reported and not
// used). A helper may return anything its callers use correctly.
void Checker::ValidateReturn(const Type& t, const Stmt& s) {
  if (call_stack_.size() > 1 || (ctx_ && ctx_->quiet)) return;
  if (t.is_error() || t.is_scalar()) return;
  for (const Type& e : t.elems) {
    if (e.is_error()) return;  // already reported
  }
  const Span span = s.value ? s.value->span : s.keyword;
  if (t.kind == TypeKind::kTuple && t.elems.size() == 2 && t.elems[1].kind == TypeKind::kDict) {
    if (!t.elems[0].is_scalar() && !t.elems[0].is_error()) {
      Error(Code::E0205, s.value->args[0]->span,
            fmt::format("the reward must be a scalar, but this is a {}", TypeName(t.elems[0])));
    }
    return;
  }
  if (t.kind == TypeKind::kTuple && t.elems.size() == 2 && t.elems[1].is_scalar() &&
      s.value->kind == ExprKind::kTuple && s.value->args.size() == 2) {
    if (!t.elems[0].is_scalar()) {
      Error(Code::E0205, s.value->args[0]->span,
            fmt::format("the reward must be a scalar, but this is a {}", TypeName(t.elems[0])));
      return;
    }
    Diagnostic& d = Warn(Code::W0104, s.value->args[1]->span,
                         fmt::format("the second value returned, `{}`, is ignored: rewardc takes "
                                     "only the reward from a reward function",
                                     TextOf(*s.value->args[1])));
    d.notes.push_back(
        "Isaac Gym's `return reward, reset` returns the episode's termination flag as well; here "
        "episodes end by the task's own termination rules, not by this value");
    d.helps.push_back(
        "return the reward alone, or `reward, {\"name\": term, ...}` to name its "
        "components");
    return;
  }
  if (t.kind == TypeKind::kNone) {
    Error(Code::E0205, span, "`return` without a value: the reward must be a number");
    return;
  }
  // Isaac Gym's `return reward, resets, goal_resets, progress_buf, ...`: the
  // function updates the environment's buffers besides computing the reward
  if (t.kind == TypeKind::kTuple && t.elems.size() > 2 && s.value->kind == ExprKind::kTuple &&
      s.value->args.size() == t.elems.size() && t.elems[0].is_scalar()) {
    std::string rest;
    for (size_t i = 1; i < s.value->args.size(); ++i) {
      rest += (i == 1                          ? ""
               : i + 1 == s.value->args.size() ? " and "
                                               : ", ") +
              Quote(TextOf(*s.value->args[i]));
    }
    Diagnostic& d = Error(Code::E0205, span,
                          fmt::format("the function returns {} values: besides the reward `{}`, "
                                      "it returns {}",
                                      t.elems.size(), TextOf(*s.value->args[0]), rest));
    d.notes.push_back(
        "returning the environment's buffers updates them (resets, progress, success counts); "
        "a reward is a function of one environment's values and updates nothing: the task's "
        "own rules end episodes and count successes");
    d.helps.push_back(
        fmt::format("return the reward alone: `return {}`", TextOf(*s.value->args[0])));
    return;
  }
  Diagnostic& d = Error(Code::E0205, span,
                        fmt::format("the reward must be a scalar, but this is a {}", TypeName(t)));
  if (t.kind == TypeKind::kVec)
    d.helps.push_back("reduce it, e.g. with `np.sum(...)` or `np.linalg.norm(...)`");
  if (t.kind == TypeKind::kTuple)
    d.notes.push_back("a pair must be `total, {\"name\": term, ...}`");
}

void Checker::Components(const FnContext& ctx) {
  const Stmt* ret = ctx.last_return;
  if (ret == nullptr || !ret->value) return;
  const Expr* value = ret->value.get();
  if (value->kind == ExprKind::kTuple && value->args.size() == 2 &&
      value->args[1]->kind == ExprKind::kDict) {
    result_.returns_components_dict = true;
    const Expr& dict = *value->args[1];
    for (size_t i = 0; i + 1 < dict.args.size(); i += 2) {
      if (dict.args[i]->kind != ExprKind::kString) continue;
      // a key written twice is one entry (a Python dict keeps the last value)
      const bool again =
          std::any_of(result_.components.begin(), result_.components.end(),
                      [&](const Component& c) { return c.name == dict.args[i]->text; });
      if (!again) result_.components.push_back({dict.args[i]->text, dict.args[i + 1]->span, false});
    }
    value = value->args[0].get();
  } else if (value->kind == ExprKind::kTuple && value->args.size() == 2) {
    value = value->args[0].get();  // `reward, reset`: the termination flag is not the reward's
  }
  std::vector<Component> terms;
  const DefinitionOf definition = [&](const Expr& name) -> const Expr* {
    auto it = ctx.defs_at_last_return.find(name.text);
    if (it == ctx.defs_at_last_return.end() || it->second.size() != 1) return nullptr;
    return defs_[it->second[0]].value;
  };
  for (const Term& t : DecomposeSum(*value, definition, src_))
    terms.push_back({t.name, t.expr->span, t.negated});
  if (!result_.returns_components_dict) result_.components = terms;
  if (task_.rules.positive_components) {
    for (const Component& c : terms) {
      if (!c.negated) continue;
      Warn(Code::W0301, c.span,
           fmt::format("`{}` is subtracted from the reward, but {} allows only positive components",
                       c.name, task_.id))
          .helps.push_back(
              "turn the penalty into a bonus, e.g. `w / (1 + x)` instead of `- w * x`");
    }
  }
}

void Checker::CheckComponentName(const Expr& key) {
  const std::string problem = ComponentNameProblem(key.text);
  if (problem.empty()) return;
  Diagnostic& d = Error(Code::E0111, key.span,
                        fmt::format("the component name {} {}", QuotedName(key.text), problem));
  d.helps.push_back(
      fmt::format("name components with one line of visible text, at most {} characters, e.g. "
                  "\"distance\" or \"upright bonus\"",
                  kMaxComponentNameLength));
}

}  // namespace rewardc::compiler::check_internal
