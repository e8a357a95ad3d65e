// The checker's internals, shared by the files that implement it: the
// Checker class and the state it keeps while it walks a module. Not part of
// the compiler's interface (that is compiler/check.h).
//
// The files, by concern, as clang splits its Sema:
//   check.cc            entry points; the module level (imports, constants); diagnostics helpers
//   check_functions.cc  the reward and its helpers: parameters, calls, returns, components
//   check_names.cc      names: assignments, lookups, unused and unread names
//   check_stmt.cc       statements and control flow: blocks, if, unrolled for, merging states
//   check_expr.cc       expressions: operators, broadcasting, comparisons, subscripts, attributes
//   check_builtins.cc   the builtin functions, one function per shape rule
//   interval.h          the interval arithmetic of value ranges, which the warnings use
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include <fmt/format.h>

#include "compiler/ast.h"
#include "compiler/builtins.h"
#include "compiler/check.h"
#include "compiler/diagnostics.h"
#include "compiler/interval.h"
#include "compiler/source.h"
#include "compiler/types.h"
#include "tasks/task_spec.h"

namespace rewardc::compiler::check_internal {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

inline std::string Quote(std::string_view s) { return fmt::format("`{}`", s); }

// An integer constant as a long when it is exact in a double (|v| < 2^53);
// nothing for larger ones, inf and NaN (which folding huge ints can give),
// whose conversion would be undefined.
inline std::optional<long> ExactLong(double v) {
  if (!(std::fabs(v) < 9007199254740992.0)) return std::nullopt;
  return static_cast<long>(v);
}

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

// A non-negative value that is zero in some states: the typical divisor that
// needs an epsilon.
bool MayBeZeroNonneg(const Type& t);

// Whether two expressions are the same text with the same meaning.
bool SameExpr(const Expr* a, const Expr* b);

// How often each identifier occurs in text, outside comments and strings.
std::map<std::string, int> IdentifierCounts(std::string_view text);

// Names assigned anywhere in a block (for "used before assignment").
void CollectAssigned(const Block& block, std::set<std::string>& out);

class Checker {
 public:
  Checker(Module& module, const SourceFile& src, const tasks::TaskSpec& task, DiagnosticSink& sink,
          const CheckOptions& options)
      : module_(module), src_(src), task_(task), sink_(sink), options_(options) {}

  // the conventional aliases work without an import, as in the paper's prompts
  void InitAliases();

  // One task-file expression: observables are free names, without W0103.
  Type RunExpression(Expr& e);

  CheckResult Run();

 private:
  struct Alias {
    Library module;
    std::string prefix;  // "linalg" for `import numpy.linalg as la`
  };

  Diagnostic& Warn(Code code, Span span, std::string message);

  // Warnings about what a value is (zero, constant, always true, code after
  // a return that a condition makes certain). In a loop being unrolled, the
  // loop variable is a different constant in each iteration, so such a
  // warning holds for the loop only when every iteration raises it: `x * j`
  // is not "multiplied by zero" because j is 0 in the first iteration.
  static bool DependsOnValues(Code code);
  using WarningKey = std::tuple<Code, uint32_t, uint32_t, std::string>;
  struct UnrolledWarnings {
    std::map<WarningKey, int> iterations;  // how many iterations raised each
    std::set<WarningKey> this_iteration;
  };
  Diagnostic& Error(Code code, Span span, std::string message) {
    return sink_.Emit(code, span, std::move(message));
  }
  std::string TextOf(const Expr& e) const { return std::string(src_.Text(e.span)); }

  std::string ObservableList() const;

  Type ObservableType(const tasks::Observable& o) const;
  // An observable as a reward reads it (every kind is read: ObservableType).
  Type ReadObservable(const tasks::Observable& o, Span span);
  // A parameter that names a task constant ([constants]): its value's type.
  Type TaskConstantType(const tasks::Constant& c, const Param& p);

  // The list of observables, once per file (later diagnostics would only repeat it).
  void NoteObservables(Diagnostic& d);

  void NoteObservableRead(const std::string& name);

  // --- module level ---

  void Import(const Stmt& s);
  // An import of a module outside the language: E0105 when a name it binds
  // occurs in the file, W0105 when it is unused (nothing is executed, so an
  // unused import changes nothing).
  void ForeignImport(const Stmt& s, size_t i, const std::string& root);

