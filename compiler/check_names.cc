// Checking names: what an assignment defines, what a name refers to where it
// is read (a variable, an observable, a module, a builtin, a helper), and the
// names defined or declared but never used.
#include "compiler/check_internal.h"

#include <algorithm>

namespace rewardc::compiler::check_internal {
namespace {

// Python names that exist but are outside the language (I/O, reflection).
const std::set<std::string> kForbiddenBuiltins = {
    "print",   "open",    "input",   "eval",       "exec",      "compile", "__import__", "getattr",
    "setattr", "globals", "locals",  "vars",       "exit",      "quit",    "breakpoint", "help",
    "dir",     "id",      "type",    "isinstance", "range",     "list",    "dict",       "tuple",
    "set",     "map",     "filter",  "zip",        "enumerate", "sorted",  "reversed",   "int",
    "str",     "hasattr", "delattr", "object",     "super",     "iter",    "next"};

}  // namespace

int Checker::NewDef(Def def) {
  // the same definition seen again (unrolled loops, helpers checked per call) keeps its id
  for (size_t i = 0; i < defs_.size(); ++i) {
    if (defs_[i].span.begin == def.span.begin && defs_[i].name == def.name) {
      defs_[i].value = def.value;
      return static_cast<int>(i);
    }
  }
  defs_.push_back(std::move(def));
  return static_cast<int>(defs_.size()) - 1;
}

void Checker::WarnUnreadGoalObservables(const Function& fn) {
  std::set<std::string> named;
  for (const tasks::Goal& g : task_.goals) {
    const std::string& f = g.formula;
    for (size_t i = 0; i < f.size();) {
      if (std::isalpha(static_cast<unsigned char>(f[i])) || f[i] == '_') {
        size_t j = i;
        while (j < f.size() && (std::isalnum(static_cast<unsigned char>(f[j])) || f[j] == '_')) ++j;
        named.insert(f.substr(i, j - i));
        i = j;
      } else {
        ++i;
      }
    }
  }
  for (const tasks::Observable& o : task_.observables) {
    if (!named.count(o.name)) continue;
    if (std::find(read_obs_.begin(), read_obs_.end(), o.name) != read_obs_.end()) continue;
    Warn(Code::W0303, fn.name_span,
         fmt::format("the reward never reads `{}`, which the task's success depends on", o.name))
        .notes.push_back(fmt::format("`{}`: {}", o.name, o.meaning));
  }
}

std::map<std::string, int> IdentifierCounts(std::string_view text) {
  std::map<std::string, int> count;
  for (size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (c == '#') {  // a comment runs to the end of the line
      while (i < text.size() && text[i] != '\n') ++i;
      continue;
    }
    if (c == '"' || c == '\'') {  // a string (one line is enough for this purpose)
      size_t j = i + 1;
      while (j < text.size() && text[j] != c && text[j] != '\n') j += text[j] == '\\' ? 2 : 1;
      i = j + 1;
      continue;
    }
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      size_t j = i;
      while (j < text.size() &&
             (std::isalnum(static_cast<unsigned char>(text[j])) || text[j] == '_'))
        ++j;
      ++count[std::string(text.substr(i, j - i))];
      i = j;
    } else {
      ++i;
    }
  }
  return count;
}

void Checker::MarkTextualUses(const Function& fn) {
  std::map<std::string, int> count = IdentifierCounts(src_.Text(fn.span));
  std::map<std::string, int> defs_seen;
  for (const Def& d : defs_) ++defs_seen[d.name];
  for (Def& d : defs_) {
    if (!d.used && count[d.name] > defs_seen[d.name]) d.used = true;
  }
}

void Checker::ReportUnused(bool params) {
  for (const Def& d : defs_) {
    if (d.used || d.name.empty() || d.name[0] == '_') continue;
    if (d.is_param) {
      if (d.observable_param && params) {
        Warn(Code::W0101, d.span, fmt::format("unused parameter `{}`", d.name))
            .helps.push_back("remove it, or use it in the reward");
      }
    } else {
      Warn(Code::W0102, d.span, fmt::format("`{}` is assigned but never used", d.name));
    }
  }
}

