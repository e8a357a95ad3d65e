// Names from reward text never reach generated C++ (issue 14), through the
// check fuzz/names_fuzzer.cc runs (tests/compiler/name_safety.h): the
// issue's payload, then a few hundred generated names in every slot, with
// every distinct native source built and loaded once.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "base/rng.h"
#include "compiler/components.h"
#include "compiler/compile.h"
#include "runtime/native.h"
#include "tests/compiler/name_safety.h"
#include "tests/compiler/test_util.h"

namespace rewardc::compiler::testing {
namespace {

namespace fs = std::filesystem;

// Issue 14's component name: a newline ends the `//` comment it was copied
// into, and the next line is C++ that runs when the kernel is loaded.
std::string Payload(const std::string& marker) {
  return "x\n static int pwn = ::system(\"touch " + marker + "\"); (void)pwn;\n";
}

class NameSafetyTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("rewardc-names-test-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static NameSafetyOptions Options(bool build) {
    NameSafetyOptions o;
    o.build = build;
    o.native.cache_dir = dir_ / "cache";
    return o;
  }
  static fs::path dir_;
};
fs::path NameSafetyTest::dir_;

void ExpectNoFindings(const NameSafetyResult& r, const std::string& what) {
  for (const std::string& f : r.findings) ADD_FAILURE() << what << ": " << f;
}

TEST_F(NameSafetyTest, TheIssuesPayloadIsRejectedInEveryLiteralStyle) {
  const std::string marker = (dir_ / "pwned").string();
  for (int style = 0; style < 3; ++style) {
    NameSlots s;
    s.keys[0] = Payload(marker);
    s.keys[1] = "height";
    s.keys[2] = "bonus";
    s.variables[0] = "d";
    s.variables[1] = "h";
    s.helper = "shaped";
    s.helper_param = "x";
    s.constant_param = "w";
    s.literal_style = style;
    const NameSafetyResult r = CheckNames(s, Options(true));
    ExpectNoFindings(r, fmt::format("style {}", style));
    EXPECT_FALSE(r.keys_compiled);
  }
  EXPECT_FALSE(fs::exists(marker));
}

// Had the checker let the payload through, the emitter would still not
// write it: a program whose component carries it, built and loaded.
TEST_F(NameSafetyTest, APayloadInAProgramsNamesNeverReachesTheSource) {
  const std::string marker = (dir_ / "pwned-direct").string();
  Compiled c = Compile("direct.py",
                       "import numpy as np\n"
                       "def reward_function(copter_pos, target_pos):\n"
                       "    d = np.linalg.norm(copter_pos - target_pos)\n"
                       "    return -d, {\"distance\": -d, \"height\": copter_pos[2]}\n",
                       Task("quadcopter/hovering"));
  ASSERT_NE(c.program, nullptr) << Rendered(c.front_end);
  runtime::Program p = *c.program;
  for (runtime::Output& o : p.components) o.name = Payload(marker);
  p.total.name = Payload(marker);
  for (runtime::Param& param : p.params) param.name = param.role = Payload(marker);
  for (std::string& n : p.obs_names) n = Payload(marker);
  p.Finalize();
  const std::string source = runtime::NativeSource(p);
  EXPECT_EQ(source.find("system"), std::string::npos);
  EXPECT_EQ(source.find(marker), std::string::npos);
  EXPECT_EQ(CheckSourceIgnoresText(p), "");
  runtime::NativeOptions o;
  o.cache_dir = dir_ / "cache";
  const runtime::NativeResult built = runtime::AttachNative(p, o);
  ASSERT_TRUE(built.ok) << built.error;
  EXPECT_FALSE(fs::exists(marker)) << "the payload ran";
  EXPECT_EQ(p.component_names()[0], Payload(marker)) << "the host keeps the names as they are";
}

// Pieces of names: what ends C++ comments, strings and lines, what breaks
// CSV and JSON, letters of other scripts (all allowed in a name), and what
// the name rule forbids.
const std::vector<std::string>& AllowedPieces() {
  static const std::vector<std::string> pieces = {"a",
                                                  "distance",
                                                  " ",
                                                  ",",
                                                  "\"",
                                                  "'",
                                                  "\\",
                                                  "*/",
                                                  "/*",
                                                  "//",
                                                  "?\?/",
                                                  "R\"(",
                                                  ")\"",
                                                  "#",
                                                  "#include <cstdlib>",
                                                  ";",
                                                  "{",
                                                  "}",
                                                  "::system(\"id\")",
                                                  "Höhe",
                                                  "高さ",
                                                  "🙂",
                                                  "é",
                                                  "ß",
                                                  "Ωmega",
                                                  "${HOME}",
                                                  "$(id)",
                                                  "`id`",
                                                  "%s%n",
                                                  "{}",
                                                  "0x1p3",
                                                  "1e308",
                                                  "NaN",
                                                  "\xc3\xbf"};
  return pieces;
}
const std::vector<std::string>& ForbiddenPieces() {
  static const std::vector<std::string> pieces = {
      "\n",           "\r",           "\t",           "\r\n",         std::string(1, '\0'),
      "\x1b[31m",     "\x7f",         "\xc2\x85",     "\xe2\x80\xa8", "\xe2\x80\xae",
      "\xe2\x80\x8b", "\xef\xbb\xbf", "\xef\xbf\xbe", "\x0b"};
  return pieces;
}

// A name: mostly allowed pieces, a forbidden one a fifth of the time, and
// sometimes near the length limit (either side).
std::string GeneratedName(base::Rng& rng) {
  std::string name;
  const int pieces = 1 + static_cast<int>(rng.Below(5));
  for (int i = 0; i < pieces; ++i) {
    const auto& from = rng.Below(5 * pieces) == 0 ? ForbiddenPieces() : AllowedPieces();
    name += from[rng.Below(from.size())];
  }
  if (rng.Below(8) == 0) name += std::string(50 + rng.Below(20), 'x');
  if (rng.Below(30) == 0) name.clear();
  return name;
}

// An identifier (mostly), or text that is not one (some of the time).
std::string GeneratedIdentifier(base::Rng& rng, int slot) {
  static const std::vector<std::string> special = {
      "np", "abs", "min", "def",     "return", "copter_pos", "reward_function",        "scale",
      "_",  "__",  "x1",  "ünïcode", "a b",    "1x",         "pwn = 1\n    import os", "total"};
  if (rng.Below(5) == 0) return special[rng.Below(special.size())];
  static constexpr char kChars[] =
      "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ_0123456789";
  std::string id(1, kChars[rng.Below(53)]);
  const int len = static_cast<int>(rng.Below(24));
  for (int i = 0; i < len; ++i) id += kChars[rng.Below(63)];
  return id + "_" + std::to_string(slot);
}

TEST_F(NameSafetyTest, GeneratedNamesInEverySlot) {
  base::Rng rng(14);
  int accepted = 0, rejected = 0, identifiers_compiled = 0, builds = 0;
  constexpr int kRewards = 300;
  for (int i = 0; i < kRewards; ++i) {
    NameSlots s;
    for (std::string& k : s.keys) k = GeneratedName(rng);
    s.variables[0] = GeneratedIdentifier(rng, 0);
    s.variables[1] = GeneratedIdentifier(rng, 1);
    s.helper = GeneratedIdentifier(rng, 2);
    s.helper_param = GeneratedIdentifier(rng, 3);
    s.constant_param = GeneratedIdentifier(rng, 4);
    s.literal_style = static_cast<int>(rng.Below(3));
    const NameSafetyResult r = CheckNames(s, Options(true));
    ExpectNoFindings(r, fmt::format("reward {}", i));
    (r.keys_compiled ? accepted : rejected) += 1;
    identifiers_compiled += r.all_compiled ? 1 : 0;
    builds += r.builds;
  }
  std::printf(
      "[names] %d rewards: keys accepted %d, rejected %d; all slots compiled %d; %d builds\n",
      kRewards, accepted, rejected, identifiers_compiled, builds);
  // the generator reaches both sides of the rule, and identifiers that compile
  EXPECT_GT(accepted, 30);
  EXPECT_GT(rejected, 30);
  EXPECT_GT(identifiers_compiled, 20);
  EXPECT_GE(builds, 1);
}

TEST_F(NameSafetyTest, LiteralsReadBackAsTheirValue) {
  // through the string decoder: \x, \u, \U, octal and raw spellings of one value
  const std::string value = "a,\"b\" \\ Höhe 高 🙂 \x7f\t";
  for (int style = 0; style < 3; ++style) {
    const std::string text = "def reward_function(copter_pos):\n    return copter_pos[2], {" +
                             PythonLiteral(value, style) + ": copter_pos[2]}\n";
    Compiled c = Compile("literal.py", text, Task("quadcopter/hovering"));
    // a tab and DEL are not allowed in a name: rejected with E0111, the value quoted
    ASSERT_EQ(c.program, nullptr);
    const std::string rendered = Rendered(c.front_end);
    EXPECT_NE(rendered.find("E0111"), std::string::npos) << rendered;
    EXPECT_NE(rendered.find("\\\"b\\\" \\\\ Höhe 高 🙂 \\x7f\\t"), std::string::npos)
        << rendered;
  }
  EXPECT_EQ(LiteralValue("\xff"), "\xc3\xbf");  // a byte that is not UTF-8 is Latin-1
}

TEST(ComponentNames, TheRule) {
  EXPECT_EQ(ComponentNameProblem("distance"), "");
  EXPECT_EQ(ComponentNameProblem("distance, to the \"target\""), "");
  EXPECT_EQ(ComponentNameProblem("Höhe über Grund, 高さ 🙂"), "");
  EXPECT_EQ(ComponentNameProblem(std::string(kMaxComponentNameLength, 'x')), "");
  EXPECT_NE(ComponentNameProblem(std::string(kMaxComponentNameLength + 1, 'x')), "");
  EXPECT_EQ(ComponentNameProblem(""), "is empty");
  EXPECT_EQ(ComponentNameProblem("  "), "is only spaces");
  EXPECT_EQ(ComponentNameProblem("x\ny"), "contains a line break (U+000A) at character 2");
  EXPECT_EQ(ComponentNameProblem("a\tb"), "contains a tab (U+0009) at character 2");
  EXPECT_EQ(ComponentNameProblem(std::string("a\0b", 3)),
            "contains a control character (U+0000) at character 2");
  EXPECT_NE(ComponentNameProblem("\x1b[31m"), "");
  EXPECT_NE(ComponentNameProblem("\xc2\x85"), "");       // NEL
  EXPECT_NE(ComponentNameProblem("a\xe2\x80\xa8"), "");  // line separator
  EXPECT_NE(ComponentNameProblem("\xe2\x80\xae"), "");   // right-to-left override
  EXPECT_NE(ComponentNameProblem("a\xe2\x80\x8b"), "");  // zero-width space
  EXPECT_NE(ComponentNameProblem("\xef\xbb\xbf"), "");   // byte-order mark
  EXPECT_NE(ComponentNameProblem("\xef\xbf\xbf"), "");   // noncharacter
  EXPECT_NE(ComponentNameProblem("\xff"), "");           // not UTF-8
  // 64 code points, not bytes
  std::string wide;
  for (int i = 0; i < kMaxComponentNameLength; ++i) wide += "高";
  EXPECT_EQ(ComponentNameProblem(wide), "");
}

TEST(ComponentNames, TermNamesFollowTheRule) {
  // the source text of a term, with line breaks, a comment and a long expression
  for (const std::string& text :
       {std::string("(copter_pos[2]  # height\n     * 2.0)"), std::string("a\t+\tb"),
        std::string("np.sum(np.abs(copter_pos - target_pos)) * 0.123456789 + "
                    "np.sum(np.abs(copter_pos - target_pos)) * 0.987654321"),
        std::string("np.clip(x, \"a # not a comment\", 1)"), std::string("\xe2\x80\xae")}) {
    const std::string name = TermName(text);
    EXPECT_EQ(ComponentNameProblem(name + " #99"), "") << QuotedName(text) << " -> " << name;
  }
  EXPECT_EQ(TermName("(copter_pos[2]  # height\n     * 2.0)"), "(copter_pos[2] * 2.0)");
  EXPECT_EQ(TermName("np.clip(x, \"a # b\", 1)"), "np.clip(x, \"a # b\", 1)");
}

TEST(ComponentNames, QuotedForMessages) {
  EXPECT_EQ(QuotedName("a\nb"), "\"a\\nb\"");
  EXPECT_EQ(QuotedName("\"q\" \\"), "\"\\\"q\\\" \\\\\"");
  EXPECT_EQ(QuotedName("\xe2\x80\xae"), "\"\\u202e\"");
  EXPECT_EQ(QuotedName("Höhe"), "\"Höhe\"");
  EXPECT_EQ(QuotedName(std::string(60, 'x')), "\"" + std::string(48, 'x') + "...\"");
}

}  // namespace
}  // namespace rewardc::compiler::testing
