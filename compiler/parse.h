// Parsing: reward text to AST.
//
// Consumes: a SourceFile. Produces: a Module (AST) and syntax diagnostics in
// the sink. This is the only compiler file that sees ANTLR. It never fails:
// text it cannot read becomes kError nodes, already diagnosed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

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

// ANTLR keeps what its prediction learns (DFA states and the contexts they
// share) in tables that live as long as the process and grow with each new
// kind of text: a few hundred states for every reward and formula of the
// tests and the paper, but without bound, about 6 KB a state, in a process
// that reads arbitrary text (a fuzzer, a long-lived service). Every
// kPredictionCheckInterval parses the parser's states are counted, and past
// kMaxPredictionStates the tables are emptied, to be relearned. Parses may
// run on several threads: counting and emptying wait for the running ones.
inline constexpr size_t kMaxPredictionStates = 10000;
inline constexpr uint64_t kPredictionCheckInterval = 64;
// The parser's DFA states now (all decisions), and how often the tables
// were emptied.
size_t PredictionStates();
int PredictionCacheResets();
// For tests: another bound, checked after every parse (0 restores both).
void SetPredictionStateLimitForTesting(size_t limit);

// The version of the ANTLR C++ runtime the parser runs on, e.g. "ANTLR runtime 4.9".
std::string AntlrRuntimeVersion();

}  // namespace rewardc::compiler
