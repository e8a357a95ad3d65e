#include "compiler/check.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <utility>

#include <fmt/format.h>

#include "compiler/builtins.h"
#include "compiler/components.h"
#include "compiler/fold.h"

namespace rewardc::compiler {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Quote(std::string_view s) { return fmt::format("`{}`", s); }

// An integer constant as a long when it is exact in a double (|v| < 2^53);
// nothing for larger ones, inf and NaN (which folding huge ints can give),
// whose conversion would be undefined.
std::optional<long> ExactLong(double v) {
  if (!(std::fabs(v) < 9007199254740992.0)) return std::nullopt;
  return static_cast<long>(v);
}

// Entry-point names, in order of preference.
const char* const kEntryNames[] = {"reward_function", "compute_reward", "reward"};

// Python names that exist but are outside the language (I/O, reflection).
const std::set<std::string> kForbiddenBuiltins = {
    "print",   "open",    "input",   "eval",       "exec",      "compile", "__import__", "getattr",
    "setattr", "globals", "locals",  "vars",       "exit",      "quit",    "breakpoint", "help",
    "dir",     "id",      "type",    "isinstance", "range",     "list",    "dict",       "tuple",
    "set",     "map",     "filter",  "zip",        "enumerate", "sorted",  "reversed",   "int",
    "str",     "hasattr", "delattr", "object",     "super",     "iter",    "next"};

// A place where a variable receives a value.
struct Def {
  std::string name;
  Span span;
  const Expr* value = nullptr;  // the assigned expression (null for params, loops, unpacking)
  bool used = false;
  bool is_param = false;
  bool observable_param = false;
};

struct Var {
  Type type;
  bool definitely = true;  // assigned on every path to here
  std::vector<int> defs;   // definitions that may reach here
};

struct State {
  std::map<std::string, Var> vars;
  bool returned = false;
};

// Per function being checked.
struct FnContext {
  const Function* fn = nullptr;
  std::set<std::string> assigned;  // every name assigned anywhere in the body
  std::vector<Type> returns;
  const Stmt* last_return = nullptr;
  std::map<std::string, std::vector<int>> defs_at_last_return;
  bool quiet = false;  // helpers checked without call-site types
};

// --- ranges (interval arithmetic, for warnings) -----------------------------

Range Full() { return Range{}; }
Range Sanitize(Range r) {
  if (std::isnan(r.lo) || std::isnan(r.hi) || r.lo > r.hi) return Full();
  return r;
}
Range AddR(Range a, Range b) { return Sanitize({a.lo + b.lo, a.hi + b.hi}); }
Range NegR(Range a) { return Range{-a.hi, -a.lo}; }
Range MulR(Range a, Range b) {
  const double c[] = {a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi};
  for (double x : c) {
    if (std::isnan(x)) return Full();
  }
  return Range{*std::min_element(c, c + 4), *std::max_element(c, c + 4)};
}
Range DivR(Range a, Range b) {
  if (b.lo <= 0 && b.hi >= 0) return Full();
  return MulR(a, Range{1 / b.hi, 1 / b.lo});
}
Range Union(Range a, Range b) { return Range{std::min(a.lo, b.lo), std::max(a.hi, b.hi)}; }
Range AbsR(Range a) {
  if (a.lo >= 0) return a;
  if (a.hi <= 0) return NegR(a);
  return Range{0, std::max(-a.lo, a.hi)};
}
Range Monotone(Range a, double (*f)(double)) { return Sanitize({f(a.lo), f(a.hi)}); }

// A non-negative value that is zero in some states: the typical divisor that
// needs an epsilon.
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

// Names assigned anywhere in a block (for "used before assignment").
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

class Checker {
 public:
  Checker(Module& module, const SourceFile& src, const tasks::TaskSpec& task, DiagnosticSink& sink,
          const CheckOptions& options)
      : module_(module), src_(src), task_(task), sink_(sink), options_(options) {}

  // the conventional aliases work without an import, as in the paper's prompts
  void InitAliases() {
    aliases_["np"] = {Library::kNumpy, ""};
    aliases_["numpy"] = {Library::kNumpy, ""};
    aliases_["torch"] = {Library::kTorch, ""};
    aliases_["math"] = {Library::kMath, ""};
  }

