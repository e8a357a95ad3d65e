// Tests for grammar/token_source.h: the layout tokens (INDENT, DEDENT,
// NEWLINE) computed over RewardLexer's raw tokens, the repairs and the
// reported layout issues.
#include "grammar/token_source.h"

#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "RewardLexer.h"

namespace rewardc::grammar {
namespace {

using gen::RewardLexer;

// Runs the layout token source over `text`.
struct Layout {
  explicit Layout(const std::string& text) : input(text), lexer(&input), source(&lexer) {
    lexer.removeErrorListeners();
    while (true) {
      std::unique_ptr<antlr4::Token> tok = source.nextToken();
      const size_t type = tok->getType();
      tokens.push_back(type == antlr4::Token::EOF
                           ? "EOF"
                           : std::string(lexer.getVocabulary().getSymbolicName(type)));
      texts.push_back(tok->getText());
      if (type == antlr4::Token::EOF || tokens.size() > 100000) break;
    }
  }

  // The token types as one string: "NAME ASSIGN NUMBER NEWLINE EOF".
  std::string Types() const {
    std::string out;
    for (const std::string& t : tokens) out += (out.empty() ? "" : " ") + t;
    return out;
  }

  bool HasIssue(LayoutIssueKind kind) const {
    for (const LayoutIssue& issue : source.issues()) {
      if (issue.kind == kind) return true;
    }
    return false;
  }

  const LayoutIssue* Issue(LayoutIssueKind kind) const {
    for (const LayoutIssue& issue : source.issues()) {
      if (issue.kind == kind) return &issue;
    }
    return nullptr;
  }

