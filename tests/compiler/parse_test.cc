// compiler/parse.cc: ANTLR's prediction caches stay bounded (kMaxPredictionStates),
// and emptying them changes no parse.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "compiler/parse.h"
#include "compiler/printer.h"
#include "compiler/render.h"
#include "tests/compiler/test_util.h"

namespace rewardc::compiler::parse_test {
namespace {

// Restores the default bound however a test ends.
struct StateLimit {
  explicit StateLimit(size_t limit) { SetPredictionStateLimitForTesting(limit); }
  ~StateLimit() { SetPredictionStateLimitForTesting(0); }
};

// Text that differs from call to call, so that prediction keeps meeting new
// token sequences (the way a fuzzer's inputs do).
std::string Soup(std::mt19937& rng) {
  const char* pieces[] = {"x", "copter_pos", "(",  ")", "[",   "]",     ",",    ":",      "+",
                          "-", "*",          "**", "<", "==",  " and ", " or ", "not ",   "1.0",
                          "0", "np.abs",     "G",  "F", "[0,", "5]",    " if ", " else ", "."};
  std::string text;
  const int n = 1 + static_cast<int>(rng() % 24);
  for (int k = 0; k < n; ++k) text += pieces[rng() % (sizeof(pieces) / sizeof(pieces[0]))];
  return text;
}

// A reward with and without errors: its AST and diagnostics, printed.
std::string ParsedForm(const std::string& text) {
  const SourceFile source("input.py", text);
  DiagnosticSink sink;
  const Module module = Parse(source, sink);
  return PrintModule(module) + "\n--\n" + RenderText(source, sink.diagnostics());
}

const char* kReward =
    "def reward_function(copter_pos, target_pos):\n"
    "    d = np.linalg.norm(copter_pos - target_pos)\n"
    "    if d < 0.1:\n"
    "        return 2.0\n"
    "    return 1.0 / (1.0 + d)\n";
const char* kBroken =
    "def reward_function(copter_pos, target_pos)\n"
    "    d = np.linalg.norm(copter_pos - (target_pos)\n"
    "    return 1.0 / (1.0 + d +)\n";

TEST(PredictionCache, StaysWithinItsBoundAndParsesAlikeAfterEachReset) {
  const std::string reward_before = ParsedForm(kReward);
  const std::string broken_before = ParsedForm(kBroken);
  const StateLimit limit(80);
  const int resets_before = PredictionCacheResets();
  std::mt19937 rng(7);
  for (int i = 0; i < 2000; ++i) {
    const SourceFile source("goal.stl", Soup(rng));
    DiagnosticSink sink;
    (void)ParseExpression(source, ExprText::kStl, sink);
    ASSERT_LE(PredictionStates(), 80u) << "after input " << i;
  }
  EXPECT_GE(PredictionCacheResets(), resets_before + 3) << "the inputs did not fill the cache";
  EXPECT_EQ(ParsedForm(kReward), reward_before);
  EXPECT_EQ(ParsedForm(kBroken), broken_before);
}

TEST(PredictionCache, DefaultBoundHoldsEveryRealRewardWithoutAReset) {
  // the golden files' rewards together stay far below the bound
  const int resets_before = PredictionCacheResets();
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(
           std::filesystem::path(REWARDC_SOURCE_DIR) / "tests/golden")) {
    if (entry.path().extension() != ".py") continue;
    DiagnosticSink sink;
    std::string text = testing::ReadFile(entry.path());
    SanitizeUtf8(text);  // some golden files test invalid UTF-8
    (void)Parse(SourceFile(entry.path().filename().string(), std::move(text)), sink);
    ++files;
  }
  ASSERT_GT(files, 20);
  EXPECT_EQ(PredictionCacheResets(), resets_before);
  EXPECT_LT(PredictionStates(), kMaxPredictionStates / 10);
}

TEST(PredictionCache, ResetsWhileOtherThreadsParse) {
  const StateLimit limit(60);
  const std::string reward_before = ParsedForm(kReward);
  const int resets_before = PredictionCacheResets();
  std::vector<std::thread> threads;
  std::vector<int> mismatches(3, 0);
  for (int t = 0; t < 3; ++t) {
    threads.emplace_back([t, &mismatches, &reward_before] {
      std::mt19937 rng(100 + t);
      for (int i = 0; i < 300; ++i) {
        const SourceFile source("goal.stl", Soup(rng));
        DiagnosticSink sink;
        (void)ParseExpression(source, ExprText::kStl, sink);
        if (i % 50 == 0 && ParsedForm(kReward) != reward_before) ++mismatches[t];
      }
    });
  }
  for (std::thread& th : threads) th.join();
  EXPECT_GT(PredictionCacheResets(), resets_before);
  EXPECT_EQ(mismatches, std::vector<int>(3, 0));
  EXPECT_LE(PredictionStates(), 60u);
}

}  // namespace
}  // namespace rewardc::compiler::parse_test