  // One task-file expression: observables are free names, without W0103.
  Type RunExpression(Expr& e) {
    InitAliases();
    free_names_are_observables_ = true;
    State st;
    return CheckExpr(e, st);
  }

  CheckResult Run() {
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

 private:
  struct Alias {
    Library module;
    std::string prefix;  // "linalg" for `import numpy.linalg as la`
  };

  Diagnostic& Warn(Code code, Span span, std::string message) {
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

  // Warnings about what a value is (zero, constant, always true, code after
  // a return that a condition makes certain). In a loop being unrolled, the
  // loop variable is a different constant in each iteration, so such a
  // warning holds for the loop only when every iteration raises it: `x * j`
  // is not "multiplied by zero" because j is 0 in the first iteration.
  static bool DependsOnValues(Code code) {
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
  using WarningKey = std::tuple<Code, uint32_t, uint32_t, std::string>;
  struct UnrolledWarnings {
    std::map<WarningKey, int> iterations;  // how many iterations raised each
    std::set<WarningKey> this_iteration;
  };
  Diagnostic& Error(Code code, Span span, std::string message) {
    return sink_.Emit(code, span, std::move(message));
  }
  std::string TextOf(const Expr& e) const { return std::string(src_.Text(e.span)); }

  std::string ObservableList() const {
    std::string s;
    for (const tasks::Observable& o : task_.observables) {
      s += (s.empty() ? "" : ", ") + fmt::format("`{}`", o.name);
    }
    return s;
  }

  Type ObservableType(const tasks::Observable& o) const {
    Type t = o.kind == tasks::ObsKind::kScalar ? Type::Float() : Type::Vec(o.dim);
    t.unit_norm = o.kind == tasks::ObsKind::kQuaternion;
    if (t.unit_norm) t.range = Range{-1, 1};
    t.from_observable = true;
    return t;
  }

  // The list of observables, once per file (later diagnostics would only repeat it).
  void NoteObservables(Diagnostic& d) {
    if (listed_observables_) return;
    listed_observables_ = true;
    d.notes.push_back("the task's observables are " + ObservableList());
  }

  void NoteObservableRead(const std::string& name) {
    if (std::find(read_obs_.begin(), read_obs_.end(), name) == read_obs_.end()) {
      read_obs_.push_back(name);
    }
  }

  // --- module level ---

  void Import(const Stmt& s) {
    for (size_t i = 0; i < s.names.size(); ++i) {
      std::string path = s.kind == StmtKind::kImport ? s.names[i] : s.text + "." + s.names[i];
      const std::string root = s.kind == StmtKind::kImport
                                   ? s.names[i].substr(0, s.names[i].find('.'))
                                   : s.text.substr(0, s.text.find('.'));
      if (root == "typing" || root == "__future__") continue;  // annotations only
      Library m;
      if (!ModuleFromName(root, &m)) {
        const Span where = s.kind == StmtKind::kFromImport ? s.module_span : s.name_spans[i];
        if (s.kind == StmtKind::kFromImport && i > 0) continue;  // one report per `from` line
        Diagnostic& d =
            Error(Code::E0105, where, fmt::format("`{}` cannot be imported in a reward", root));
        d.notes.push_back("only `numpy`, `torch` and `math` are available");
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

  void ModuleStatement(Stmt& s) {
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
    if (s.kind == StmtKind::kExpr && s.value && s.value->kind == ExprKind::kString)
      return;  // docstring
    Diagnostic& d = Error(Code::E0301, s.span,
                          "statements at the top level of the file are not part of the language");
    d.notes.push_back("the file holds imports, constants and `def` functions only");
  }

  // --- functions ---

  void CheckEntry(const Function& fn) {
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
        t = ObservableType(*o);
        observable = true;
      } else if (p.default_value) {
        t = CheckExpr(*p.default_value, st);
      } else {
        Diagnostic& d =
            Error(Code::E0104, p.span,
                  fmt::format("parameter `{}` is not an observable of {}", p.name, task_.id));
        std::vector<std::string> names;
        for (const auto& o : task_.observables) names.push_back(o.name);
        AddSuggestions(d, p.name, names, "");
        NoteObservables(d);
        t = Type::Error();
      }
      BindParam(st, p, t, observable);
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
      errors_inside =
          errors_inside || (d.severity == Severity::kError && d.span.begin >= fn.span.begin &&
                            d.span.begin < fn.span.end);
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
    result_.torch_style = torch_style_;
    if (sink_.error_count() == 0) WarnUnreadGoalObservables(fn);
    ctx_ = saved;
  }

  void CheckQuietly(const Function& fn) {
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

  void BindParam(State& st, const Param& p, const Type& t, bool observable) {
    Def def;
    def.name = p.name;
    def.span = p.span;
    def.is_param = true;
    def.observable_param = observable;
    def.used = t.is_error() && !observable;  // no warning for parameters already in error
    const int id = NewDef(std::move(def));
    st.vars[p.name] = Var{t, true, {id}};
  }

  // A helper function called from the reward: checked at each call site with the argument types.
  Type CallUser(const Function& fn, Expr& call, const std::vector<Type>& args) {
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
      Diagnostic& d =
          Error(Code::E0206, call.span,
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

  // --- definitions and uses ---

  int NewDef(Def def) {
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

  // The task's success formulas name the observables its goals depend on
  // (the target, the velocity to track); a reward that never reads one of
  // them cannot tell the policy where the goal is.
  void WarnUnreadGoalObservables(const Function& fn) {
    std::set<std::string> named;
    for (const tasks::Goal& g : task_.goals) {
      const std::string& f = g.formula;
      for (size_t i = 0; i < f.size();) {
        if (std::isalpha(static_cast<unsigned char>(f[i])) || f[i] == '_') {
          size_t j = i;
          while (j < f.size() && (std::isalnum(static_cast<unsigned char>(f[j])) || f[j] == '_'))
            ++j;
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

  // After errors, parts of the function were not checked (a rejected construct,
  // text the parser skipped): a name that occurs there is not "unused".
  void MarkTextualUses(const Function& fn) {
    const std::string_view text = src_.Text(fn.span);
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
    std::map<std::string, int> defs_seen;
    for (const Def& d : defs_) ++defs_seen[d.name];
    for (Def& d : defs_) {
      if (!d.used && count[d.name] > defs_seen[d.name]) d.used = true;
    }
  }

  void ReportUnused(bool params) {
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

  void Assign(Expr& target, const Type& t, const Expr* value, State& st) {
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
            for (size_t i = 0; i < n && i < value->args.size(); ++i)
              values[i] = value->args[i].get();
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
      case ExprKind::kSubscript: {
        Diagnostic& d = Error(Code::E0109, target.span,
                              fmt::format("cannot assign to the component `{}`", TextOf(target)));
        d.helps.push_back("build a new vector instead, e.g. with `np.array([...])`");
        return;
      }
      case ExprKind::kError: return;
      default:
        Error(Code::E0109, target.span, fmt::format("cannot assign to `{}`", TextOf(target)));
    }
  }

  // Reads a name; reports unknown names with suggestions.
  Type ReadName(Expr& e, State& st, bool as_callee) {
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
        Warn(Code::W0103, e.span,
             fmt::format("observable `{}` is used but is not a parameter", name))
            .helps.push_back(fmt::format("add `{}` to the function's parameters", name));
      }
      NoteObservableRead(name);
      return ObservableType(*o);
    }
    if (name == "self") {
      Error(Code::E0103, e.span, "`self` is not available in a reward function");
      return Type::Error();
    }
    if (!unknown_names_.insert(name).second) return Type::Error();  // reported at its first use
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
    }
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    AddSuggestions(d, name, candidates, "");
    if (!as_callee) NoteObservables(d);
    return Type::Error();
  }

  void AddSuggestions(Diagnostic& d, std::string_view name,
                      const std::vector<std::string>& candidates, const std::string& prefix) {
    if (sink_.Dropped(d)) return;  // a repeat: its first report has the suggestions
    std::vector<std::string> close = Suggest(name, candidates);
    if (close.empty()) return;
    std::string s;
    for (size_t i = 0; i < close.size(); ++i) {
      s += (i == 0 ? "" : i + 1 == close.size() ? " or " : ", ") + Quote(prefix + close[i]);
    }
    d.helps.push_back("did you mean " + s + "?");
  }

  static Type BuiltinType(const Builtin* b) {
    if (b->rule == ShapeRule::kConstant) return Type::Constant(ConstantValue(b->op));
    Type t = Type::Make(TypeKind::kBuiltin, 0);
    t.builtin = b;
    return t;
  }

  // --- statements ---

  void CheckBlock(const Block& block, State& st) {
    for (const StmtPtr& s : block) {
      if (over_budget_) return;
      if (st.returned) {
        Warn(Code::W0302, s->span, "this code is never run: it follows a `return`");
        return;
      }
      CheckStmt(*s, st);
    }
  }

  void CheckStmt(Stmt& s, State& st) {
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

  void CheckFor(Stmt& s, State& st) {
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

  State Merge(State a, State b, Span at) {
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

  Type JoinTypes(const Type& a, const Type& b, Span at, const std::string& name = "") {
    if (a.is_error() || b.is_error()) return Type::Error();
    Type out;
    if (a.is_scalar() && b.is_scalar()) {
      out = a.kind == b.kind ? a : Type::Float();
    } else if (a.kind == TypeKind::kVec && b.kind == TypeKind::kVec && a.dim == b.dim) {
      out = a;
      out.unit_norm = a.unit_norm && b.unit_norm;
      out.elem_bool = a.elem_bool && b.elem_bool;
    } else if (a.kind == b.kind && a.kind != TypeKind::kVec && a.kind != TypeKind::kTuple) {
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
    out.range = Union(a.range, b.range);
    out.from_observable = a.from_observable || b.from_observable;
    return out;
  }

  void RequireScalarCondition(const Type& t, const Expr& e, const char* what) {
    if (t.is_error() || t.is_scalar()) return;
    Diagnostic& d = Error(Code::E0209, e.span,
                          fmt::format("{} must be one truth value, not a {}", what, TypeName(t)));
    if (t.kind == TypeKind::kVec)
      d.helps.push_back("reduce it first, e.g. `np.all(...)` or `np.any(...)`");
  }

  void ValidateReturn(const Type& t, const Stmt& s) {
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
    if (t.kind == TypeKind::kNone) {
      Error(Code::E0205, span, "`return` without a value: the reward must be a number");
      return;
    }
    Diagnostic& d =
        Error(Code::E0205, span,
              fmt::format("the reward must be a scalar, but this is a {}", TypeName(t)));
    if (t.kind == TypeKind::kVec)
      d.helps.push_back("reduce it, e.g. with `np.sum(...)` or `np.linalg.norm(...)`");
    if (t.kind == TypeKind::kTuple)
      d.notes.push_back("a pair must be `total, {\"name\": term, ...}`");
  }

  // --- components ---

  void Components(const FnContext& ctx) {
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
        if (!again)
          result_.components.push_back({dict.args[i]->text, dict.args[i + 1]->span, false});
      }
      value = value->args[0].get();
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
             fmt::format(
                 "`{}` is subtracted from the reward, but {} allows only positive components",
                 c.name, task_.id))
            .helps.push_back(
                "turn the penalty into a bonus, e.g. `w / (1 + x)` instead of `- w * x`");
      }
    }
  }

  // A dict key is a component name: it must follow the rule of
  // compiler/components.h (one line of visible text, at most 64 characters).
  void CheckComponentName(const Expr& key) {
    const std::string problem = ComponentNameProblem(key.text);
    if (problem.empty()) return;
    Diagnostic& d = Error(Code::E0111, key.span,
                          fmt::format("the component name {} {}", QuotedName(key.text), problem));
    d.helps.push_back(
        fmt::format("name components with one line of visible text, at most {} characters, e.g. "
                    "\"distance\" or \"upright bonus\"",
                    kMaxComponentNameLength));
  }

  // --- expressions ---

  Type CheckExpr(Expr& e, State& st, bool as_callee = false) {
    if (OverBudget(e.span)) return e.type = Type::Error();
    e.type = CheckExprInner(e, st, as_callee);
    return e.type;
  }

  // Counts one checked expression; past kMaxCheckedExpressions reports once
  // (at the outermost loop being unrolled) and stops all further checking.
  bool OverBudget(Span at) {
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

  Type CheckExprInner(Expr& e, State& st, bool as_callee) {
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
        if (!a.is_numeric() || !b.is_numeric()) {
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
        out.range = Union(a.range, b.range);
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

  // `np.linalg.norm`, `x.sum`, `self.actions`, `torch.normtorch.norm`
  Type CheckAttribute(Expr& e, State& st) {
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
    if (b.is_numeric()) {
      if (const Builtin* f = FindBuiltin(Library::kMethod, e.text)) {
        Type t = Type::Make(TypeKind::kBuiltin, 0);
        t.builtin = f;
        t.elems.push_back(b);  // the receiver
        return t;
      }
      if (e.text == "T" || e.text == "real") return b;
      Diagnostic& d =
          Error(Code::E0102, e.span,
                fmt::format("a {} has no method or attribute `{}`", TypeName(b), e.text));
      AddSuggestions(d, e.text, BuiltinNames(Library::kMethod), "");
      return Type::Error();
    }
    Error(Code::E0207, e.span, fmt::format("a {} has no attribute `{}`", TypeName(b), e.text));
    return Type::Error();
  }

  Type CheckCall(Expr& e, State& st) {
    Expr& callee = *e.args[0];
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

  Type CheckUnary(Expr& e, State& st) {
    const Type t = CheckExpr(*e.args[0], st);
    if (t.is_error()) return t;
    if (e.op == Op::kInvert) {
      if (t.kind == TypeKind::kBool || (t.kind == TypeKind::kVec && t.elem_bool)) return t;
      Error(Code::E0207, e.span,
            fmt::format("`~` applies to truth values, not to a {}", TypeName(t)));
      return Type::Error();
    }
    if (!t.is_numeric()) {
      Error(Code::E0207, e.span, fmt::format("cannot negate a {}", TypeName(t)));
      return Type::Error();
    }
    Type out = t;
    if (out.kind == TypeKind::kBool) out = Type::Float(), out.from_observable = t.from_observable;
    out.elem_bool = false;
    out.unit_norm = false;
    if (e.op == Op::kNeg) {
      out.range = NegR(t.range);
      if (t.constant) out.constant = -*t.constant;
    } else {
      out.range = t.range;
      out.constant = t.constant;
    }
    return out;
  }

  // Broadcast shape of two numeric operands; reports vecN vs vecM.
  Type Broadcast(const Type& a, const Type& b, Span span, const std::string& what) {
    if (a.kind == TypeKind::kVec && b.kind == TypeKind::kVec && a.dim != b.dim) {
      Error(
          Code::E0201, span,
          fmt::format("{}: a {} and a {} have different lengths", what, TypeName(a), TypeName(b)));
      return Type::Error();
    }
    Type out = a.kind == TypeKind::kVec   ? Type::Vec(a.dim)
               : b.kind == TypeKind::kVec ? Type::Vec(b.dim)
                                          : Type::Float();
    if (a.kind == TypeKind::kInt && b.kind == TypeKind::kInt) out = Type::Make(TypeKind::kInt, 0);
    out.from_observable = a.from_observable || b.from_observable;
    return out;
  }

  Type BinaryType(Op op, const Type& a, const Type& b, const Expr& lhs, const Expr& rhs, Span span,
                  const Expr* whole = nullptr) {
    if (a.is_error() || b.is_error()) return Type::Error();
    const char* sym = OpText(op);
    if (op == Op::kLShift || op == Op::kRShift) {
      Error(Code::E0305, span, fmt::format("`{}` is not part of the language", sym));
      return Type::Error();
    }
    if (!a.is_numeric() || !b.is_numeric()) {
      Diagnostic& d =
          Error(Code::E0207, span,
                fmt::format("`{}` cannot combine a {} and a {}", sym, TypeName(a), TypeName(b)));
      if (a.kind == TypeKind::kTuple || b.kind == TypeKind::kTuple) {
        d.helps.push_back("write a vector as `np.array([...])`");
      }
      return Type::Error();
    }
    if (op == Op::kBitAnd || op == Op::kBitOr || op == Op::kBitXor) {
      const bool abool = a.kind == TypeKind::kBool || (a.kind == TypeKind::kVec && a.elem_bool);
      const bool bbool = b.kind == TypeKind::kBool || (b.kind == TypeKind::kVec && b.elem_bool);
      if (!abool || !bbool) {
        Error(Code::E0207, span,
              fmt::format("`{}` applies to truth values (comparisons), not to a {} and a {}", sym,
                          TypeName(a), TypeName(b)));
        return Type::Error();
      }
      Type out = Broadcast(a, b, span, fmt::format("`{}`", sym));
      if (out.is_error()) return out;
      if (out.kind == TypeKind::kVec)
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
      case Op::kAdd: out.range = AddR(a.range, b.range); break;
      case Op::kSub: out.range = AddR(a.range, NegR(b.range)); break;
      case Op::kMul: out.range = MulR(a.range, b.range); break;
      case Op::kDiv: out.range = DivR(a.range, b.range); break;
      case Op::kPow:
        if (b.constant && std::floor(*b.constant) == *b.constant &&
            std::fmod(*b.constant, 2) == 0 && *b.constant > 0) {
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
        Warn(Code::W0203, span,
             fmt::format("`{}` is multiplied by zero", TextOf(zero_a ? rhs : lhs)))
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

  Type CheckCompare(Expr& e, State& st) {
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
      if (!a.is_numeric() || !b.is_numeric()) {
        Error(Code::E0207, Join(e.args[i]->span, e.args[i + 1]->span),
              fmt::format("cannot compare a {} and a {}", TypeName(a), TypeName(b)));
        return Type::Error();
      }
      Type pair = Broadcast(a, b, e.span, fmt::format("`{}`", OpText(op)));
      if (pair.is_error()) return pair;
      if (pair.kind == TypeKind::kVec) {
        if (e.ops.size() > 1) {
          Error(Code::E0209, e.span,
                "a chained comparison needs scalars; compare vectors one pair at a time");
          return Type::Error();
        }
        out = Type::Vec(pair.dim);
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

  // x[k], x[a:b], x[:, k], x[..., a:b]
  Type CheckSubscript(Expr& e, State& st) {
    const Type base = CheckExpr(*e.args[0], st);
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
      Diagnostic& d =
          Error(Code::E0207, e.span, fmt::format("a {} cannot be indexed", TypeName(base)));
      if (base.is_scalar() && e.args[0]->kind == ExprKind::kName) {
        d.notes.push_back(fmt::format("`{}` is one number per environment", e.args[0]->text));
      }
      return Type::Error();
    }
    const long n = base.dim;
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
      // Python's slice clamping
      auto clamp = [&](long v, bool is_given, long dflt) {
        if (!is_given) return dflt;
        if (v < 0) v += n;
        return std::clamp(v, step > 0 ? 0L : -1L, step > 0 ? n : n - 1);
      };
      const long lo = clamp(bounds[0], given[0], step > 0 ? 0 : n - 1);
      const long hi = clamp(bounds[1], given[1], step > 0 ? n : -1);
      long count = 0;
      for (long k = lo; step > 0 ? k < hi : k > hi; k += step) ++count;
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

  // --- builtin calls ---

  Type CheckBuiltin(const Builtin& b, const Type* receiver, Expr& call, std::vector<Type> args) {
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
          args[i].is_numeric() ||
          (b.rule == ShapeRule::kArray && args[i].kind == TypeKind::kTuple) ||
          (b.rule == ShapeRule::kFill && args[i].kind == TypeKind::kTuple) ||
          (b.rule == ShapeRule::kPySum && args[i].kind == TypeKind::kTuple) ||
          (b.rule == ShapeRule::kLen && args[i].kind == TypeKind::kTuple) ||
          (b.op == BuiltinOp::kFloat && args[i].kind == TypeKind::kString) ||
          (b.rule == ShapeRule::kReduce && i == 1 && args[i].kind == TypeKind::kNone);
      if (!numeric_ok) {
        Error(Code::E0207, ArgSpan(call, receiver, i),
              fmt::format("`{}` cannot take a {}", name, TypeName(args[i])));
        return Type::Error();
      }
    }
    auto from_obs = [&] {
      bool any = false;
      for (const Type& t : args) any = any || t.from_observable;
      return any;
    };
    switch (b.rule) {
      case ShapeRule::kElementwise1: {
        const Type& x = args[0];
        if (b.op == BuiltinOp::kFloat && x.kind == TypeKind::kString) {
          const std::string& s = call.args[1]->text;
          if (s == "inf" || s == "+inf" || s == "infinity") return Type::Constant(kInf);
          if (s == "-inf" || s == "-infinity") return Type::Constant(-kInf);
          if (s == "nan") return Type::Constant(std::nan(""));
          Error(Code::E0207, call.span,
                "`float` of a string is only supported for \"inf\" and \"nan\"");
          return Type::Error();
        }
        Type out = x.kind == TypeKind::kVec ? Type::Vec(x.dim) : Type::Float();
        const bool to_bool = b.op == BuiltinOp::kIsNan || b.op == BuiltinOp::kIsInf ||
                             b.op == BuiltinOp::kIsFinite || b.op == BuiltinOp::kLogicalNot ||
                             b.op == BuiltinOp::kBool;
        if (to_bool) {
          if (out.kind == TypeKind::kVec)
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
      case ShapeRule::kElementwise2: {
        Type out = Broadcast(args[0], args[1], call.span, Quote(name));
        if (out.is_error()) return out;
        if (out.kind == TypeKind::kInt) out.kind = TypeKind::kFloat;
        const bool logical = b.op == BuiltinOp::kLogicalAnd || b.op == BuiltinOp::kLogicalOr ||
                             b.op == BuiltinOp::kLogicalXor;
        if (logical) {
          if (out.kind == TypeKind::kVec)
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
          if (args[0].kind != TypeKind::kVec && args[1].kind == TypeKind::kVec) {
            Error(Code::E0201, call.span,
                  fmt::format("`{}` of a scalar cannot be filled with a {}", name,
                              TypeName(args[1])));
            return Type::Error();
          }
          out = args[0].kind == TypeKind::kVec ? Type::Vec(args[0].dim) : Type::Float();
          out.range = args[1].range;
        }
        if (args[0].is_scalar() && args[1].is_scalar() && args[0].constant && args[1].constant) {
          const double v = FoldBinaryBuiltin(b.op, *args[0].constant, *args[1].constant);
          out.constant = v;
          out.range = std::isnan(v) ? Range{} : Range{v, v};
        }
        return out;
      }
      case ShapeRule::kElementwise3: {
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
          out.range = Union(args[1].range, args[2].range);
          out.from_observable = from_obs();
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
        Type out = args[0].kind == TypeKind::kVec ? Type::Vec(args[0].dim) : Type::Float();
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
        out.range = Sanitize(out.range);
        out.from_observable = args[0].from_observable;
        if (have_lo && have_hi && lo.constant && hi.constant && *lo.constant > *hi.constant) {
          Warn(Code::W0201, call.span,
               fmt::format("`{}` has its lower bound above its upper bound", name));
        }
        return out;
      }
      case ShapeRule::kReduce: {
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
              Error(Code::E0208, ArgSpan(call, receiver, 1),
                    "the axis must be an integer constant");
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
        if (has_axis && axis) {
          const bool batched_lib = b.library == Library::kTorch || torch_style_ ||
                                   (b.library == Library::kMethod && torch_style_);
          const double a = *axis;
          const bool ok = a == -1 || (batched_lib ? a == 1 : a == 0);
          if (!ok) {
            Diagnostic& d = Error(Code::E0204, axis_span,
                                  fmt::format("`{}` over axis {} is not supported", name, a));
            if (a == 0 && batched_lib) {
              d.notes.push_back(
                  "in batched (torch-style) code, axis 0 is the batch of environments");
            }
            d.helps.push_back("reduce over the vector's components with `dim=-1` (`axis=-1`)");
            return Type::Error();
          }
        }
        Type out =
            (b.op == BuiltinOp::kAll || b.op == BuiltinOp::kAny) ? Type::Bool() : Type::Float();
        out.from_observable = x.from_observable;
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
                .helps.push_back(
                    "compare it with a reference orientation instead, e.g. `1 - abs(q[0])`");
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
            out.range = MulR(x.range, Range{static_cast<double>(n), static_cast<double>(n)});
            break;
          case BuiltinOp::kMean:
          case BuiltinOp::kMin:
          case BuiltinOp::kMax: out.range = x.range; break;
          case BuiltinOp::kAll:
          case BuiltinOp::kAny: out.range = Range{0, 1}; break;
          default: break;
        }
        out.range = Sanitize(out.range);
        return out;
      }
      case ShapeRule::kDot:
      case ShapeRule::kCross: {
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
        out.from_observable = from_obs();
        return out;
      }
      case ShapeRule::kArray: {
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
          out.range = first ? el.range : Union(out.range, el.range);
          first = false;
          out.from_observable = out.from_observable || el.from_observable;
        }
        return out;
      }
      case ShapeRule::kFill: {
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
      case ShapeRule::kLike: {
        Type out = args[0].kind == TypeKind::kVec ? Type::Vec(args[0].dim) : Type::Float();
        const double v = b.op == BuiltinOp::kZerosLike ? 0 : 1;
        out.range = Range{v, v};
        if (out.kind == TypeKind::kFloat) out.constant = v;
        return out;
      }
      case ShapeRule::kVariadicMinMax: {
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
            Diagnostic& d =
                Error(Code::E0207, ArgSpan(call, receiver, i),
                      fmt::format("Python's `{}` of several values needs scalars, not a {}", name,
                                  TypeName(args[i])));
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
        out.from_observable = from_obs();
        return out;
      }
      case ShapeRule::kPySum: {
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
          out.range = Sanitize(MulR(x.range, Range{1.0 * x.dim, 1.0 * x.dim}));
        return out;
      }
      case ShapeRule::kLen: {
        const Type& x = args[0];
        if (x.kind == TypeKind::kVec) return Type::Int(x.dim);
        if (x.kind == TypeKind::kTuple) return Type::Int(static_cast<double>(x.elems.size()));
        Error(Code::E0207, call.span, fmt::format("`len` of a {} is not defined", TypeName(x)));
        return Type::Error();
      }
      case ShapeRule::kConstant:
        Error(Code::E0207, call.span, fmt::format("`{}` is a constant, not a function", name));
        return Type::Error();
    }
    return Type::Error();
  }

  static Range UnaryRange(BuiltinOp op, Range r) {
    switch (op) {
      case BuiltinOp::kAbs: return AbsR(r);
      case BuiltinOp::kSquare: return MulR(AbsR(r), AbsR(r));
      case BuiltinOp::kSqrt:
        return r.lo >= 0 ? Monotone(r, [](double x) { return std::sqrt(x); }) : Range{0, kInf};
      case BuiltinOp::kExp: return Monotone(r, [](double x) { return std::exp(x); });
      case BuiltinOp::kTanh: return Monotone(r, [](double x) { return std::tanh(x); });
      case BuiltinOp::kSigmoid: return Monotone(r, [](double x) { return 1 / (1 + std::exp(-x)); });
      case BuiltinOp::kArctan: return Monotone(r, [](double x) { return std::atan(x); });
      case BuiltinOp::kSin:
      case BuiltinOp::kCos: return Range{-1, 1};
      case BuiltinOp::kSign: return Range{-1, 1};
      case BuiltinOp::kRelu: return Range{std::max(0.0, r.lo), std::max(0.0, r.hi)};
      case BuiltinOp::kNegative: return NegR(r);
      case BuiltinOp::kFloat: return r;
      case BuiltinOp::kCosh: return Range{1, kInf};
      default: return Full();
    }
  }

  // a builtin as the user wrote it: `np.linalg.norm`, `x.sum`
  std::string CalleeText(const Expr& call) const { return TextOf(*call.args[0]); }
  static const Expr* ArgExpr(const Expr& call, const Type* receiver, size_t i) {
    if (receiver) {
      if (i == 0) return call.args[0]->args[0].get();
      return call.args[i].get();
    }
    return call.args[i + 1].get();
  }
  static Span ArgSpan(const Expr& call, const Type* receiver, size_t i) {
    const Expr* e = ArgExpr(call, receiver, i);
    return e ? e->span : call.span;
  }

  Module& module_;
  const SourceFile& src_;
  const tasks::TaskSpec& task_;
  DiagnosticSink& sink_;
  const CheckOptions& options_;
  CheckResult result_;
  Diagnostic scratch_;
  FnContext* ctx_ = nullptr;
  std::vector<Def> defs_;
  std::map<std::string, Alias> aliases_;
  std::map<std::string, const Builtin*> imported_builtins_;
  std::map<std::string, const Function*> functions_;
  std::map<std::string, Type> module_constants_;
  std::set<std::string> free_observables_;
  std::set<std::string> unknown_names_;
  bool listed_observables_ = false;
  int quiet_warnings_ = 0;                   // > 0 inside constructs already rejected
  bool free_names_are_observables_ = false;  // task-file expressions
  std::vector<std::string> read_obs_;
  std::set<const Function*> called_;
  std::vector<const Function*> call_stack_;
  const Expr* outer_attribute_ = nullptr;
  bool torch_style_ = false;
  int64_t checked_expressions_ = 0;  // see OverBudget
  bool over_budget_ = false;
  std::vector<Span> unrolling_;  // the `for` keywords of the loops being unrolled, outermost first
  std::vector<UnrolledWarnings> unrolled_warnings_;  // the same loops' value warnings
};

}  // namespace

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
