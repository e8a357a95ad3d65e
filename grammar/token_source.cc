#include "grammar/token_source.h"

#include <utility>

#include "RewardLexer.h"

namespace rewardc::grammar {
namespace {

using antlr4::CommonToken;
using gen::RewardLexer;
using antlr4::Token;

bool IsOpen(size_t type) {
  return type == RewardLexer::LPAREN || type == RewardLexer::LBRACK ||
         type == RewardLexer::LBRACE;
}
bool IsClose(size_t type) {
  return type == RewardLexer::RPAREN || type == RewardLexer::RBRACK ||
         type == RewardLexer::RBRACE;
}
size_t CloserOf(size_t open) {
  if (open == RewardLexer::LPAREN) return RewardLexer::RPAREN;
  if (open == RewardLexer::LBRACK) return RewardLexer::RBRACK;
  return RewardLexer::RBRACE;
}
char CloserChar(size_t close) {
  if (close == RewardLexer::RPAREN) return ')';
  if (close == RewardLexer::RBRACK) return ']';
  return '}';
}
// keywords that open a block and must end their line with `:`
bool IsBlockKeyword(size_t type) {
  switch (type) {
    case RewardLexer::DEF:
    case RewardLexer::IF:
    case RewardLexer::ELIF:
    case RewardLexer::ELSE:
    case RewardLexer::FOR:
    case RewardLexer::WHILE:
    case RewardLexer::CLASS:
    case RewardLexer::WITH:
    case RewardLexer::TRY:
    case RewardLexer::EXCEPT:
    case RewardLexer::FINALLY:
      return true;
    default:
      return false;
  }
}
// number of code points in a UTF-8 string
size_t CodePoints(const std::string& s) {
  size_t n = 0;
  for (unsigned char c : s) n += (c & 0xC0) != 0x80;
  return n;
}

}  // namespace

LayoutTokenSource::LayoutTokenSource(antlr4::Lexer* lexer) : lexer_(lexer) {}

LayoutTokenSource::Indent LayoutTokenSource::Measure(const std::string& ws) const {
  Indent in;
  for (char c : ws) {
    if (c == '\t') {
      in.width8 = (in.width8 / 8 + 1) * 8;
      in.width1 += 1;
    } else if (c == ' ') {
      in.width8 += 1;
      in.width1 += 1;
    } else if (c == '\f') {
      in = Indent{};  // a form feed resets the column, as in CPython
    }
  }
  return in;
}

void LayoutTokenSource::Report(LayoutIssueKind kind, const Token& at, std::string text) {
  LayoutIssue issue{kind, at.getLine(), at.getCharPositionInLine(), at.getStartIndex(),
                    at.getStopIndex() + 1, text.empty() ? at.getText() : std::move(text)};
  issues_.push_back(std::move(issue));
}

LayoutTokenSource::TokenPtr LayoutTokenSource::MakeToken(size_t type, const std::string& text,
                                                         const Token& at, bool after) {
  // a source is required: ANTLR's error recovery asks a token for its source
  auto tok = std::make_unique<CommonToken>(std::make_pair(static_cast<antlr4::TokenSource*>(this), lexer_->getInputStream()),
                                           type, Token::DEFAULT_CHANNEL, 0, 0);
  tok->setText(text);
  tok->setLine(at.getLine());
  if (after) {
    // just past `at` (at is on one line for every caller)
    tok->setCharPositionInLine(at.getCharPositionInLine() + CodePoints(at.getText()));
    tok->setStartIndex(at.getStopIndex() + 1);
    tok->setStopIndex(at.getStopIndex());
  } else {
    tok->setCharPositionInLine(at.getCharPositionInLine());
    tok->setStartIndex(at.getStartIndex());
    tok->setStopIndex(at.getStartIndex() - 1);
  }
  return tok;
}

// Reads raw tokens until a logical line with at least one token is complete
// (into next_line_ / next_indent_), or input ends.
void LayoutTokenSource::ReadLogicalLine() {
  next_line_.clear();
  have_next_ = false;
  if (at_eof_) return;
  while (true) {
    TokenPtr tok = lexer_->nextToken();
    const size_t type = tok->getType();
    if (type == Token::EOF) {
      at_eof_ = true;
      if (!brackets_.empty()) {
        const Token& open = *brackets_.front();
        Report(LayoutIssueKind::kUnclosedBracket, open);
        truncated_ = true;
        brackets_.clear();
      }
      eof_ = std::move(tok);
      break;
    }
    if (tok->getChannel() != Token::DEFAULT_CHANNEL) {
      // whitespace at the very start of the file is the first line's indentation
      if (type == RewardLexer::WS && tok->getStartIndex() == 0) pending_ws_ = Measure(tok->getText());
      continue;
    }
    if (type == RewardLexer::NEWLINE) {
      if (!brackets_.empty()) continue;  // implicit line joining inside brackets
      std::string text = tok->getText();
      size_t i = 0;
      while (i < text.size() && (text[i] == '\r' || text[i] == '\n')) ++i;
      pending_ws_ = Measure(text.substr(i));
      if (next_line_.empty()) continue;  // blank or comment-only line
      break;
    }
    if (type == RewardLexer::UNKNOWN_CHAR) {
      Report(LayoutIssueKind::kUnknownChar, *tok);
      continue;
    }
    if (type == RewardLexer::UNTERMINATED_STRING) {
      Report(LayoutIssueKind::kUnterminatedString, *tok);
      static_cast<CommonToken*>(tok.get())->setType(RewardLexer::STRING);
      // the string swallowed the rest of its line, closing brackets included
      while (!brackets_.empty() && brackets_.back()->getLine() == tok->getLine()) brackets_.pop_back();
    }
    if (++file_tokens_ > kMaxFileTokens ||
        static_cast<int>(next_line_.size()) >= kMaxLineTokens) {
      Report(LayoutIssueKind::kTooManyTokens, *tok);
      truncated_ = true;
      at_eof_ = true;
      eof_ = MakeToken(Token::EOF, "<EOF>", *tok, false);
      brackets_.clear();
      break;
    }
    if (IsOpen(type)) {
      if (static_cast<int>(brackets_.size()) >= kMaxBracketDepth) {
        Report(LayoutIssueKind::kTooDeep, *tok);
        truncated_ = true;
        at_eof_ = true;
        eof_ = MakeToken(Token::EOF, "<EOF>", *tok, false);
        brackets_.clear();
        break;
      }
      brackets_.push_back(std::make_unique<CommonToken>(tok.get()));
    } else if (IsClose(type)) {
      if (brackets_.empty()) {
        Report(LayoutIssueKind::kUnmatchedClose, *tok);
        continue;  // dropped: the parser would only repeat the complaint
      }
      const size_t want = CloserOf(brackets_.back()->getType());
      if (want != type) {
        LayoutIssue& issue = (Report(LayoutIssueKind::kMismatchedClose, *tok), issues_.back());
        issue.other_line = brackets_.back()->getLine();
        issue.other_column = brackets_.back()->getCharPositionInLine();
        // expected closer, then the one found (GCC 12 misreports string assignment here)
        issue.text.clear();
        issue.text.push_back(CloserChar(want));
        issue.text.append(tok->getText());
        static_cast<CommonToken*>(tok.get())->setType(want);  // read it as the right closer
      }
      brackets_.pop_back();
    }
    if (next_line_.empty()) next_indent_ = pending_ws_;
    next_line_.push_back(std::move(tok));
  }
  have_next_ = !next_line_.empty();
}

// Queues line_ for the parser: indentation changes, the line's tokens with
// repairs, and a NEWLINE. next_is_deeper says whether a block follows.
void LayoutTokenSource::EmitLine(bool next_is_deeper) {
  const Token& first = *line_.front();

  // indentation relative to the enclosing blocks
  const Indent top = indents_.empty() ? Indent{} : indents_.back();
  auto tab_dependent = [](Indent a, Indent b) {
    return (a.width8 < b.width8) != (a.width1 < b.width1) ||
           (a.width8 == b.width8) != (a.width1 == b.width1);
  };
  if (tab_dependent(line_indent_, top)) {
    // its level depends on the tab width: report once, then read it with
    // 8-column tabs (as a block only where a header opened one)
    if (!reported_tabs_) Report(LayoutIssueKind::kTabsSpaces, first);
    reported_tabs_ = true;
    line_indent_.width1 = line_indent_.width8;
    if (line_indent_.width8 > top.width8 && !last_opened_block_) line_indent_ = top;
  }
  if (line_indent_.width8 > top.width8) {
    if (static_cast<int>(indents_.size()) >= kMaxIndentDepth) {
      Report(LayoutIssueKind::kTooDeep, first);
      truncated_ = true;
      eof_ = MakeToken(Token::EOF, "<EOF>", first, false);  // before `first` goes with line_
      line_.clear();
      next_line_.clear();
      have_next_ = false;
      at_eof_ = true;
      return;
    }
    Indent level = line_indent_;
    if (!last_opened_block_) {
      // no header opens this block: a phantom level keeps the lines that follow at
      // the same depth together, and the parser never sees it. On the first line
      // of the file it is the file's margin, not a mistake (a method's body
      // copied out of its class keeps the class's indentation).
      if (emitted_line_ || !indents_.empty()) Report(LayoutIssueKind::kUnexpectedIndent, first);
      level.phantom = true;
    } else {
      out_.push_back(MakeToken(RewardLexer::INDENT, "<INDENT>", first, false));
    }
    indents_.push_back(level);
  } else if (line_indent_.width8 < top.width8) {
    while (!indents_.empty() && indents_.back().width8 > line_indent_.width8) {
      const int below = indents_.size() >= 2 ? indents_[indents_.size() - 2].width8 : 0;
      if (below < line_indent_.width8) {
        // between two levels: no block matches. Read the line at the nearer one
        // (the outer on a tie), but never at the top level of the file.
        Report(LayoutIssueKind::kBadDedent, first);
        const int to_outer = line_indent_.width8 - below;
        const int to_inner = indents_.back().width8 - line_indent_.width8;
        if (indents_.size() >= 2 && to_outer <= to_inner) {
          if (!indents_.back().phantom) out_.push_back(MakeToken(RewardLexer::DEDENT, "<DEDENT>", first, false));
          indents_.pop_back();
        }
        break;
      }
      if (!indents_.back().phantom) out_.push_back(MakeToken(RewardLexer::DEDENT, "<DEDENT>", first, false));
      indents_.pop_back();
    }
  }

  // repairs of block headers, only when an indented block follows
  const Token& last = *line_.back();
  const bool ends_with_colon = last.getType() == RewardLexer::COLON;
  bool add_def = false;
  bool add_colon = false;
  if (next_is_deeper) {
    if (IsBlockKeyword(first.getType())) {
      add_colon = !ends_with_colon;
      if (add_colon) Report(LayoutIssueKind::kMissingColon, last, first.getText());
    } else if (indents_.empty() && first.getType() == RewardLexer::NAME && line_.size() >= 3 &&
               line_[1]->getType() == RewardLexer::LPAREN) {
      // `name(...)` or `name(...):` alone on a top-level line, then a block
      const size_t close = line_.size() - (ends_with_colon ? 2 : 1);
      int depth = 0;
      size_t match = 0;
      for (size_t i = 1; i < line_.size(); ++i) {
        const size_t t = line_[i]->getType();
        if (IsOpen(t)) ++depth;
        if (IsClose(t) && --depth == 0) {
          match = i;
          break;
        }
      }
      if (match == close && line_[close]->getType() == RewardLexer::RPAREN) {
        add_def = true;
        add_colon = !ends_with_colon;
        Report(LayoutIssueKind::kMissingDef, first);
      }
    }
  }

  last_opened_block_ = ends_with_colon || add_colon;
  if (add_def) out_.push_back(MakeToken(RewardLexer::DEF, "def", first, false));
  TokenPtr after_last = MakeToken(RewardLexer::NEWLINE, "\n", last, true);
  TokenPtr colon = add_colon ? MakeToken(RewardLexer::COLON, ":", last, true) : nullptr;
  for (TokenPtr& tok : line_) out_.push_back(std::move(tok));
  if (colon) out_.push_back(std::move(colon));
  out_.push_back(std::move(after_last));
  line_.clear();
  emitted_line_ = true;
}

std::unique_ptr<Token> LayoutTokenSource::nextToken() {
  while (out_.empty()) {
    if (!started_) {
      started_ = true;
      ReadLogicalLine();
      line_ = std::move(next_line_);
      line_indent_ = next_indent_;
      have_line_ = have_next_;
    }
    if (have_line_) {
      ReadLogicalLine();
      const bool deeper = have_next_ && next_indent_.width8 > line_indent_.width8;
      EmitLine(deeper);
      line_ = std::move(next_line_);
      line_indent_ = next_indent_;
      have_line_ = have_next_ && !line_.empty();
      continue;
    }
    // end of input: close every open block, then EOF
    if (!eof_) {
      auto eof = std::make_unique<CommonToken>(std::make_pair(static_cast<antlr4::TokenSource*>(this), lexer_->getInputStream()),
                                               Token::EOF, Token::DEFAULT_CHANNEL, 0, 0);
      eof->setText("<EOF>");
      eof_ = std::move(eof);
    }
    while (!indents_.empty()) {
      if (!indents_.back().phantom) out_.push_back(MakeToken(RewardLexer::DEDENT, "<DEDENT>", *eof_, false));
      indents_.pop_back();
    }
    out_.push_back(std::make_unique<CommonToken>(eof_.get()));
  }
  TokenPtr tok = std::move(out_.front());
  out_.pop_front();
  return tok;
}

}  // namespace rewardc::grammar
