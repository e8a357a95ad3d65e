#include "compiler/spec.h"

#include <fmt/format.h>

#include "compiler/check.h"
#include "compiler/lower.h"
#include "compiler/parse.h"
#include "compiler/render.h"

namespace rewardc::compiler {
namespace {

// Builds the STL tree of a formula expression; returns the node, or -1 after
// a diagnostic.
class StlBuilder {
 public:
  StlBuilder(const SourceFile& src, const tasks::TaskSpec& task, const runtime::ObsLayout& layout,
             DiagnosticSink& sink, CompiledGoal* goal)
      : src_(src), task_(task), layout_(layout), sink_(sink), goal_(goal) {}

  int Build(Expr& e) {
    switch (e.kind) {
      case ExprKind::kAnd:
      case ExprKind::kOr: {
        int acc = Build(*e.args[0]);
        for (size_t i = 1; i < e.args.size(); ++i) {
          const int rhs = Build(*e.args[i]);
          if (acc < 0 || rhs < 0) return -1;
          acc = e.kind == ExprKind::kAnd ? runtime::AddAnd(&goal_->formula, acc, rhs)
                                         : runtime::AddOr(&goal_->formula, acc, rhs);
        }
        return acc;
      }
      case ExprKind::kNot: {
        const int x = Build(*e.args[0]);
        return x < 0 ? -1 : runtime::AddNot(&goal_->formula, x);
      }
      case ExprKind::kCompare: return Predicates(e);
      case ExprKind::kCall: return Call(e);
      case ExprKind::kUnsupported:
        if (e.text == "->") {  // a -> b
          const int a = Build(*e.args[0]);
          const int b = Build(*e.args[1]);
          return a < 0 || b < 0 ? -1 : runtime::AddImplies(&goal_->formula, a, b);
        }
        break;
      default: break;
    }
    Diagnostic& d = sink_.Emit(Code::E0401, e.span,
                               "expected a temporal operator, `and`, `or`, `not` or a comparison");
    d.notes.push_back("e.g. `eventually[0, 7](norm(copter_pos - target_pos) <= 0.2)`");
    return -1;
  }

 private:
  int Call(Expr& e) {
    const Expr& callee = *e.args[0];
    const bool temporal = callee.kind == ExprKind::kSubscript &&
                          callee.args[0]->kind == ExprKind::kName &&
                          (callee.args[0]->text == "always" ||
                           callee.args[0]->text == "eventually" || callee.args[0]->text == "until");
    if (!temporal) {
      Diagnostic& d = sink_.Emit(Code::E0401, callee.span,
                                 "a formula calls only `always`, `eventually` and `until`");
      d.helps.push_back("write a temporal operator with its time bounds, e.g. `always[0, 5](...)`");
      return -1;
    }
    const std::string op = callee.args[0]->text;
    double bounds[2];
    if (callee.args.size() != 3) {
      sink_.Emit(Code::E0402, callee.span,
                 fmt::format("`{}` takes two time bounds: `{}[a, b]`", op, op));
      return -1;
    }
    for (int i = 0; i < 2; ++i) {
      Expr& b = *callee.args[1 + i];
      const Type t = CheckExpression(b, src_, task_, sink_);
      if (t.is_error()) return -1;
      if (!t.constant || !t.is_scalar()) {
        sink_.Emit(Code::E0402, b.span, "a time bound must be a constant number of seconds");
        return -1;
      }
      bounds[i] = *t.constant;
    }
    if (bounds[0] < 0 || bounds[1] < bounds[0]) {
      sink_.Emit(
          Code::E0402, Join(callee.args[1]->span, callee.args[2]->span),
          fmt::format("time bounds [{}, {}] must satisfy 0 <= a <= b", bounds[0], bounds[1]));
      return -1;
    }
    const size_t want = op == "until" ? 2 : 1;
    if (e.args.size() - 1 != want || !e.kwargs.empty()) {
      sink_.Emit(Code::E0401, e.span,
                 fmt::format("`{}` takes {} formula{}", op, want, want == 1 ? "" : "s"));
      return -1;
    }
    const int a = Build(*e.args[1]);
    if (a < 0) return -1;
    if (op == "always") return runtime::AddAlways(&goal_->formula, bounds[0], bounds[1], a);
    if (op == "eventually") return runtime::AddEventually(&goal_->formula, bounds[0], bounds[1], a);
    const int b = Build(*e.args[2]);
    return b < 0 ? -1 : runtime::AddUntil(&goal_->formula, a, bounds[0], bounds[1], b);
  }

