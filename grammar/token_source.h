// Python-style layout for the reward language's token stream.
//
// Consumes: the raw tokens of RewardLexer. Produces: the tokens the parser
// reads, with INDENT / DEDENT computed from leading whitespace, NEWLINE
// dropped inside brackets and on blank lines, and a few repairs of common
// LLM slips (a `def` line without its `:`, a definition written without
// `def`) so that parsing can go on past them. Every repair and every layout
// problem is recorded as a LayoutIssue; the parser never sees bad tokens.
// An indented first line sets the file's margin (code cut out of a class).
#pragma once

#include <cstddef>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "antlr4-runtime.h"
#include "grammar/limits.h"

namespace rewardc::grammar {

enum class LayoutIssueKind {
  kUnknownChar,          // a character that starts no token
  kUnterminatedString,   // a quote with no closing quote on its line
  kUnclosedBracket,      // an opening bracket never closed (reported at the bracket)
  kUnmatchedClose,       // a closing bracket with no opening one
  kMismatchedClose,      // `(` closed by `]`
  kBadDedent,            // an unindent to a level that no outer block has
  kUnexpectedIndent,     // a deeper line that no block header opens (read at the outer level)
  kTabsSpaces,           // indentation whose meaning depends on the tab width
  kMissingColon,         // a block header without `:` (repaired)
  kMissingDef,           // `name(args)` at top level followed by a block (repaired)
  kTooDeep,              // kMaxBracketDepth or kMaxIndentDepth exceeded (input cut here)
  kTooManyTokens,        // kMaxLineTokens or kMaxFileTokens exceeded (input cut here)
};

struct LayoutIssue {
  LayoutIssueKind kind;
  size_t line;         // 1-based
  size_t column;       // 0-based, in code points
  size_t start;        // code point offset of the first character
  size_t stop;         // code point offset past the last character
  std::string text;    // the token text, or the bracket / keyword concerned
  size_t other_line = 0;    // a related position (the opening bracket), if any
  size_t other_column = 0;
};

class LayoutTokenSource : public antlr4::TokenSource {
 public:
  explicit LayoutTokenSource(antlr4::Lexer* lexer);

  std::unique_ptr<antlr4::Token> nextToken() override;
  size_t getLine() const override { return lexer_->getLine(); }
  size_t getCharPositionInLine() override { return lexer_->getCharPositionInLine(); }
  antlr4::CharStream* getInputStream() override { return lexer_->getInputStream(); }
  std::string getSourceName() override { return lexer_->getSourceName(); }
  antlr4::TokenFactory<antlr4::CommonToken>* getTokenFactory() override {
    return lexer_->getTokenFactory();
  }

  const std::vector<LayoutIssue>& issues() const { return issues_; }
  // True when input was cut short or a bracket never closed: the parser's
  // complaints about the end of input are then consequences, not news.
  bool input_truncated() const { return truncated_; }

 private:
  using TokenPtr = std::unique_ptr<antlr4::Token>;
  // Indentation of one line, measured two ways (Python's TabError rule).
  struct Indent {
    int width8 = 0;  // tabs advance to the next multiple of 8
    int width1 = 0;  // tabs count as one column
    bool phantom = false;  // pushed for an unexpected indent: no INDENT / DEDENT tokens
  };

  void ReadLogicalLine();  // fills line_ with the next non-blank logical line
  void EmitLine(bool next_is_deeper);
  TokenPtr MakeToken(size_t type, const std::string& text, const antlr4::Token& at, bool after);
  void Report(LayoutIssueKind kind, const antlr4::Token& at, std::string text = {});
  Indent Measure(const std::string& whitespace) const;

  antlr4::Lexer* lexer_;
  std::deque<TokenPtr> out_;          // tokens ready for the parser
  std::vector<TokenPtr> line_;        // the current logical line (default channel only)
  Indent line_indent_;                // its indentation
  bool have_line_ = false;
  std::vector<TokenPtr> next_line_;   // one line of lookahead
  Indent next_indent_;
  bool have_next_ = false;
  Indent pending_ws_;                 // indentation carried by the last NEWLINE
  bool at_eof_ = false;
  TokenPtr eof_;
  std::vector<Indent> indents_;       // the indentation stack, outermost first
  std::vector<TokenPtr> brackets_;    // open brackets, innermost last
  std::vector<LayoutIssue> issues_;
  bool truncated_ = false;
  int file_tokens_ = 0;
  bool started_ = false;
  bool last_opened_block_ = false;  // the previous logical line ended with `:`
  bool emitted_line_ = false;       // a logical line has been queued (the margin is set)
  bool reported_tabs_ = false;      // kTabsSpaces is reported once per file
};

}  // namespace rewardc::grammar
