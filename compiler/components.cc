#include "compiler/components.h"

#include <algorithm>
#include <map>

#include <fmt/format.h>

namespace rewardc::compiler {
namespace {

constexpr int kMaxDepth = 16;  // variables seen through, nested

bool IsSum(const Expr& e) {
  return (e.kind == ExprKind::kBinary && (e.op == Op::kAdd || e.op == Op::kSub)) ||
         (e.kind == ExprKind::kUnary && e.op == Op::kNeg);
}

// `-0.1 * x` or `x * -2`: a term scaled by a negative constant.
bool NegativeScale(const Expr& e) {
  if (e.kind != ExprKind::kBinary || (e.op != Op::kMul && e.op != Op::kDiv)) return false;
  for (const ExprPtr& a : e.args) {
    if (a->type.constant && *a->type.constant < 0) return true;
  }
  return false;
}

// expanding: the variables whose definitions are being walked through (the
// path from the return). A name met again on that path is a reassignment
// reading the variable's earlier value (`d = -d`, `r = r + x`, a loop's
// accumulator): the definition lookup only knows the latest one, so that
// name is a term of its own, whose value is the one it had there.
void Walk(const Expr& e, bool negated, const DefinitionOf& definition, const SourceFile& src,
          int depth, std::vector<std::string>& expanding, std::vector<Term>& out) {
  if (depth > kMaxDepth) return;
  if (e.kind == ExprKind::kBinary && (e.op == Op::kAdd || e.op == Op::kSub)) {
    Walk(*e.args[0], negated, definition, src, depth + 1, expanding, out);
    Walk(*e.args[1], e.op == Op::kSub ? !negated : negated, definition, src, depth + 1, expanding,
         out);
    return;
  }
  if (e.kind == ExprKind::kUnary && e.op == Op::kNeg) {
    Walk(*e.args[0], !negated, definition, src, depth + 1, expanding, out);
    return;
  }
  if (e.kind == ExprKind::kName) {
    const bool reassigned =
        std::find(expanding.begin(), expanding.end(), e.text) != expanding.end();
    if (const Expr* def = reassigned ? nullptr : definition(e)) {
      if (IsSum(*def)) {
        expanding.push_back(e.text);
        Walk(*def, negated, definition, src, depth + 1, expanding, out);
        expanding.pop_back();
        return;
      }
      out.push_back({&e, e.text, negated != NegativeScale(*def)});
      return;
    }
    out.push_back({&e, e.text, negated});
    return;
  }
  if (e.type.constant) return;  // a constant offset is not a component
  out.push_back({&e, std::string(src.Text(e.span)), negated != NegativeScale(e)});
}

}  // namespace

std::vector<Term> DecomposeSum(const Expr& e, const DefinitionOf& definition,
                               const SourceFile& src) {
  std::vector<Term> out;
  std::vector<std::string> expanding;
  Walk(e, false, definition, src, 0, expanding, out);
  // Component names are keys: a name met twice (`r + r`, two equal term
  // texts) gets its occurrence number.
  std::map<std::string, int> seen;
  for (Term& t : out) {
    const int k = ++seen[t.name];
    if (k > 1) t.name += fmt::format(" #{}", k);
  }
  return out;
}

}  // namespace rewardc::compiler
