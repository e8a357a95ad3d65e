// Parsing: reward text to AST.
//
// Consumes: a SourceFile. Produces: a Module (AST) and syntax diagnostics in
// the sink. This is the only compiler file that sees ANTLR. It never fails:
// text it cannot read becomes kError nodes, already diagnosed.
#pragma once

#include "compiler/ast.h"
#include "compiler/diagnostics.h"
#include "compiler/source.h"

namespace rewardc::compiler {

// Largest reward code accepted: a reward is a few kB; 1 MiB bounds time and memory.
// (In an LLM answer only the code counts: the prose around it is blanked.)
inline constexpr size_t kMaxSourceBytes = 1 << 20;
// Largest input accepted at all, prose included: an LLM client caps answers at 8 MiB.
inline constexpr size_t kMaxInputBytes = 16 << 20;
// The bytes of code a source holds: what is not blank in SourceFile::code().
size_t CodeBytes(const std::string& code);
// Syntax errors reported per file before the rest is skipped: past a few,
// later ones are mostly consequences of the first.
inline constexpr int kMaxSyntaxErrors = 10;

Module Parse(const SourceFile& source, DiagnosticSink& sink);

// What a task-file text holds.
enum class ExprText {
  kMetric,  // one expression
  kStl,     // an STL formula: an expression, or `a -> b` (read as implies(a, b))
};
// Parses one expression (null, with diagnostics, when it cannot be read).
ExprPtr ParseExpression(const SourceFile& source, ExprText what, DiagnosticSink& sink);

}  // namespace rewardc::compiler
