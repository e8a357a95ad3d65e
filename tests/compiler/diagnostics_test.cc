// Tests for compiler/diagnostics.h: the code registry, suggestions and the
// sink.
#include "compiler/diagnostics.h"

#include <cctype>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace rewardc::compiler::diagnostics_test {
namespace {

TEST(DiagnosticCodesTest, IdsAreUniqueAndWellFormed) {
  std::set<std::string> seen;
  for (const CodeInfo& info : AllCodes()) {
    const std::string id = info.id;
    EXPECT_TRUE(seen.insert(id).second) << "duplicate " << id;
    ASSERT_EQ(id.size(), 5u) << id;
    EXPECT_TRUE(id[0] == 'E' || id[0] == 'W') << id;
    for (size_t i = 1; i < id.size(); ++i)
      EXPECT_TRUE(std::isdigit(static_cast<unsigned char>(id[i]))) << id;
    // the letter says the severity
    EXPECT_EQ(id[0] == 'E', info.severity == Severity::kError) << id;
    EXPECT_EQ(&Info(info.code), &info) << id;
  }
  EXPECT_FALSE(AllCodes().empty());
}

TEST(DiagnosticCodesTest, CodeFromIdRoundTripsAndIgnoresCase) {
  for (const CodeInfo& info : AllCodes()) {
    ASSERT_EQ(CodeFromId(info.id), info.code) << info.id;
    std::string lower = info.id;
    for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    EXPECT_EQ(CodeFromId(lower), info.code) << lower;
  }
  EXPECT_FALSE(CodeFromId("E9999").has_value());
  EXPECT_FALSE(CodeFromId("").has_value());
  EXPECT_FALSE(CodeFromId("E010").has_value());
  EXPECT_FALSE(CodeFromId("X0101").has_value());
}

TEST(DiagnosticCodesTest, SummariesAndExplanations) {
  for (const CodeInfo& info : AllCodes()) {
    const std::string summary = info.summary;
    const std::string explanation = info.explanation;
    ASSERT_FALSE(summary.empty()) << info.id;
    EXPECT_NE(summary.back(), '.') << info.id << ": " << summary;
    EXPECT_FALSE(std::isupper(static_cast<unsigned char>(summary.front())))
        << info.id << ": " << summary;
    EXPECT_EQ(summary.find('\n'), std::string::npos) << info.id;
    EXPECT_FALSE(explanation.empty()) << info.id;
  }
}

TEST(SuggestTest, EditDistance) {
  EXPECT_EQ(EditDistance("", ""), 0);
  EXPECT_EQ(EditDistance("abc", "abc"), 0);
  EXPECT_EQ(EditDistance("abc", ""), 3);
  EXPECT_EQ(EditDistance("", "abc"), 3);
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3);
  EXPECT_EQ(EditDistance("norm", "normm"), 1);
  EXPECT_EQ(EditDistance("target_pos", "target_poss"), 1);
  EXPECT_EQ(EditDistance("abc", "xyz"), EditDistance("xyz", "abc"));
}

TEST(SuggestTest, SuggestsCloseNames) {
  const std::vector<std::string> observables = {"copter_pos", "target_pos", "target_vel",
                                                "actions"};
  std::vector<std::string> s = Suggest("target_seppd", {"target_vel", "actions", "copter_rot"});
  ASSERT_FALSE(s.empty());
  EXPECT_EQ(s.front(), "target_vel");

  s = Suggest("target_poss", observables);
  ASSERT_FALSE(s.empty());
  EXPECT_EQ(s.front(), "target_pos");

  s = Suggest("gripper_ball_distance_penalty",
              {"gripper_ball_distance_reward", "ball_velocity", "gripper_pos"});
  ASSERT_FALSE(s.empty());
  EXPECT_EQ(s.front(), "gripper_ball_distance_reward");

  s = Suggest("normtorch", {"norm", "sum", "abs", "clamp"});
  ASSERT_FALSE(s.empty());
  EXPECT_EQ(s.front(), "norm");
}

// A name that shares a prefix is close up to 4 edits past the limit (4 for
// long names): 8 extra characters still suggest it, 9 do not.
TEST(SuggestTest, RelatedNamesUpToTheirLimitWhateverTheirLength) {
  EXPECT_EQ(Suggest("copter_pos12345678", {"copter_pos"}), std::vector<std::string>{"copter_pos"});
  EXPECT_TRUE(Suggest("copter_pos123456789", {"copter_pos"}).empty());
  EXPECT_EQ(Suggest("copter_pos", {"copter_pos12345678"}),
            std::vector<std::string>{"copter_pos12345678"});
  EXPECT_TRUE(Suggest(std::string(500, 'a'), {"actions", std::string(499, 'a')}) ==
              std::vector<std::string>{std::string(499, 'a')});
}

TEST(SuggestTest, AtMostThreeAndNothingFarAway) {
  const std::vector<std::string> s = Suggest("abcd", {"abce", "abcf", "abcg", "abch", "abci"});
  EXPECT_LE(s.size(), 3u);
  EXPECT_TRUE(Suggest("copter_pos", {"zzzzzzzzzzzzzzzzzzzz"}).empty());
  EXPECT_TRUE(Suggest("x", {}).empty());
}

TEST(DiagnosticSinkTest, DropsRepeatsOfCodeAndSpan) {
  DiagnosticSink sink;
  sink.Emit(Code::E0101, Span{3, 5}, "unknown name `ab`");
  sink.Emit(Code::E0101, Span{3, 5}, "unknown name `ab`").notes.push_back("ignored");
  EXPECT_EQ(sink.diagnostics().size(), 1u);
  EXPECT_TRUE(sink.diagnostics()[0].notes.empty());
  // a different span or code is kept
  sink.Emit(Code::E0101, Span{7, 9}, "unknown name `cd`");
  sink.Emit(Code::E0106, Span{3, 5}, "`ab` is used before it is assigned");
  EXPECT_EQ(sink.diagnostics().size(), 3u);
}

TEST(DiagnosticSinkTest, CountsAndSorts) {
  DiagnosticSink sink;
  EXPECT_FALSE(sink.has_errors());
  sink.Emit(Code::W0101, Span{20, 22}, "unused parameter `a`");
  sink.Emit(Code::E0101, Span{10, 12}, "unknown name `b`");
  sink.Emit(Code::E0201, Span{10, 15}, "shape mismatch");
  EXPECT_EQ(sink.error_count(), 2);
  EXPECT_EQ(sink.warning_count(), 1);
  EXPECT_TRUE(sink.has_errors());
  EXPECT_EQ(sink.diagnostics()[0].severity, Severity::kWarning);
  sink.SortByPosition();
  EXPECT_EQ(sink.diagnostics()[0].code, Code::E0101);  // stable among equal positions
  EXPECT_EQ(sink.diagnostics()[1].code, Code::E0201);
  EXPECT_EQ(sink.diagnostics()[2].code, Code::W0101);
}

}  // namespace
}  // namespace rewardc::compiler::diagnostics_test
