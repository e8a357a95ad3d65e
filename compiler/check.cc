// The checker's entry points and the module level: what comes before any
// function is checked (imports and their aliases, module constants), the
// choice of the entry function, and the helpers every part uses to report.
// (compiler/check_internal.h lists the other files.)
#include "compiler/check.h"

#include <algorithm>
#include <set>

#include "compiler/check_internal.h"
#include "compiler/components.h"

namespace rewardc::compiler {
namespace check_internal {
namespace {

// Entry-point names, in order of preference.
const char* const kEntryNames[] = {"reward_function", "compute_reward", "reward"};

}  // namespace

bool MayBeZeroNonneg(const Type& t) {
  return !t.constant && t.range.lo == 0 && t.range.hi > 0 && t.from_observable;
}

bool SameExpr(const Expr* a, const Expr* b) {
  if (a == nullptr || b == nullptr) return a == b;
  if (a->kind != b->kind || a->text != b->text || a->op != b->op || a->ops != b->ops ||
      a->keywords != b->keywords || a->args.size() != b->args.size() ||
      a->kwargs.size() != b->kwargs.size()) {
    return false;
  }
  if (a->kind == ExprKind::kNumber || a->kind == ExprKind::kBool) {
    if (a->number != b->number) return false;
  }
  if (a->kind == ExprKind::kError) return false;
  for (size_t i = 0; i < a->args.size(); ++i) {
    if (!SameExpr(a->args[i].get(), b->args[i].get())) return false;
  }
  for (size_t i = 0; i < a->kwargs.size(); ++i) {
    if (!SameExpr(a->kwargs[i].get(), b->kwargs[i].get())) return false;
  }
  return true;
}

void CollectAssigned(const Block& block, std::set<std::string>& out) {
  std::function<void(const Expr*)> target = [&](const Expr* e) {
    if (e == nullptr) return;
    if (e->kind == ExprKind::kName) out.insert(e->text);
    if (e->kind == ExprKind::kTuple || e->kind == ExprKind::kList) {
      for (const ExprPtr& a : e->args) target(a.get());
    }
  };
  for (const StmtPtr& s : block) {
    for (const ExprPtr& t : s->targets) target(t.get());
    CollectAssigned(s->body, out);
    CollectAssigned(s->orelse, out);
  }
}

void Checker::InitAliases() {
  aliases_["np"] = {Library::kNumpy, ""};
  aliases_["numpy"] = {Library::kNumpy, ""};
  aliases_["torch"] = {Library::kTorch, ""};
  aliases_["math"] = {Library::kMath, ""};
}

Type Checker::RunExpression(Expr& e) {
  InitAliases();
  free_names_are_observables_ = true;
  State st;
  return CheckExpr(e, st);
}

CheckResult Checker::Run() {
  InitAliases();
  for (const StmtPtr& s : module_.imports) Import(*s);
  for (const StmtPtr& s : module_.other) ModuleStatement(*s);

  std::map<std::string, const Function*> seen;
  for (const auto& fn : module_.functions) {
    // a parameter named twice is a SyntaxError in Python, in helpers too
    std::set<std::string> params;
    for (const Param& p : fn->params) {
      if (!params.insert(p.name).second)
        Error(Code::E0110, p.span, fmt::format("parameter `{}` is declared twice", p.name));
    }
    if (!seen.emplace(fn->name, fn.get()).second) {
      Diagnostic& d = sink_.Emit(Code::E0110, fn->name_span,
                                 fmt::format("function `{}` is defined twice", fn->name));
      d.labels.push_back({seen[fn->name]->name_span, "first defined here"});
    }
    functions_[fn->name] = fn.get();
  }
  if (module_.functions.empty()) {
    for (const StmtPtr& s : module_.other) {
      if (s->kind == StmtKind::kUnsupported && s->text == "class" && !s->methods.empty())
        return result_;  // the class's error names the method that would be the reward
    }
    Diagnostic& d = sink_.Emit(Code::E0107, Span{0, 0}, "no reward function is defined");
    d.helps.push_back("define the reward as `def reward_function(<observables>):`");
    return result_;
  }
  const Function* entry = module_.functions.back().get();
  for (const char* name : kEntryNames) {
    if (functions_.count(name)) {
      entry = functions_[name];
      break;
    }
  }
  result_.entry = entry;
  CheckEntry(*entry);
  // helpers that the reward never calls are still checked, with untyped parameters
  for (const auto& fn : module_.functions) {
    if (fn.get() != entry && !called_.count(fn.get())) CheckQuietly(*fn);
  }
  return result_;
}

Diagnostic& Checker::Warn(Code code, Span span, std::string message) {
  // (past the budget the checking stopped: what it would warn about is unknown)
  if (!options_.warnings || (ctx_ && ctx_->quiet) || quiet_warnings_ > 0 || over_budget_) {
    scratch_ = Diagnostic{};
    return scratch_;
  }
  if (!unrolled_warnings_.empty() && DependsOnValues(code)) {
    const WarningKey key{code, span.begin, span.end, message};
    for (UnrolledWarnings& loop : unrolled_warnings_) loop.this_iteration.insert(key);
  }
  return sink_.Emit(code, span, std::move(message));
}

bool Checker::DependsOnValues(Code code) {
  switch (code) {
    case Code::W0201:
    case Code::W0202:
    case Code::W0203:
    case Code::W0204:
    case Code::W0205:
    case Code::W0302: return true;
    default: return false;
  }
}

std::string Checker::ObservableList() const {
  std::string s;
  for (const tasks::Observable& o : task_.observables) {
    s += (s.empty() ? "" : ", ") + fmt::format("`{}`", o.name);
  }
  return s;
}

Type Checker::ObservableType(const tasks::Observable& o) const {
  Type t = o.kind == tasks::ObsKind::kScalar   ? Type::Float()
           : o.kind == tasks::ObsKind::kMatrix ? Type::Mat(o.rows, o.cols)
                                               : Type::Vec(o.dim);
  t.unit_norm = o.kind == tasks::ObsKind::kQuaternion;
  if (t.unit_norm) t.range = Range{-1, 1};
  t.from_observable = true;
  return t;
}

void Checker::NoteObservables(Diagnostic& d) {
  if (listed_observables_) return;
  listed_observables_ = true;
  d.notes.push_back("the task's observables are " + ObservableList());
}

void Checker::NoteObservableRead(const std::string& name) {
  if (std::find(read_obs_.begin(), read_obs_.end(), name) == read_obs_.end()) {
    read_obs_.push_back(name);
  }
}

// The modules that define Isaac Gym's helpers (isaacgym, IsaacGymEnvs, and
// IsaacGymEnvs' tasks importing from their own package).
static const std::set<std::string> kHelperModules = {
    "isaacgym.torch_utils", "isaacgymenvs.utils.torch_jit_utils", "utils.torch_jit_utils"};

void Checker::Import(const Stmt& s) {
  for (size_t i = 0; i < s.names.size(); ++i) {
    std::string path = s.kind == StmtKind::kImport ? s.names[i] : s.text + "." + s.names[i];
    const std::string root = s.kind == StmtKind::kImport
                                 ? s.names[i].substr(0, s.names[i].find('.'))
                                 : s.text.substr(0, s.text.find('.'));
    if (root == "typing" || root == "__future__") continue;  // annotations only
    // Isaac Gym's helpers from the modules that define them: they are builtins
    // (called by bare name without an import too)
    if (s.kind == StmtKind::kFromImport && kHelperModules.count(s.text)) {
      if (s.names[i] == "*") continue;
      if (const Builtin* b = FindBuiltin(Library::kIsaacGym, s.names[i])) {
        imported_builtins_[s.aliases[i]] = b;
        continue;
      }
      Diagnostic& d = Error(Code::E0102, s.name_spans[i],
                            fmt::format("`{}.{}` is not one of the Isaac Gym helpers rewardc has",
                                        s.text, s.names[i]));
      AddSuggestions(d, s.names[i], BuiltinNames(Library::kIsaacGym), "");
      continue;
    }
    Library m;
    if (!ModuleFromName(root, &m)) {
      if (s.kind == StmtKind::kFromImport && i > 0) continue;  // one report per `from` line
      ForeignImport(s, i, root);
      continue;
    }
    if (s.names[i] == "*") {
      Error(Code::E0105, s.name_spans[i], "`from ... import *` is not supported; import names");
      continue;
    }
    // the dotted path below the root module
    std::string rest = path.size() > root.size() ? path.substr(root.size() + 1) : "";
    if (s.kind == StmtKind::kImport && s.aliases[i] == root && s.names[i] != root) {
      rest = "";  // `import numpy.linalg` binds `numpy`
    }
    if (!rest.empty() && !IsSubmodule(m, rest)) {
      if (const Builtin* b = FindBuiltin(m, rest)) {
        imported_builtins_[s.aliases[i]] = b;
        continue;
      }
      Diagnostic& d = Error(Code::E0102, s.name_spans[i],
                            fmt::format("`{}.{}` is not in the builtin table", root, rest));
      AddSuggestions(d, rest, BuiltinNames(m), std::string(ModuleName(m)) + ".");
      continue;
    }
    aliases_[s.aliases[i]] = {m, rest};
  }
}

void Checker::ForeignImport(const Stmt& s, size_t i, const std::string& root) {
  // the names the statement binds: `os` for `import os.path`, each name of a `from` line
  std::vector<std::string> bound;
  if (s.kind == StmtKind::kImport) {
    bound.push_back(s.aliases[i]);
  } else {
    bound = s.aliases;
  }
  // a bound name is used when it occurs outside the import lines (conservatively: any
  // occurrence as a word, so nothing that reads the module passes as unused)
  static const auto outside_imports = [](const Checker& c) {
    std::map<std::string, int> count = IdentifierCounts(c.src_.text());
    for (const StmtPtr& imp : c.module_.imports) {
      for (const auto& [name, n] : IdentifierCounts(c.src_.Text(imp->span))) count[name] -= n;
    }
    return count;
  };
  if (!import_uses_) import_uses_ = outside_imports(*this);
  std::string used;
  for (const std::string& name : bound) {
    if (auto it = import_uses_->find(name); it != import_uses_->end() && it->second > 0) {
      used = name;
      break;
    }
  }
  const Span where = s.kind == StmtKind::kFromImport ? s.module_span : s.name_spans[i];
  if (!used.empty()) {
    foreign_names_.insert(bound.begin(), bound.end());  // their uses add nothing to this error
    Diagnostic& d =
        Error(Code::E0105, where, fmt::format("`{}` cannot be imported in a reward", root));
    d.notes.push_back("only `numpy`, `torch` and `math` are available");
    if (used != root) d.notes.push_back(fmt::format("the reward uses `{}` from it", used));
    return;
  }
  Diagnostic& d =
      Warn(Code::W0105, where, fmt::format("`{}` is imported but never used; it is ignored", root));
  d.notes.push_back(
      "only `numpy`, `torch` and `math` are available; a reward that used it would be E0105");
  d.helps.push_back("remove the import");
}

void Checker::ModuleStatement(Stmt& s) {
  // module-level constants: NAME = <constant expression>
  if (s.kind == StmtKind::kAssign && s.targets.size() == 1 &&
      s.targets[0]->kind == ExprKind::kName) {
    State empty;
    const Type t = CheckExpr(*s.value, empty);
    if (t.is_error()) return;
    if (t.is_scalar() && t.constant) {
      module_constants_[s.targets[0]->text] = t;
      return;
    }
    Error(Code::E0208, s.value->span, "a module-level value must be a numeric constant");
    return;
  }
  if (s.kind == StmtKind::kPass || s.kind == StmtKind::kError) return;
  if (s.kind == StmtKind::kUnsupported && s.text == "class" && !s.names.empty()) {
    // a reward written as a method of an environment class (a Text2Reward or legged_gym
    // habit): the class, by name, and the method that would be the reward
    Diagnostic& d = Error(
        Code::E0301, Join(s.keyword, s.name_spans[0]),
        fmt::format("`class {}` is not part of the language: a reward is a function of the "
                    "task's observables, not a method of an object",
                    s.names[0]));
    const Function* method = nullptr;
    for (const char* name : kEntryNames) {
      for (const auto& m : s.methods) {
        if (!method && m->name == name) method = m.get();
      }
    }
    if (!method && !s.methods.empty()) method = s.methods.back().get();
    if (method) {
      d.labels.push_back({method->name_span, "the reward would be this method"});
      d.helps.push_back(fmt::format(
          "write `{}` as a top-level `def` whose parameters are the observables it reads "
          "(no `self`)",
          method->name));
    }
    return;
  }
  if (s.kind == StmtKind::kExpr && s.value && s.value->kind == ExprKind::kString)
    return;  // docstring
  Diagnostic& d = Error(Code::E0301, s.span,
                        "statements at the top level of the file are not part of the language");
  d.notes.push_back("the file holds imports, constants and `def` functions only");
}

void Checker::AddSuggestions(Diagnostic& d, std::string_view name,
                             const std::vector<std::string>& candidates,
                             const std::string& prefix) {
  if (sink_.Dropped(d)) return;  // a repeat: its first report has the suggestions
  std::vector<std::string> close = Suggest(name, candidates);
  if (close.empty()) return;
  std::string s;
  for (size_t i = 0; i < close.size(); ++i) {
    s += (i == 0 ? "" : i + 1 == close.size() ? " or " : ", ") + Quote(prefix + close[i]);
  }
  d.helps.push_back("did you mean " + s + "?");
}

}  // namespace check_internal

using check_internal::Checker;

Type CheckExpression(Expr& expr, const SourceFile& source, const tasks::TaskSpec& task,
                     DiagnosticSink& sink) {
  static Module empty;
  static const CheckOptions options;
  Checker checker(empty, source, task, sink, options);
  return checker.RunExpression(expr);
}

CheckResult Check(Module& module, const SourceFile& source, const tasks::TaskSpec& task,
                  DiagnosticSink& sink, const CheckOptions& options) {
  Checker checker(module, source, task, sink, options);
  return checker.Run();
}

}  // namespace rewardc::compiler