  void ModuleStatement(Stmt& s);

  // --- functions ---

  void CheckEntry(const Function& fn);

  void CheckQuietly(const Function& fn);

  void BindParam(State& st, const Param& p, const Type& t, bool observable);

  // A helper function called from the reward: checked at each call site with the argument types.
  Type CallUser(const Function& fn, Expr& call, const std::vector<Type>& args);

  // --- definitions and uses ---

  int NewDef(Def def);

  // The task's success formulas name the observables its goals depend on
  // (the target, the velocity to track); a reward that never reads one of
  // them cannot tell the policy where the goal is.
  void WarnUnreadGoalObservables(const Function& fn);

  // After errors, parts of the function were not checked (a rejected construct,
  // text the parser skipped): a name that occurs there is not "unused".
  void MarkTextualUses(const Function& fn);

  void ReportUnused(bool params);

  void Assign(Expr& target, const Type& t, const Expr* value, State& st);

  // Reads a name; reports unknown names with suggestions.
  Type ReadName(Expr& e, State& st, bool as_callee);

  void AddSuggestions(Diagnostic& d, std::string_view name,
                      const std::vector<std::string>& candidates, const std::string& prefix);

  static Type BuiltinType(const Builtin* b);

  // --- statements ---

  void CheckBlock(const Block& block, State& st);

  void CheckStmt(Stmt& s, State& st);

  void CheckFor(Stmt& s, State& st);

  State Merge(State a, State b, Span at);

  Type JoinTypes(const Type& a, const Type& b, Span at, const std::string& name = "");

  void RequireScalarCondition(const Type& t, const Expr& e, const char* what);

  void ValidateReturn(const Type& t, const Stmt& s);

  // --- components ---

  void Components(const FnContext& ctx);

  // A dict key is a component name: it must follow the rule of
  // compiler/components.h (one line of visible text, at most 64 characters).
  void CheckComponentName(const Expr& key);

  // --- expressions ---

  Type CheckExpr(Expr& e, State& st, bool as_callee = false);

  // Counts one checked expression; past kMaxCheckedExpressions reports once
  // (at the outermost loop being unrolled) and stops all further checking.
  bool OverBudget(Span at);

  Type CheckExprInner(Expr& e, State& st, bool as_callee);

  // `np.linalg.norm`, `x.sum`, `self.actions`, `torch.normtorch.norm`
  Type CheckAttribute(Expr& e, State& st);

  Type CheckCall(Expr& e, State& st);

  Type CheckUnary(Expr& e, State& st);

  // Broadcast shape of two numeric operands; reports vecN vs vecM.
  Type Broadcast(const Type& a, const Type& b, Span span, const std::string& what);

  // W0207: in torch code, a per-env scalar (a (num_envs,) tensor) with a
  // vector or matrix, which torch does not broadcast per environment.
  void WarnBatchBroadcast(const Type& a, const Type& b, const Expr& lhs, const Expr& rhs, Span span,
                          const char* sym);
  Type BinaryType(Op op, const Type& a, const Type& b, const Expr& lhs, const Expr& rhs, Span span,
                  const Expr* whole = nullptr);

  Type CheckCompare(Expr& e, State& st);

  // x[k], x[a:b], x[:, k], x[..., a:b]
  Type CheckSubscript(Expr& e, State& st);
  // What one index picks along an axis of n components: a constant (the axis is
  // dropped), or a slice, an index list or a list of constants (the axis is kept).
  struct AxisPick {
    std::vector<long> picks;
    bool keep = true;
  };
  // null index: the whole axis; checked: the index's type when already checked. False
  // after an error.
  bool PickAxis(Expr* index, long n, State& st, const std::string& what, AxisPick& out,
                const Type* checked = nullptr);
  // m[i], m[i, j], m[:, i, :], m[:, feet_indices, 2], m[..., j]: sets e.gather
  Type IndexMatrix(const Type& base, Expr& e, State& st);

  // --- builtin calls ---