void Checker::Assign(Expr& target, const Type& t, const Expr* value, State& st) {
  switch (target.kind) {
    case ExprKind::kName: {
      if (target.text == "self") {
        Error(Code::E0109, target.span, "cannot assign to `self`");
        return;
      }
      Def def;
      def.name = target.text;
      def.span = target.span;
      def.value = value;
      const int id = NewDef(std::move(def));
      target.type = t;
      st.vars[target.text] = Var{t, true, {id}};
      return;
    }
    case ExprKind::kTuple:
    case ExprKind::kList: {
      const size_t n = target.args.size();
      std::vector<Type> parts;
      std::vector<const Expr*> values(n, nullptr);
      if (t.kind == TypeKind::kTuple) {
        parts = t.elems;
        if (value && (value->kind == ExprKind::kTuple || value->kind == ExprKind::kList)) {
          for (size_t i = 0; i < n && i < value->args.size(); ++i) values[i] = value->args[i].get();
        }
      } else if (t.kind == TypeKind::kVec) {
        Type c = Type::Float();
        c.from_observable = t.from_observable;
        c.range = t.range;
        parts.assign(t.dim, c);
      } else if (t.is_error()) {
        parts.assign(n, Type::Error());
      } else {
        Error(Code::E0207, target.span, fmt::format("cannot unpack a {}", TypeName(t)));
        parts.assign(n, Type::Error());
      }
      if (parts.size() != n) {
        Error(Code::E0210, target.span,
              fmt::format("{} names on the left but {} values on the right", n, parts.size()));
        parts.assign(n, Type::Error());
      }
      for (size_t i = 0; i < n; ++i) Assign(*target.args[i], parts[i], values[i], st);
      return;
    }
    case ExprKind::kAttribute: {
      const bool self = !target.args.empty() && target.args[0]->kind == ExprKind::kName &&
                        target.args[0]->text == "self";
      Diagnostic& d = Error(Code::E0109, target.span,
                            fmt::format("cannot assign to the attribute `{}`", TextOf(target)));
      if (self)
        d.notes.push_back("a reward function keeps no state between calls: there is no `self`");
      d.helps.push_back(fmt::format("use a local variable, e.g. `{} = ...`", target.text));
      return;
    }
    case ExprKind::kSubscript: AssignComponent(target, t, st); return;
    case ExprKind::kError: return;
    default: Error(Code::E0109, target.span, fmt::format("cannot assign to `{}`", TextOf(target)));
  }
}

// Whether `value` makes a new array (arithmetic, most calls), so that writing
// one of its components changes nothing else. A name, a slice, an attribute,
// a user function's result and the methods that return their receiver
// (`x.float()`, `x.detach()`, `x.squeeze()`, `np.asarray(x)`) share memory
// with another value, which a component assignment would change too.
static bool MakesNewArray(const Expr& value) {
  switch (value.kind) {
    case ExprKind::kBinary:
    case ExprKind::kUnary:
    case ExprKind::kCompare: return true;
    case ExprKind::kCall: {
      const Type& callee = value.args[0]->type;
      if (callee.kind != TypeKind::kBuiltin || callee.builtin == nullptr) return false;
      const Builtin& b = *callee.builtin;
      if (b.library == Library::kMethod && b.op == BuiltinOp::kFloat)
        return std::string_view(b.name) == "clone";
      if (b.op == BuiltinOp::kUnsqueeze || b.op == BuiltinOp::kSqueeze) return false;
      return std::string_view(b.name) != "asarray";
    }
    default: return false;
  }
}