  // a <= b (and chains a <= b <= c): predicates whose signal is the margin
  int Predicates(Expr& e) {
    std::vector<Type> types;
    for (ExprPtr& side : e.args) types.push_back(CheckExpression(*side, src_, task_, sink_));
    for (const Type& t : types) {
      if (t.is_error()) return -1;
    }
    int acc = -1;
    for (size_t i = 0; i < e.ops.size(); ++i) {
      const Op op = e.ops[i];
      const Span at = Join(e.args[i]->span, e.args[i + 1]->span);
      if (op != Op::kLt && op != Op::kLe && op != Op::kGt && op != Op::kGe) {
        sink_.Emit(
            Code::E0403, at,
            fmt::format("`{}` has no margin to measure; compare with <, <=, > or >=", OpText(op)));
        return -1;
      }
      for (size_t k : {i, i + 1}) {
        if (!types[k].is_scalar()) {
          sink_.Emit(
              Code::E0403, e.args[k]->span,
              fmt::format("a predicate compares scalars, but this is a {}", TypeName(types[k])));
          return -1;
        }
      }
      // robustness: how far the comparison is from flipping
      const bool upper = op == Op::kLt || op == Op::kLe;
      const Expr& plus = upper ? *e.args[i + 1] : *e.args[i];
      const Expr& minus = upper ? *e.args[i] : *e.args[i + 1];
      goal_->signals.push_back(LowerDifference(plus, &minus, src_, task_, layout_));
      PredicateInfo info{.text = std::string(src_.Text(at))};
      // x <= c, c >= x: an upper bound on x; x >= c, c <= x: a lower one
      const std::optional<double>& left = types[i].constant;
      const std::optional<double>& right = types[i + 1].constant;
      if (left.has_value() != right.has_value()) {
        const size_t varying = left ? i + 1 : i;
        info.quantity = std::string(src_.Text(e.args[varying]->span));
        info.bound = left ? *left : *right;
        info.upper = (varying == i) == upper;
      }
      goal_->predicates.push_back(std::move(info));
      const int p =
          runtime::AddPredicate(&goal_->formula, static_cast<int>(goal_->signals.size()) - 1);
      acc = acc < 0 ? p : runtime::AddAnd(&goal_->formula, acc, p);
    }
    return acc;
  }

  const SourceFile& src_;
  const tasks::TaskSpec& task_;
  const runtime::ObsLayout& layout_;
  DiagnosticSink& sink_;
  CompiledGoal* goal_;
};

}  // namespace

bool CompileStl(const SourceFile& source, const tasks::TaskSpec& task,
                const runtime::ObsLayout& layout, DiagnosticSink& sink, CompiledGoal* goal) {
  ExprPtr e = ParseExpression(source, ExprText::kStl, sink);
  if (!e) return false;
  StlBuilder builder(source, task, layout, sink, goal);
  const int root = builder.Build(*e);
  if (root < 0 || sink.has_errors()) return false;
  goal->formula.root = root;
  const base::Status valid =
      runtime::ValidateStl(goal->formula, static_cast<int>(goal->signals.size()));
  if (!valid) {
    sink.Emit(Code::E0401, e->span, valid.message());
    return false;
  }
  return true;
}

CompiledSpec CompileSpec(const tasks::TaskSpec& spec, const runtime::ObsLayout& layout) {
  // goals and metrics may read the evaluation-only signals as well
  const tasks::TaskSpec task = tasks::EvalView(spec);
  CompiledSpec out;
  for (const tasks::Goal& g : task.goals) {
    SourceFile src(fmt::format("{} (line {}, {})", task.path.string(), g.line, g.name), g.formula);
    DiagnosticSink sink;
    CompiledGoal goal;
    goal.name = g.name;
    if (CompileStl(src, task, layout, sink, &goal)) {
      out.goals.push_back(std::move(goal));
    } else {
      out.errors += RenderText(src, sink.diagnostics());
    }
  }
  for (const tasks::Metric& m : task.metrics) {
    SourceFile src(fmt::format("{} (line {}, metric {})", task.path.string(), m.line, m.name),
                   m.expr);
    DiagnosticSink sink;
    ExprPtr e = ParseExpression(src, ExprText::kMetric, sink);
    if (e) {
      const Type t = CheckExpression(*e, src, task, sink);
      if (!t.is_error() && !t.is_scalar()) {
        sink.Emit(Code::E0205, e->span,
                  fmt::format("a metric must be a scalar, but this is a {}", TypeName(t)));
      }
    }
    if (!e || sink.has_errors()) {
      out.errors += RenderText(src, sink.diagnostics());
      continue;
    }
    out.metrics.push_back(
        CompiledMetric{m.name, LowerDifference(*e, nullptr, src, task, layout), m.aggregate});
  }
  return out;
}

}  // namespace rewardc::compiler
