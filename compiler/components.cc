#include "compiler/components.h"

#include <algorithm>
#include <cstdint>
#include <map>

#include <fmt/format.h>

#include "compiler/source.h"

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
  out.push_back({&e, TermName(src.Text(e.span)), negated != NegativeScale(e)});
}

// What the rule forbids in a name, as a short description; null when cp may be in one.
const char* Forbidden(int32_t cp) {
  if (cp == '\n' || cp == '\r' || cp == 0x0B || cp == 0x0C || cp == 0x85) return "a line break";
  if (cp == '\t') return "a tab";
  if (cp < 0x20 || cp == 0x7F || (cp >= 0x80 && cp <= 0x9F)) return "a control character";
  if (cp == 0x2028 || cp == 0x2029) return "a line or paragraph separator";
  if (cp == 0x061C || cp == 0x200E || cp == 0x200F || (cp >= 0x202A && cp <= 0x202E) ||
      (cp >= 0x2066 && cp <= 0x2069))
    return "a bidirectional control character";
  if (cp == 0x00AD || cp == 0x180E || (cp >= 0x200B && cp <= 0x200D) ||
      (cp >= 0x2060 && cp <= 0x2064) || cp == 0xFEFF || (cp >= 0xE0000 && cp <= 0xE007F))
    return "an invisible formatting character";
  if ((cp >= 0xFDD0 && cp <= 0xFDEF) || (cp & 0xFFFE) == 0xFFFE) return "a noncharacter";
  return nullptr;
}

bool IsSpace(int32_t cp) {
  return cp == ' ' || cp == '\t' || cp == '\n' || cp == '\r' || cp == 0x0C || cp == 0x0B;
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

std::string ComponentNameProblem(std::string_view name) {
  int count = 0;
  bool visible = false;
  for (size_t i = 0; i < name.size();) {
    const int32_t cp = NextCodePoint(name, &i);
    ++count;
    if (cp < 0) return fmt::format("is not valid UTF-8 at character {}", count);
    if (const char* what = Forbidden(cp))
      return fmt::format("contains {} (U+{:04X}) at character {}", what, cp, count);
    visible |= cp != ' ' && cp != 0x3000 && cp != 0xA0;
  }
  if (count == 0) return "is empty";
  if (!visible) return "is only spaces";
  if (count > kMaxComponentNameLength)
    return fmt::format("is {} characters long, more than {}", count, kMaxComponentNameLength);
  return "";
}

std::string QuotedName(std::string_view name) {
  constexpr int kShown = 48;
  std::string out = "\"";
  int count = 0;
  for (size_t i = 0; i < name.size();) {
    if (++count > kShown) {
      out += "...";
      break;
    }
    const size_t at = i;
    const int32_t cp = NextCodePoint(name, &i);
    if (cp < 0) {
      out += fmt::format("\\x{:02x}", static_cast<unsigned char>(name[at]));
    } else if (cp == '"' || cp == '\\') {
      out += '\\';
      out += static_cast<char>(cp);
    } else if (cp == '\n') {
      out += "\\n";
    } else if (cp == '\t') {
      out += "\\t";
    } else if (cp == '\r') {
      out += "\\r";
    } else if (Forbidden(cp) != nullptr) {
      out += cp <= 0xFF     ? fmt::format("\\x{:02x}", cp)
             : cp <= 0xFFFF ? fmt::format("\\u{:04x}", cp)
                            : fmt::format("\\U{:08x}", cp);
    } else {
      AppendUtf8(out, cp);
    }
  }
  return out + "\"";
}

std::string TermName(std::string_view source_text) {
  // room for " #NN" (DecomposeSum's occurrence number) and "..."
  constexpr int kKept = kMaxComponentNameLength - 8;
  std::string out;
  int count = 0;
  bool space = false;  // a space is owed before the next visible character
  // Appends cp (a space for what a name may not hold); false once the name is full.
  const auto put = [&](int32_t cp) {
    if (cp < 0 || IsSpace(cp) || Forbidden(cp) != nullptr) {
      space = !out.empty();
      return true;
    }
    if (count + (space ? 1 : 0) >= kKept) {
      out += "...";
      return false;
    }
    if (space) {
      out += ' ';
      ++count;
      space = false;
    }
    AppendUtf8(out, cp);
    ++count;
    return true;
  };
  char quote = 0;  // inside a string literal: its quote
  for (size_t i = 0; i < source_text.size();) {
    const int32_t cp = NextCodePoint(source_text, &i);
    if (quote == 0 && cp == '#') {  // a comment: to the end of its line
      while (i < source_text.size() && source_text[i] != '\n') ++i;
      space = !out.empty();
      continue;
    }
    if (cp == '\'' || cp == '"')
      quote = quote == 0 ? static_cast<char>(cp) : (quote == cp ? 0 : quote);
    if (!put(cp)) return out;
    // an escaped character cannot close the string
    if (cp == '\\' && quote != 0 && i < source_text.size() && !put(NextCodePoint(source_text, &i)))
      return out;
  }
  return out.empty() ? "term" : out;
}

}  // namespace rewardc::compiler