// `v[k] = x` / `v[:, k] = x`: component k of a local vector becomes the scalar x
// (torch and numpy write it in place; here the variable takes the new value).
void Checker::AssignComponent(Expr& target, const Type& t, State& st) {
  auto refuse = [&](const std::string& why) {
    Diagnostic& d = Error(Code::E0109, target.span,
                          fmt::format("cannot assign to the component `{}`", TextOf(target)));
    if (!why.empty()) d.notes.push_back(why);
    d.helps.push_back("build a new vector instead, e.g. with `torch.stack([...], dim=-1)`");
  };
  Expr& base = *target.args[0];
  std::vector<Expr*> idx;
  for (size_t i = 1; i < target.args.size(); ++i) idx.push_back(target.args[i].get());
  while (idx.size() > 1 && (idx[0]->kind == ExprKind::kEllipsis ||
                            (idx[0]->kind == ExprKind::kSlice && !idx[0]->args[0] &&
                             !idx[0]->args[1] && !idx[0]->args[2]))) {
    idx.erase(idx.begin());
  }
  const bool batched = idx.size() + 1 < target.args.size();
  auto var = base.kind == ExprKind::kName ? st.vars.find(base.text) : st.vars.end();
  if (var == st.vars.end()) {
    refuse(base.kind == ExprKind::kName && task_.FindObservable(base.text)
               ? fmt::format("`{}` is the environment's tensor: writing it would change the "
                             "environment",
                             base.text)
               : "only a component of a local vector can be assigned");
    return;
  }
  for (int id : var->second.defs) {
    const Def& def = defs_[id];
    if (def.is_param) {
      refuse(
          fmt::format("`{}` is a parameter: writing it in place changes the caller's value "
                      "(for an observable, the environment's tensor)",
                      base.text));
      return;
    }
    if (def.value == nullptr || !MakesNewArray(*def.value)) {
      refuse(
          fmt::format("`{}` may share its memory with another value (`{}`), which the "
                      "assignment would change too",
                      base.text, def.value ? TextOf(*def.value) : def.name));
      return;
    }
  }
  const Type vec = var->second.type;
  if (vec.is_error() || t.is_error()) return;
  if (vec.kind != TypeKind::kVec) {
    Error(Code::E0207, base.span, fmt::format("a {} has no components", TypeName(vec)));
    return;
  }
  if (idx.size() != 1 || idx[0]->kind == ExprKind::kSlice || idx[0]->kind == ExprKind::kEllipsis) {
    refuse("one component can be assigned, chosen by an integer constant");
    return;
  }
  const Type k = CheckExpr(*idx[0], st);
  if (k.is_error()) return;
  if (k.kind != TypeKind::kInt || !k.constant) {
    Error(Code::E0208, idx[0]->span, "the index of a component must be an integer constant");
    return;
  }
  if (!batched && RefuseEnvIndex(vec, target, *idx[0], /*one=*/true)) return;
  if (*k.constant < -vec.dim || *k.constant >= vec.dim) {
    Error(Code::E0202, idx[0]->span,
          fmt::format("index {} is out of range for a {}", *k.constant, TypeName(vec)));
    return;
  }
  if (!t.is_scalar()) {
    Error(Code::E0201, target.span,
          fmt::format("a component of `{}` is one number, not a {}", base.text, TypeName(t)));
    return;
  }
  for (int id : var->second.defs) defs_[id].used = true;
  Type out = Type::Vec(vec.dim);
  out.from_observable = vec.from_observable || t.from_observable;
  out.range = interval::Union(vec.range, t.range);
  out.elem_bool = vec.elem_bool && t.kind == TypeKind::kBool;
  var->second.type = out;
  target.type = t;
}

