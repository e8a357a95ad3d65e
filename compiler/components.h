// Reward components: the additive terms of a returned expression.
//
// Consumes: the returned expression and a way to see through variables.
// Produces: the terms, each with its expression, name and sign. Shared by the
// checker (task rules, CheckResult) and lowering (per-component outputs), so
// both agree on what a component is.
#pragma once

#include <functional>
#include <string>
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

}  // namespace rewardc::compiler
