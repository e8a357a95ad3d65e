#include "compiler/printer.h"

#include <string>

#include <fmt/format.h>

namespace rewardc::compiler {
namespace {

// Binding strength, higher binds tighter (Python's table).
int Precedence(const Expr& e) {
  switch (e.kind) {
    case ExprKind::kLambda: return 1;
    case ExprKind::kIfExp: return 2;
    case ExprKind::kOr: return 3;
    case ExprKind::kAnd: return 4;
    case ExprKind::kNot: return 5;
    case ExprKind::kCompare: return 6;
    case ExprKind::kBinary:
      switch (e.op) {
        case Op::kBitOr: return 7;
        case Op::kBitXor: return 8;
        case Op::kBitAnd: return 9;
        case Op::kLShift: case Op::kRShift: return 10;
        case Op::kAdd: case Op::kSub: return 11;
        case Op::kPow: return 14;
        default: return 12;  // * / // % @
      }
    case ExprKind::kUnary: return 13;
    case ExprKind::kTuple: return 0;
    default: return 16;  // atoms, calls, subscripts, attributes
  }
}

std::string Print(const Expr& e);

std::string Wrap(const Expr& e, int min_prec) {
  std::string s = Print(e);
  return Precedence(e) < min_prec ? "(" + s + ")" : s;
}

std::string Join(const std::vector<ExprPtr>& args, size_t from) {
  std::string s;
  for (size_t i = from; i < args.size(); ++i) s += (i > from ? ", " : "") + (args[i] ? Print(*args[i]) : "");
  return s;
}

std::string Print(const Expr& e) {
  switch (e.kind) {
    case ExprKind::kNumber: return e.text;
    case ExprKind::kBool: return e.number != 0 ? "True" : "False";
    case ExprKind::kNone: return "None";
    case ExprKind::kString: {
      std::string s = "\"";
      // escapes for what a short string cannot hold as it is, so the
      // printed literal reads back as the same value
      for (char c : e.text) {
        if (c == '"' || c == '\\') s += '\\';
        if (c == '\n') {
          s += "\\n";
        } else if (c == '\t') {
          s += "\\t";
        } else if (c == '\r') {
          s += "\\r";
        } else if ((c >= 0 && c < 0x20) || c == 0x7F) {
          s += fmt::format("\\x{:02x}", static_cast<int>(c));
        } else {
          s += c;
        }
      }
      return s + "\"";
    }
    case ExprKind::kEllipsis: return "...";
    case ExprKind::kName: return e.text;
    case ExprKind::kAttribute: return Wrap(*e.args[0], 16) + "." + e.text;
    case ExprKind::kCall: {
      std::string s = Wrap(*e.args[0], 16) + "(" + Join(e.args, 1);
      for (size_t i = 0; i < e.kwargs.size(); ++i) {
        s += (i > 0 || e.args.size() > 1 ? ", " : "") + e.keywords[i] + "=" + Print(*e.kwargs[i]);
      }
      return s + ")";
    }
    case ExprKind::kSubscript: return Wrap(*e.args[0], 16) + "[" + Join(e.args, 1) + "]";
    case ExprKind::kSlice: {
      std::string s = (e.args[0] ? Print(*e.args[0]) : "") + ":" + (e.args[1] ? Print(*e.args[1]) : "");
      if (e.args[2]) s += ":" + Print(*e.args[2]);
      return s;
    }
    case ExprKind::kUnary: return std::string(OpText(e.op)) + Wrap(*e.args[0], 13);
    case ExprKind::kBinary: {
      const int p = Precedence(e);
      if (e.op == Op::kPow) return Wrap(*e.args[0], p + 1) + " ** " + Wrap(*e.args[1], 13);  // right-assoc
      return Wrap(*e.args[0], p) + " " + OpText(e.op) + " " + Wrap(*e.args[1], p + 1);
    }
    case ExprKind::kCompare: {
      std::string s = Wrap(*e.args[0], 7);
      for (size_t i = 0; i < e.ops.size(); ++i) s += std::string(" ") + OpText(e.ops[i]) + " " + Wrap(*e.args[i + 1], 7);
      return s;
    }
    case ExprKind::kAnd:
    case ExprKind::kOr: {
      const int p = Precedence(e);
      std::string s;
      for (size_t i = 0; i < e.args.size(); ++i) {
        s += (i ? (e.kind == ExprKind::kAnd ? " and " : " or ") : "") + Wrap(*e.args[i], p + 1);
      }
      return s;
    }
    case ExprKind::kNot: return "not " + Wrap(*e.args[0], 5);
    case ExprKind::kIfExp:
      return Wrap(*e.args[1], 3) + " if " + Wrap(*e.args[0], 3) + " else " + Wrap(*e.args[2], 2);
    case ExprKind::kTuple:
      if (e.args.size() == 1) return "(" + Print(*e.args[0]) + ",)";
      return e.parenthesized || e.args.empty() ? "(" + Join(e.args, 0) + ")" : Join(e.args, 0);
    case ExprKind::kList: return "[" + Join(e.args, 0) + "]";
    case ExprKind::kDict: {
      std::string s = "{";
      for (size_t i = 0; i + 1 < e.args.size(); i += 2) {
        s += (i ? ", " : "") + Print(*e.args[i]) + ": " + Print(*e.args[i + 1]);
      }
      return s + "}";
    }
    case ExprKind::kLambda: return "lambda: ...";
    case ExprKind::kComprehension: return "[...]";
    case ExprKind::kUnsupported: return "<" + e.text + ">";
    case ExprKind::kError: return "<error>";
  }
  return "";
}

void PrintBlock(const Block& block, int depth, std::string& out);

void PrintFunction(const Function& fn, int depth, std::string& out) {
  const std::string pad(4 * depth, ' ');
  for (const Decorator& d : fn.decorators) out += pad + "@" + Print(*d.expr) + "\n";
  out += pad + "def " + fn.name + "(";
  for (size_t i = 0; i < fn.params.size(); ++i) {
    const Param& p = fn.params[i];
    out += (i ? ", " : "") + p.name;
    if (p.annotation) out += ": " + Print(*p.annotation);
    if (p.default_value) out += (p.annotation ? " = " : "=") + Print(*p.default_value);
  }
  out += ")";
  if (fn.returns) out += " -> " + Print(*fn.returns);
  out += ":\n";
  if (!fn.docstring.empty()) {
    Expr doc;
    doc.kind = ExprKind::kString;
    doc.text = fn.docstring;
    out += pad + "    " + Print(doc) + "\n";
  }
  if (fn.body.empty() && fn.docstring.empty()) out += pad + "    pass\n";
  PrintBlock(fn.body, depth + 1, out);
}

void PrintStmt(const Stmt& s, int depth, std::string& out) {
  const std::string pad(4 * depth, ' ');
  switch (s.kind) {
    case StmtKind::kExpr: out += pad + Print(*s.value) + "\n"; return;
    case StmtKind::kAssign: {
      out += pad;
      for (const ExprPtr& t : s.targets) out += Print(*t) + " = ";
      out += Print(*s.value) + "\n";
      return;
    }
    case StmtKind::kAugAssign:
      out += pad + Print(*s.targets[0]) + " " + OpText(s.op) + "= " + Print(*s.value) + "\n";
      return;
    case StmtKind::kAnnAssign:
      out += pad + Print(*s.targets[0]) + ": " + (s.annotation ? Print(*s.annotation) : "") +
             (s.value ? " = " + Print(*s.value) : "") + "\n";
      return;
    case StmtKind::kIf: {
      out += pad + (s.is_elif ? "elif " : "if ") + Print(*s.value) + ":\n";
      PrintBlock(s.body, depth + 1, out);
      if (s.orelse.size() == 1 && s.orelse[0]->kind == StmtKind::kIf && s.orelse[0]->is_elif) {
        PrintStmt(*s.orelse[0], depth, out);
      } else if (!s.orelse.empty()) {
        out += pad + "else:\n";
        PrintBlock(s.orelse, depth + 1, out);
      }
      return;
    }
    case StmtKind::kFor:
      out += pad + "for " + Print(*s.targets[0]) + " in " + Print(*s.value) + ":\n";
      PrintBlock(s.body, depth + 1, out);
      if (!s.orelse.empty()) {
        out += pad + "else:\n";
        PrintBlock(s.orelse, depth + 1, out);
      }
      return;
    case StmtKind::kReturn: out += pad + "return" + (s.value ? " " + Print(*s.value) : "") + "\n"; return;
    case StmtKind::kPass: out += pad + "pass\n"; return;
    case StmtKind::kImport:
      for (size_t i = 0; i < s.names.size(); ++i) {
        out += pad + "import " + s.names[i];
        if (s.aliases[i] != s.names[i].substr(0, s.names[i].find('.'))) out += " as " + s.aliases[i];
        out += "\n";
      }
      return;
    case StmtKind::kFromImport: {
      out += pad + "from " + s.text + " import ";
      for (size_t i = 0; i < s.names.size(); ++i) {
        out += (i ? ", " : "") + s.names[i] + (s.aliases[i] != s.names[i] ? " as " + s.aliases[i] : "");
      }
      out += "\n";
      return;
    }
    case StmtKind::kFunctionDef: PrintFunction(*s.function, depth, out); return;
    case StmtKind::kWhile: out += pad + "while ...:  # not in the language\n"; return;
    case StmtKind::kUnsupported: out += pad + s.text + " ...  # not in the language\n"; return;
    case StmtKind::kError: out += pad + "# <syntax error>\n"; return;
  }
}

void PrintBlock(const Block& block, int depth, std::string& out) {
  for (const StmtPtr& s : block) PrintStmt(*s, depth, out);
}

}  // namespace

std::string PrintExpr(const Expr& expr) { return Print(expr); }

std::string PrintModule(const Module& module) {
  std::string out;
  PrintBlock(module.imports, 0, out);
  PrintBlock(module.other, 0, out);
  for (const auto& fn : module.functions) {
    if (!out.empty()) out += "\n\n";
    PrintFunction(*fn, 0, out);
  }
  return out;
}

}  // namespace rewardc::compiler
