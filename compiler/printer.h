// Printing the AST back as source (`rewardc fmt`).
//
// Consumes: a Module. Produces: canonical source text: 4-space indentation,
// minimal parentheses, numbers as written. Comments are not in the AST and
// are not printed; to change constants while keeping the user's text, use
// the span-based rewriter instead.
#pragma once

#include <string>

#include "compiler/ast.h"

namespace rewardc::compiler {

std::string PrintModule(const Module& module);
std::string PrintExpr(const Expr& expr);

}  // namespace rewardc::compiler
