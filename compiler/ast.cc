#include "compiler/ast.h"

#include <fmt/format.h>

namespace rewardc::compiler {

const char* OpText(Op op) {
  switch (op) {
    case Op::kAdd: return "+";
    case Op::kSub: return "-";
    case Op::kMul: return "*";
    case Op::kDiv: return "/";
    case Op::kFloorDiv: return "//";
    case Op::kMod: return "%";
    case Op::kPow: return "**";
    case Op::kMatMul: return "@";
    case Op::kNeg: return "-";
    case Op::kPos: return "+";
    case Op::kInvert: return "~";
    case Op::kBitAnd: return "&";
    case Op::kBitOr: return "|";
    case Op::kBitXor: return "^";
    case Op::kLShift: return "<<";
    case Op::kRShift: return ">>";
    case Op::kLt: return "<";
    case Op::kLe: return "<=";
    case Op::kGt: return ">";
    case Op::kGe: return ">=";
    case Op::kEq: return "==";
    case Op::kNe: return "!=";
    case Op::kIn: return "in";
    case Op::kNotIn: return "not in";
    case Op::kIs: return "is";
    case Op::kIsNot: return "is not";
  }
  return "?";
}

namespace {

const char* KindName(ExprKind k) {
  switch (k) {
    case ExprKind::kNumber: return "Number";
    case ExprKind::kBool: return "Bool";
    case ExprKind::kNone: return "None";
    case ExprKind::kString: return "String";
    case ExprKind::kEllipsis: return "Ellipsis";
    case ExprKind::kName: return "Name";
    case ExprKind::kAttribute: return "Attribute";
    case ExprKind::kCall: return "Call";
    case ExprKind::kSubscript: return "Subscript";
    case ExprKind::kSlice: return "Slice";
    case ExprKind::kUnary: return "Unary";
    case ExprKind::kBinary: return "Binary";
    case ExprKind::kCompare: return "Compare";
    case ExprKind::kAnd: return "And";
    case ExprKind::kOr: return "Or";
    case ExprKind::kNot: return "Not";
    case ExprKind::kIfExp: return "IfExp";
    case ExprKind::kTuple: return "Tuple";
    case ExprKind::kList: return "List";
    case ExprKind::kDict: return "Dict";
    case ExprKind::kLambda: return "Lambda";
    case ExprKind::kComprehension: return "Comprehension";
    case ExprKind::kUnsupported: return "Unsupported";
    case ExprKind::kError: return "Error";
  }
  return "?";
}

void DumpExpr(const Expr* e, int depth, std::string& out) {
  std::string pad(2 * depth, ' ');
  if (e == nullptr) {
    out += pad + "<none>\n";
    return;
  }
  out += pad + KindName(e->kind);
  if (!e->text.empty()) out += " " + e->text;
  if (e->kind == ExprKind::kUnary || e->kind == ExprKind::kBinary) out += std::string(" ") + OpText(e->op);
  for (Op op : e->ops) out += std::string(" ") + OpText(op);
  if (e->type.kind != TypeKind::kError) out += " : " + TypeName(e->type);
  out += "\n";
  for (const ExprPtr& a : e->args) DumpExpr(a.get(), depth + 1, out);
  for (size_t i = 0; i < e->kwargs.size(); ++i) {
    out += pad + "  " + e->keywords[i] + "=\n";
    DumpExpr(e->kwargs[i].get(), depth + 2, out);
  }
}

const char* StmtName(StmtKind k) {
  switch (k) {
    case StmtKind::kExpr: return "Expr";
    case StmtKind::kAssign: return "Assign";
    case StmtKind::kAugAssign: return "AugAssign";
    case StmtKind::kAnnAssign: return "AnnAssign";
    case StmtKind::kIf: return "If";
    case StmtKind::kFor: return "For";
    case StmtKind::kWhile: return "While";
    case StmtKind::kReturn: return "Return";
    case StmtKind::kPass: return "Pass";
    case StmtKind::kImport: return "Import";
    case StmtKind::kFromImport: return "FromImport";
    case StmtKind::kFunctionDef: return "FunctionDef";
    case StmtKind::kUnsupported: return "Unsupported";
    case StmtKind::kError: return "Error";
  }
  return "?";
}

void DumpBlock(const Block& block, int depth, std::string& out);

void DumpStmt(const Stmt& s, int depth, std::string& out) {
  out += std::string(2 * depth, ' ') + StmtName(s.kind);
  if (!s.text.empty()) out += " " + s.text;
  for (size_t i = 0; i < s.names.size(); ++i) out += " " + s.names[i] + " as " + s.aliases[i];
  out += "\n";
  for (const ExprPtr& t : s.targets) DumpExpr(t.get(), depth + 1, out);
  if (s.value) DumpExpr(s.value.get(), depth + 1, out);
  DumpBlock(s.body, depth + 1, out);
  if (!s.orelse.empty()) {
    out += std::string(2 * depth, ' ') + "else\n";
    DumpBlock(s.orelse, depth + 1, out);
  }
}

void DumpBlock(const Block& block, int depth, std::string& out) {
  for (const StmtPtr& s : block) DumpStmt(*s, depth, out);
}

}  // namespace

std::string DumpAst(const Module& module) {
  std::string out;
  DumpBlock(module.imports, 0, out);
  for (const auto& fn : module.functions) {
    out += "Function " + fn->name + "(";
    for (size_t i = 0; i < fn->params.size(); ++i) out += (i ? ", " : "") + fn->params[i].name;
    out += ")\n";
    DumpBlock(fn->body, 1, out);
  }
  DumpBlock(module.other, 0, out);
  return out;
}

}  // namespace rewardc::compiler
