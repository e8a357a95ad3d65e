// Reward components: the additive terms of a returned expression, and what
// a component's name may be.
//
// Consumes: the returned expression and a way to see through variables.
// Produces: the terms, each with its expression, name and sign. Shared by the
// checker (task rules, CheckResult) and lowering (per-component outputs), so
// both agree on what a component is.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "compiler/ast.h"
#include "compiler/source.h"

namespace rewardc::compiler {

struct Term {
  const Expr* expr = nullptr;  // the term (a Name for a variable that is a term)
  std::string name;            // the variable name, or the term's source text
  bool negated = false;        // subtracted, or scaled by a negative constant
};

// Given a Name expression, the expression that defined the variable when it
// has exactly one definition reaching the return; null otherwise.
using DefinitionOf = std::function<const Expr*(const Expr& name)>;

// Splits `e` into additive terms: through `+`, `-`, unary `-`, and variables
// whose single definition is itself such a sum. Constant offsets are not terms.
std::vector<Term> DecomposeSum(const Expr& e, const DefinitionOf& definition, const SourceFile& src);

// --- Component names ---
// A name comes from reward text (a dict key, a variable, a term's source
// text) and ends up as a JSON key, a CSV column, a line of a terminal report
// and of the text the LLM is shown; never in generated code (runtime/native.h).
// The rule, checked on every string key of a dict (E0111): 1 to
// kMaxComponentNameLength code points, not all spaces, and none of: control
// characters (C0, DEL, C1: line breaks, tabs, escape sequences), the line
// and paragraph separators U+2028 / U+2029, invisible formatting characters
// (bidirectional controls, zero-width characters, the byte-order mark, tag
// characters) and noncharacters. So a name is one line of visible text in
// every output, and the text a reader sees is the name.
inline constexpr int kMaxComponentNameLength = 64;  // code points

// What breaks the rule ("contains a line break (U+000A) at character 2"), or
// empty for a valid name.
std::string ComponentNameProblem(std::string_view name);

// The name for a diagnostic's message: in double quotes, with everything the
// rule forbids (and quotes and backslashes) written as Python escapes
// (`\n`, `\x1b`, `\u202e`), and cut after 48 code points.
std::string QuotedName(std::string_view name);

// A valid name from the source text of a term: `#` comments dropped, runs of
// whitespace and forbidden characters as one space, longer text cut to fit
// (ending in "...") with room left for DecomposeSum's " #2".
std::string TermName(std::string_view source_text);

}  // namespace rewardc::compiler
