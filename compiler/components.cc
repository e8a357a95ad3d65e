#include "compiler/components.h"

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

void Walk(const Expr& e, bool negated, const DefinitionOf& definition, const SourceFile& src, int depth,
          std::vector<Term>& out) {
  if (depth > kMaxDepth) return;
  if (e.kind == ExprKind::kBinary && (e.op == Op::kAdd || e.op == Op::kSub)) {
    Walk(*e.args[0], negated, definition, src, depth + 1, out);
    Walk(*e.args[1], e.op == Op::kSub ? !negated : negated, definition, src, depth + 1, out);
    return;
  }
  if (e.kind == ExprKind::kUnary && e.op == Op::kNeg) {
    Walk(*e.args[0], !negated, definition, src, depth + 1, out);
    return;
  }
  if (e.kind == ExprKind::kName) {
    if (const Expr* def = definition(e)) {
      if (IsSum(*def)) {
        Walk(*def, negated, definition, src, depth + 1, out);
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

std::vector<Term> DecomposeSum(const Expr& e, const DefinitionOf& definition, const SourceFile& src) {
  std::vector<Term> out;
  Walk(e, false, definition, src, 0, out);
  return out;
}

}  // namespace rewardc::compiler