Type Checker::ReadName(Expr& e, State& st, bool as_callee) {
  const std::string& name = e.text;
  if (auto it = st.vars.find(name); it != st.vars.end()) {
    for (int id : it->second.defs) {
      defs_[id].used = true;
      if (defs_[id].observable_param) NoteObservableRead(name);
    }
    if (!it->second.definitely) {
      Diagnostic& d =
          Error(Code::E0106, e.span, fmt::format("`{}` may be used before it is assigned", name));
      d.notes.push_back("it is assigned on some paths to this point but not on all");
    }
    return it->second.type;
  }
  if (ctx_ && ctx_->assigned.count(name)) {
    Error(Code::E0106, e.span, fmt::format("`{}` is used before it is assigned", name));
    return Type::Error();
  }
  if (auto it = module_constants_.find(name); it != module_constants_.end()) return it->second;
  // a function of the file hides a module, an imported name or a builtin of
  // the same name, as in Python (`def abs(x): ...` is what `abs(x)` calls)
  if (auto it = functions_.find(name); it != functions_.end()) {
    Type t = Type::Make(TypeKind::kFunction, 0);
    t.name = name;
    t.function = it->second;
    return t;
  }
  if (auto it = aliases_.find(name); it != aliases_.end()) {
    Type t = Type::Make(TypeKind::kModule, 0);
    t.name = std::string(ModuleName(it->second.module)) +
             (it->second.prefix.empty() ? "" : "." + it->second.prefix);
    if (it->second.module == Library::kTorch) torch_style_ = true;
    return t;
  }
  if (auto it = imported_builtins_.find(name); it != imported_builtins_.end()) {
    return BuiltinType(it->second);
  }
  if (const Builtin* b = FindBuiltin(Library::kBuiltins, name)) return BuiltinType(b);
  // task-file expressions call numpy's functions unqualified: norm(x), sqrt(x), clip(x, a, b)
  if (free_names_are_observables_) {
    if (const Builtin* b = FindBuiltin(Library::kNumpy, name == "norm" ? "linalg.norm" : name)) {
      return BuiltinType(b);
    }
  }
  if (const tasks::Observable* o = task_.FindObservable(name)) {
    if (!free_observables_.count(name) && !free_names_are_observables_) {
      free_observables_.insert(name);
      Warn(Code::W0103, e.span, fmt::format("observable `{}` is used but is not a parameter", name))
          .helps.push_back(fmt::format("add `{}` to the function's parameters", name));
    }
    NoteObservableRead(name);
    return ReadObservable(*o, e.span);
  }
  // Isaac Gym's helpers come into a reward's file with `from isaacgym.torch_utils import *`
  // (Eureka's outputs call them without an import): after the task's names, so an
  // observable called `scale` stays the observable
  if (const Builtin* b = FindBuiltin(Library::kIsaacGym, name)) return BuiltinType(b);
  if (name == "self") {
    Error(Code::E0103, e.span, "`self` is not available in a reward function");
    return Type::Error();
  }
  if (!unknown_names_.insert(name).second) return Type::Error();  // reported at its first use
  if (foreign_names_.count(name)) return Type::Error();           // its import is E0105
  Diagnostic& d = Error(Code::E0101, e.span, fmt::format("unknown name `{}`", name));
  if (kForbiddenBuiltins.count(name)) {
    d.notes.push_back(fmt::format("`{}` is Python, but not part of the reward language", name));
    return Type::Error();
  }
  std::vector<std::string> candidates;
  for (const auto& [n, v] : st.vars) candidates.push_back(n);
  if (ctx_) candidates.insert(candidates.end(), ctx_->assigned.begin(), ctx_->assigned.end());
  for (const auto& o : task_.observables) candidates.push_back(o.name);
  for (const auto& [n, f] : functions_) candidates.push_back(n);
  for (const auto& [n, c] : module_constants_) candidates.push_back(n);
  if (as_callee) {
    for (const std::string& b : BuiltinNames(Library::kBuiltins)) candidates.push_back(b);
    for (const std::string& b : BuiltinNames(Library::kIsaacGym)) candidates.push_back(b);
  }
  std::sort(candidates.begin(), candidates.end());
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  AddSuggestions(d, name, candidates, "");
  if (!as_callee) NoteObservables(d);
  return Type::Error();
}

}  // namespace rewardc::compiler::check_internal