  // A call of a builtin: its keywords, arity and argument kinds are checked
  // here, then its shape rule's function below gives the result type.
  Type CheckBuiltin(const Builtin& b, const Type* receiver, Expr& call, std::vector<Type> args);
  // What the rule functions need of the call, once its keywords are read.
  struct BuiltinCall {
    const Builtin& builtin;
    const Type* receiver;  // the value a method is called on, or null
    Expr& call;
    std::vector<Type> args;      // the receiver first, for methods
    std::string name;            // the builtin as written: `np.linalg.norm`, `x.sum`
    std::optional<double> axis;  // axis= / dim=, when a constant was given
    bool has_axis;
    Span axis_span;
    std::optional<double> order;  // ord= / p= of a norm
    Type kw_min, kw_max;          // min= / max= of a clamp
    bool has_min, has_max;
    bool FromObservable() const {
      for (const Type& t : args) {
        if (t.from_observable) return true;
      }
      return false;
    }
  };
  Type CheckElementwise1(BuiltinCall& bc);  // ShapeRule::kElementwise1
  Type CheckElementwise2(BuiltinCall& bc);  // ShapeRule::kElementwise2
  Type CheckElementwise3(BuiltinCall& bc);  // ShapeRule::kElementwise3
  void WarnBatchReduction(const Expr& call, const Type& x);
  Type CheckReduce(BuiltinCall& bc);          // ShapeRule::kReduce
  Type ReduceMatrix(BuiltinCall& bc);         // ShapeRule::kReduce of a matrix
  Type CheckDotOrCross(BuiltinCall& bc);      // ShapeRule::kDot, ShapeRule::kCross
  Type CheckArray(BuiltinCall& bc);           // ShapeRule::kArray
  Type CheckFill(BuiltinCall& bc);            // ShapeRule::kFill
  Type CheckLike(BuiltinCall& bc);            // ShapeRule::kLike
  Type CheckVariadicMinMax(BuiltinCall& bc);  // ShapeRule::kVariadicMinMax
  Type CheckPySum(BuiltinCall& bc);           // ShapeRule::kPySum
  Type CheckLen(BuiltinCall& bc);             // ShapeRule::kLen
  Type CheckConstantCall(BuiltinCall& bc);    // ShapeRule::kConstant
  Type CheckIsaacGym(BuiltinCall& bc);        // ShapeRule::kIsaacGym
  Type CheckAxis(BuiltinCall& bc);            // ShapeRule::kAxis
  Type CheckStack(BuiltinCall& bc);           // ShapeRule::kStack
  // The dim of unsqueeze / squeeze / stack / cat: dim= (axis=) or the second positional
  // argument, an integer constant. False after an error (given twice, not a constant).
  bool DimArgument(BuiltinCall& bc, std::optional<double>& dim, Span& where);
  bool BatchOperation(const Expr& call);                         // E0309 for a reshape of the batch
  void AssignComponent(Expr& target, const Type& t, State& st);  // v[k] = x
  // torch code: the file imports torch, or the code so far used torch's calls or
  // its batched subscripts (`x[:, k]`); there, an observable is a batched tensor
  bool TorchCode();
  // E0309 for `v[k]` of a per-env vector in torch code, where it is environment k
  bool RefuseEnvIndex(const Type& base, const Expr& subscript, const Expr& index, bool one);
  Type ReadEntry(const Type& dict, const std::vector<Expr*>& idx, Expr& e);  // d["key"]

  static Range UnaryRange(BuiltinOp op, Range r);

  // a builtin as the user wrote it: `np.linalg.norm`, `x.sum`
  std::string CalleeText(const Expr& call) const { return TextOf(*call.args[0]); }
  static const Expr* ArgExpr(const Expr& call, const Type* receiver, size_t i);
  static Span ArgSpan(const Expr& call, const Type* receiver, size_t i);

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
  std::optional<std::map<std::string, int>> import_uses_;  // see ForeignImport
  std::set<std::string> foreign_names_;  // bound by an import of a module outside the language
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
  std::optional<bool> torch_file_;   // see TorchCode
  int64_t checked_expressions_ = 0;  // see OverBudget
  bool over_budget_ = false;
  std::vector<Span> unrolling_;  // the `for` keywords of the loops being unrolled, outermost first
  std::vector<UnrolledWarnings> unrolled_warnings_;  // the same loops' value warnings
};

}  // namespace rewardc::compiler::check_internal
