// Bad input never crashes or hangs: every input ends in a result or a
// diagnostic. Each limit of grammar/token_source.h and compiler/parse.h is
// exercised just past its value.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "compiler/parse.h"
#include "grammar/limits.h"
#include "tests/compiler/test_util.h"

namespace rewardc::compiler::robustness_test {
namespace {

FrontEnd CheckText(const std::string& text) {
  return RunFrontEnd("input.py", text, testing::Task("quadcopter/hovering"));
}

const char* kGood =
    "def reward_function(copter_pos, target_pos):\n"
    "    d = np.linalg.norm(copter_pos - target_pos)\n"
    "    return 1.0 / (1.0 + d)\n";

TEST(Robustness, GoodInputIsClean) {
  FrontEnd fe = CheckText(kGood);
  EXPECT_TRUE(fe.sink.diagnostics().empty()) << testing::Rendered(fe);
}

TEST(Robustness, NulBytesAreReportedWithTheirLine) {
  std::string text = kGood;
  text.insert(text.find("return") + 7, std::string("\0\0", 2));
  FrontEnd fe = CheckText(text);
  ASSERT_TRUE(testing::HasCode(fe, "E0001")) << testing::Rendered(fe);
  EXPECT_EQ(fe.source->Position(fe.sink.diagnostics()[0].span.begin).line, 3);
}

TEST(Robustness, InvalidUtf8IsReported) {
  for (const std::string bad :
       {"\xff", "\xc3", "\xe2\x82", "\xed\xa0\x80", "\xf8\x88\x80\x80\x80", "\xc0\xaf"}) {
    FrontEnd fe =
        CheckText("def reward_function(copter_pos):\n    x = 1.0 # " + bad + "\n    return x\n");
    EXPECT_TRUE(testing::HasCode(fe, "E0001")) << testing::Rendered(fe);
    EXPECT_EQ(fe.sink.error_count(), 1) << testing::Rendered(fe);
  }
}

TEST(Robustness, Utf8InCommentsAndStringsIsFine) {
  FrontEnd fe = CheckText(
      "def reward_function(copter_pos):\n    # höhe über Null — ✓\n    return copter_pos[2]\n");
  EXPECT_TRUE(fe.ok()) << testing::Rendered(fe);
}

TEST(Robustness, TenMegabyteFileIsRejectedBySize) {
  std::string text;
  while (text.size() < 10u << 20) text += "x = 1.0  # padding padding padding padding padding\n";
  FrontEnd fe = CheckText(text);
  ASSERT_EQ(fe.sink.error_count(), 1) << testing::Rendered(fe);
  EXPECT_TRUE(testing::HasCode(fe, "E0002"));
}

TEST(Robustness, DeepParenthesesHitTheNestingLimit) {
  const int depth = 10000;
  std::string text = "def reward_function(copter_pos):\n    return " + std::string(depth, '(') +
                     "1.0" + std::string(depth, ')') + "\n";
  FrontEnd fe = CheckText(text);
  EXPECT_TRUE(testing::HasCode(fe, "E0002")) << testing::Rendered(fe).substr(0, 2000);
  EXPECT_LE(fe.sink.error_count(), 2);
}

TEST(Robustness, NestingJustBelowTheLimitParses) {
  const int depth = grammar::kMaxBracketDepth - 1;
  std::string text = "def reward_function(copter_pos):\n    return " + std::string(depth, '(') +
                     "copter_pos[2]" + std::string(depth, ')') + "\n";
  FrontEnd fe = CheckText(text);
  EXPECT_TRUE(fe.ok()) << testing::Rendered(fe).substr(0, 2000);
}

TEST(Robustness, HundredKilobyteLine) {
  // a long operator chain: past the per-line token limit
  std::string chain = "def reward_function(copter_pos):\n    return copter_pos[2]";
  while (chain.size() < 100000) chain += " + 1.0";
  FrontEnd fe = CheckText(chain + "\n");
  EXPECT_TRUE(testing::HasCode(fe, "E0002")) << testing::Rendered(fe).substr(0, 2000);
  // a long comment and a long string are fine
  FrontEnd comment = CheckText("def reward_function(copter_pos):\n    # " +
                               std::string(100000, 'x') + "\n    return copter_pos[2]\n");
  EXPECT_TRUE(comment.ok()) << testing::Rendered(comment).substr(0, 2000);
}

TEST(Robustness, LongChainsWithinTheLimitDoNotOverflowTheStack) {
  // each of these nests the parse tree and the AST ~2000 deep
  const std::string head = "def reward_function(copter_pos):\n    return ";
  std::string unary;
  for (int i = 0; i < 2000; ++i) unary += "- ";
  std::string power = "1.0";
  for (int i = 0; i < 1200; ++i) power += " ** 1.0";
  std::string nots;
  for (int i = 0; i < 2000; ++i) nots += "not ";
  for (const std::string& body :
       {unary + "copter_pos[2]", power, nots + "True", std::string("copter_pos[2] * ") + power}) {
    FrontEnd fe = CheckText(head + body + "\n");
    EXPECT_FALSE(testing::HasCode(fe, "E0013")) << testing::Rendered(fe).substr(0, 2000);
  }
}

TEST(Robustness, DeepIndentationHitsTheLimit) {
  std::string text = "def reward_function(copter_pos):\n";
  std::string pad = "    ";
  for (int i = 0; i < 60; ++i) {
    text += pad + "if copter_pos[2] > 0:\n";
    pad += " ";
  }
  text += pad + "return 1.0\n    return 0.0\n";
  FrontEnd fe = CheckText(text);
  EXPECT_TRUE(testing::HasCode(fe, "E0002")) << testing::Rendered(fe).substr(0, 2000);
}

TEST(Robustness, MixedTabsAndSpaces) {
  // consistent tabs are fine
  FrontEnd tabs = CheckText("def reward_function(copter_pos):\n\tx = copter_pos[2]\n\treturn x\n");
  EXPECT_TRUE(tabs.ok()) << testing::Rendered(tabs);
  // a tab then 8 spaces: equal at tab width 8, different at width 1
  FrontEnd mixed =
      CheckText("def reward_function(copter_pos):\n\tx = copter_pos[2]\n        return x\n");
  EXPECT_TRUE(testing::HasCode(mixed, "E0010")) << testing::Rendered(mixed);
}

TEST(Robustness, EmptyAndWhitespaceOnlyInput) {
  for (const std::string text : {"", "\n\n", "   ", "# only a comment\n", "\t\t\n"}) {
    FrontEnd fe = CheckText(text);
    EXPECT_TRUE(testing::HasCode(fe, "E0107") || testing::HasCode(fe, "E0016"))
        << testing::Rendered(fe);
  }
}

// Seeded random inputs built from the language's tokens and raw bytes: each
// must come back with diagnostics, never a crash or a hang.
TEST(Robustness, RandomTokenSoup) {
  const char* pieces[] = {"def ",
                          "reward_function",
                          "(",
                          ")",
                          "[",
                          "]",
                          "{",
                          "}",
                          ":",
                          ",",
                          "\n",
                          "    ",
                          "\t",
                          "return ",
                          "if ",
                          "else",
                          "elif ",
                          "for ",
                          "in ",
                          "range(3)",
                          "copter_pos",
                          "target_pos",
                          "np.linalg.norm",
                          "torch.norm",
                          "+",
                          "-",
                          "*",
                          "/",
                          "**",
                          "//",
                          "%",
                          "<",
                          "<=",
                          "==",
                          " and ",
                          " or ",
                          "not ",
                          "1.0",
                          "0",
                          "1e-6",
                          "'s'",
                          "\"",
                          "#",
                          "\\",
                          "=",
                          "+=",
                          "lambda",
                          "x",
                          "y",
                          "[:, 0]",
                          "...",
                          ".",
                          "@",
                          "~",
                          "|",
                          "&",
                          "\x00",
                          "\xff",
                          "é",
                          "while ",
                          "self."};
  std::mt19937 rng(12345);
  for (int i = 0; i < 1500; ++i) {
    std::string text;
    const int n = 1 + static_cast<int>(rng() % 60);
    for (int k = 0; k < n; ++k) text += pieces[rng() % (sizeof(pieces) / sizeof(pieces[0]))];
    FrontEnd fe = CheckText(text);
    // every diagnostic points into the text and says something
    for (const Diagnostic& d : fe.sink.diagnostics()) {
      EXPECT_LE(d.span.begin, d.span.end) << text;
      EXPECT_LE(d.span.end, fe.source->size()) << text;
      EXPECT_FALSE(d.message.empty()) << text;
    }
    if (fe.ok()) {
      // clean soup is rare; it must then have found the entry function
      EXPECT_NE(fe.check.entry, nullptr) << text;
    }
  }
}

// Every prefix of a real reward (as an LLM answer cut off mid-stream) checks.
TEST(Robustness, TruncatedRewards) {
  const std::string text =
      testing::ReadFile(std::string(REWARDC_SOURCE_DIR) + "/tasks/quadcopter/hovering_manual.py");
  ASSERT_FALSE(text.empty());
  EXPECT_TRUE(CheckText(text).ok());
  // cut before the reward's `return`, the function cannot return: always an error
  const size_t last_return = text.rfind("return");
  ASSERT_NE(last_return, std::string::npos);
  for (size_t cut = 0; cut < text.size(); cut += 3) {
    FrontEnd fe = CheckText(text.substr(0, cut));
    if (cut < last_return) {
      EXPECT_FALSE(fe.ok()) << "cut at " << cut << ":\n" << text.substr(0, cut);
    }
  }
}

}  // namespace
}  // namespace rewardc::compiler::robustness_test