  antlr4::ANTLRInputStream input;
  RewardLexer lexer;
  LayoutTokenSource source;
  std::vector<std::string> tokens;
  std::vector<std::string> texts;
};

TEST(LayoutTokenSourceTest, SimpleStatementEndsWithNewline) {
  Layout l("x = 1\n");
  EXPECT_EQ(l.Types(), "NAME ASSIGN NUMBER NEWLINE EOF");
  EXPECT_TRUE(l.source.issues().empty());
  EXPECT_FALSE(l.source.input_truncated());
}

TEST(LayoutTokenSourceTest, MissingFinalNewlineStillEndsTheLine) {
  EXPECT_EQ(Layout("x = 1").Types(), "NAME ASSIGN NUMBER NEWLINE EOF");
}

TEST(LayoutTokenSourceTest, IndentAndDedentForNestedBlocks) {
  Layout l(
      "def f(a):\n"
      "    if a:\n"
      "        return 1\n"
      "    return 2\n");
  EXPECT_EQ(l.Types(),
            "DEF NAME LPAREN NAME RPAREN COLON NEWLINE "
            "INDENT IF NAME COLON NEWLINE "
            "INDENT RETURN NUMBER NEWLINE "
            "DEDENT RETURN NUMBER NEWLINE "
            "DEDENT EOF");
  EXPECT_TRUE(l.source.issues().empty());
}

TEST(LayoutTokenSourceTest, BlankAndCommentLinesAreIgnored) {
  Layout l(
      "# leading comment\n"
      "\n"
      "def f():\n"
      "\n"
      "        # a comment at another indentation\n"
      "    x = 1\n"
      "   \n"
      "  # and another\n"
      "    return x  # trailing\n");
  EXPECT_EQ(l.Types(),
            "DEF NAME LPAREN RPAREN COLON NEWLINE "
            "INDENT NAME ASSIGN NUMBER NEWLINE "
            "RETURN NAME NEWLINE "
            "DEDENT EOF");
  EXPECT_TRUE(l.source.issues().empty());
}

TEST(LayoutTokenSourceTest, NewlinesInsideBracketsAreDropped) {
  Layout l(
      "x = (1 +\n"
      "        2,\n"
      "  [3,\n"
      "4])\n"
      "y = 5\n");
  EXPECT_EQ(
      l.Types(),
      "NAME ASSIGN LPAREN NUMBER ADD NUMBER COMMA LBRACK NUMBER COMMA NUMBER RBRACK RPAREN NEWLINE "
      "NAME ASSIGN NUMBER NEWLINE EOF");
  EXPECT_TRUE(l.source.issues().empty());
}

TEST(LayoutTokenSourceTest, BackslashJoinsLines) {
  Layout l(
      "def f():\n"
      "    x = 1 + \\\n"
      "2\n"
      "    return x\n");
  EXPECT_EQ(l.Types(),
            "DEF NAME LPAREN RPAREN COLON NEWLINE "
            "INDENT NAME ASSIGN NUMBER ADD NUMBER NEWLINE "
            "RETURN NAME NEWLINE "
            "DEDENT EOF");
  EXPECT_TRUE(l.source.issues().empty());
}

TEST(LayoutTokenSourceTest, DedentToSeveralLevelsAtOnce) {
  Layout l(
      "def f(a):\n"
      "    for i in a:\n"
      "        if i:\n"
      "            x = 1\n"
      "def g():\n"
      "    pass\n");
  EXPECT_EQ(l.Types(),
            "DEF NAME LPAREN NAME RPAREN COLON NEWLINE "
            "INDENT FOR NAME IN NAME COLON NEWLINE "
            "INDENT IF NAME COLON NEWLINE "
            "INDENT NAME ASSIGN NUMBER NEWLINE "
            "DEDENT DEDENT DEDENT DEF NAME LPAREN RPAREN COLON NEWLINE "
            "INDENT PASS NEWLINE "
            "DEDENT EOF");
}

TEST(LayoutTokenSourceTest, EveryOpenBlockIsClosedAtEndOfInput) {
  Layout l(
      "def f(a):\n"
      "    if a:\n"
      "        if a:\n"
      "            return 1");
  EXPECT_EQ(l.Types(),
            "DEF NAME LPAREN NAME RPAREN COLON NEWLINE "
            "INDENT IF NAME COLON NEWLINE "
            "INDENT IF NAME COLON NEWLINE "
            "INDENT RETURN NUMBER NEWLINE "
            "DEDENT DEDENT DEDENT EOF");
}

TEST(LayoutTokenSourceTest, MissingColonIsRepaired) {
  Layout l(
      "def f(a)\n"
      "    return a\n");
  EXPECT_EQ(l.Types(),
            "DEF NAME LPAREN NAME RPAREN COLON NEWLINE "
            "INDENT RETURN NAME NEWLINE "
            "DEDENT EOF");
  const LayoutIssue* issue = l.Issue(LayoutIssueKind::kMissingColon);
  ASSERT_NE(issue, nullptr);
  EXPECT_EQ(issue->line, 1u);
  EXPECT_EQ(issue->text, "def");
}

TEST(LayoutTokenSourceTest, MissingColonAfterIfAndElse) {
  Layout l(
      "def f(a):\n"
      "    if a\n"
      "        return 1\n"
      "    else\n"
      "        return 2\n");
  EXPECT_EQ(l.Types(),
            "DEF NAME LPAREN NAME RPAREN COLON NEWLINE "
            "INDENT IF NAME COLON NEWLINE "
            "INDENT RETURN NUMBER NEWLINE "
            "DEDENT ELSE COLON NEWLINE "
            "INDENT RETURN NUMBER NEWLINE "
            "DEDENT DEDENT EOF");
  int colons = 0;
  for (const LayoutIssue& issue : l.source.issues())
    colons += issue.kind == LayoutIssueKind::kMissingColon;
  EXPECT_EQ(colons, 2);
}

TEST(LayoutTokenSourceTest, NoColonRepairWithoutABlock) {
  // `if` without a following indented block is left to the parser.
  Layout l("if a\nx = 1\n");
  EXPECT_FALSE(l.HasIssue(LayoutIssueKind::kMissingColon));
  EXPECT_EQ(l.Types(), "IF NAME NEWLINE NAME ASSIGN NUMBER NEWLINE EOF");
}

TEST(LayoutTokenSourceTest, MissingDefIsRepaired) {
  Layout l(
      "reward(a, b):\n"
      "    return a\n");
  EXPECT_EQ(l.Types(),
            "DEF NAME LPAREN NAME COMMA NAME RPAREN COLON NEWLINE "
            "INDENT RETURN NAME NEWLINE "
            "DEDENT EOF");
  const LayoutIssue* issue = l.Issue(LayoutIssueKind::kMissingDef);
  ASSERT_NE(issue, nullptr);
  EXPECT_EQ(issue->line, 1u);
  EXPECT_EQ(issue->column, 0u);
  EXPECT_FALSE(l.HasIssue(LayoutIssueKind::kMissingColon));
}

TEST(LayoutTokenSourceTest, MissingDefAndColonAreBothRepaired) {
  Layout l(
      "reward(a)\n"
      "    return a\n");
  EXPECT_EQ(l.Types(),
            "DEF NAME LPAREN NAME RPAREN COLON NEWLINE "
            "INDENT RETURN NAME NEWLINE "
            "DEDENT EOF");
  EXPECT_TRUE(l.HasIssue(LayoutIssueKind::kMissingDef));
}

TEST(LayoutTokenSourceTest, CallWithoutBlockIsNotADefinition) {
  Layout l("f(a)\nx = 1\n");
  EXPECT_FALSE(l.HasIssue(LayoutIssueKind::kMissingDef));
  EXPECT_EQ(l.Types(), "NAME LPAREN NAME RPAREN NEWLINE NAME ASSIGN NUMBER NEWLINE EOF");
}

TEST(LayoutTokenSourceTest, UnclosedBracketTruncatesInput) {
  Layout l(
      "def f(a):\n"
      "    return (a +\n"
      "    1\n");
  EXPECT_TRUE(l.source.input_truncated());
  const LayoutIssue* issue = l.Issue(LayoutIssueKind::kUnclosedBracket);
  ASSERT_NE(issue, nullptr);
  EXPECT_EQ(issue->line, 2u);
  EXPECT_EQ(issue->column, 11u);
  EXPECT_EQ(l.tokens.back(), "EOF");
}

TEST(LayoutTokenSourceTest, UnmatchedAndMismatchedClosingBrackets) {
  Layout unmatched("x = 1)\n");
  EXPECT_TRUE(unmatched.HasIssue(LayoutIssueKind::kUnmatchedClose));
  // the stray bracket is dropped
  EXPECT_EQ(unmatched.Types(), "NAME ASSIGN NUMBER NEWLINE EOF");

  Layout mismatched("x = (1]\n");
  EXPECT_TRUE(mismatched.HasIssue(LayoutIssueKind::kMismatchedClose));
}

TEST(LayoutTokenSourceTest, BracketDepthLimit) {
  const std::string ok =
      "x = " + std::string(kMaxBracketDepth, '(') + "1" + std::string(kMaxBracketDepth, ')') + "\n";
  Layout within(ok);
  EXPECT_FALSE(within.HasIssue(LayoutIssueKind::kTooDeep));
  EXPECT_FALSE(within.source.input_truncated());

  const std::string deep = "x = " + std::string(kMaxBracketDepth + 1, '(') + "1" +
                           std::string(kMaxBracketDepth + 1, ')') + "\n";
  Layout over(deep);
  const LayoutIssue* issue = over.Issue(LayoutIssueKind::kTooDeep);
  ASSERT_NE(issue, nullptr);
  EXPECT_EQ(issue->column, 4u + kMaxBracketDepth);  // the first bracket past the limit
  EXPECT_TRUE(over.source.input_truncated());
  EXPECT_EQ(over.tokens.back(), "EOF");
}

TEST(LayoutTokenSourceTest, LineTokenLimit) {
  std::string line = "x = 1";
  for (int i = 0; i < kMaxLineTokens; ++i) line += " + 1";
  Layout l(line + "\n");
  EXPECT_TRUE(l.HasIssue(LayoutIssueKind::kTooManyTokens));
  EXPECT_TRUE(l.source.input_truncated());
}

TEST(LayoutTokenSourceTest, TabsAndSpacesInconsistency) {
  // one tab is 8 columns wide, or 1: the line is in the block or not
  Layout l(
      "def f(a):\n"
      "    if a:\n"
      "        x = 1\n"
      "\tx = 2\n"
      "    return x\n");
  const LayoutIssue* issue = l.Issue(LayoutIssueKind::kTabsSpaces);
  ASSERT_NE(issue, nullptr);
  EXPECT_EQ(issue->line, 4u);
}

TEST(LayoutTokenSourceTest, ConsistentTabsAreFine) {
  Layout l(
      "def f(a):\n"
      "\tif a:\n"
      "\t\treturn 1\n"
      "\treturn 2\n");
  EXPECT_TRUE(l.source.issues().empty());
  EXPECT_EQ(l.Types(),
            "DEF NAME LPAREN NAME RPAREN COLON NEWLINE "
            "INDENT IF NAME COLON NEWLINE "
            "INDENT RETURN NUMBER NEWLINE "
            "DEDENT RETURN NUMBER NEWLINE "
            "DEDENT EOF");
}

TEST(LayoutTokenSourceTest, BadDedentIsReported) {
  Layout l(
      "def f(a):\n"
      "    if a:\n"
      "        x = 1\n"
      "      return x\n");
  const LayoutIssue* issue = l.Issue(LayoutIssueKind::kBadDedent);
  ASSERT_NE(issue, nullptr);
  EXPECT_EQ(issue->line, 4u);
}

TEST(LayoutTokenSourceTest, UnknownCharAndUnterminatedString) {
  Layout unknown("x = $1\n");
  const LayoutIssue* issue = unknown.Issue(LayoutIssueKind::kUnknownChar);
  ASSERT_NE(issue, nullptr);
  EXPECT_EQ(issue->column, 4u);
  EXPECT_EQ(unknown.Types(), "NAME ASSIGN NUMBER NEWLINE EOF");

  Layout string("x = 'abc\ny = 1\n");
  EXPECT_TRUE(string.HasIssue(LayoutIssueKind::kUnterminatedString));
  // the parser sees a string, and the next line is read normally
  EXPECT_EQ(string.Types(), "NAME ASSIGN STRING NEWLINE NAME ASSIGN NUMBER NEWLINE EOF");
}

TEST(LayoutTokenSourceTest, IndentDepthLimit) {
  std::string text;
  for (int depth = 0; depth <= kMaxIndentDepth + 1; ++depth) {
    text += std::string(4 * depth, ' ') + "if a:\n";
  }
  text += std::string(4 * (kMaxIndentDepth + 2), ' ') + "pass\n";
  Layout l(text);
  EXPECT_TRUE(l.HasIssue(LayoutIssueKind::kTooDeep));
  EXPECT_TRUE(l.source.input_truncated());
}

}  // namespace
}  // namespace rewardc::grammar
