// Diagnostics as data: every message the compiler emits.
//
// Emitting a diagnostic (a pass calls Sink::Emit) is separate from rendering
// it (compiler/render.h). Each code is declared once in
// diagnostic_codes.def with its severity, summary and explanation.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "compiler/source.h"

namespace rewardc::compiler {

enum class Severity { kError, kWarning, kNote };

enum class Code {
#define X(id, severity, summary, explanation) id,
#include "compiler/diagnostic_codes.def"
#undef X
};

struct CodeInfo {
  Code code;
  const char* id;  // "E0101"
  Severity severity;
  const char* summary;  // one line
  const char* explanation;
};

// Every registered code, in declaration order.
const std::vector<CodeInfo>& AllCodes();
const CodeInfo& Info(Code code);
std::optional<Code> CodeFromId(std::string_view id);  // "E0101" or "e0101"

// A secondary location with its own message ("the bracket opened here").
struct Label {
  Span span;
  std::string message;
};

struct Diagnostic {
  Code code;
  Severity severity;    // from the registry, unless a pass lowers it
  std::string message;  // lowercase, no trailing period, code in backticks
  Span span;            // the primary location
  std::vector<Label> labels;
  std::vector<std::string> notes;  // "note: ..." lines
  std::vector<std::string> helps;  // "help: ..." lines
};

// Collects diagnostics; drops exact repeats (same code and span), which
// unrolled loops would otherwise produce.
class DiagnosticSink {
 public:
  Diagnostic& Emit(Code code, Span span, std::string message);
  // Whether `d`, returned by Emit, is a repeat that was dropped: callers can
  // skip working out its notes.
  bool Dropped(const Diagnostic& d) const { return &d == &scratch_; }
  // Removes the diagnostic with this code, span and message, if there is one.
  void Remove(Code code, Span span, const std::string& message);
  const std::vector<Diagnostic>& diagnostics() const { return diags_; }
  std::vector<Diagnostic>& diagnostics() { return diags_; }
  int error_count() const;
  int warning_count() const;
  bool has_errors() const { return error_count() > 0; }
  // Sorts by position (stable), so output follows the source.
  void SortByPosition();

 private:
  std::vector<Diagnostic> diags_;
  Diagnostic scratch_;  // returned for dropped repeats, so callers can add notes freely
};

// The closest candidates to `name` by edit distance (at most 3, best first).
std::vector<std::string> Suggest(std::string_view name, const std::vector<std::string>& candidates);
int EditDistance(std::string_view a, std::string_view b);

}  // namespace rewardc::compiler
