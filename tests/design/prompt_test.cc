#include "design/prompt.h"

#include <gtest/gtest.h>

#include "tests/design/fake_chat.h"

namespace rewardc::design {
namespace {

TEST(PromptTest, InitialPromptHasTheFourPartsAndTheSignature) {
  const tasks::TaskSpec& task = testing::Hovering();
  const std::string p = InitialPrompt(task);
  EXPECT_NE(p.find(task.prompt.environment), std::string::npos);
  EXPECT_NE(p.find("1. " + task.prompt.goals[0]), std::string::npos);
  EXPECT_NE(p.find("2. " + task.prompt.goals[1]), std::string::npos);
  EXPECT_NE(p.find("copter_linvels (vector of 3, unit m/s)"), std::string::npos);
  EXPECT_NE(p.find("copter_rot (quaternion"), std::string::npos);
  EXPECT_NE(p.find("Use only the variables listed above"), std::string::npos);
  EXPECT_NE(p.find("def reward_function(copter_pos, copter_rot, target_pos, copter_angvels, "
                   "actions, copter_linvels):"),
            std::string::npos);
  EXPECT_NE(p.find("np.linalg.norm()"), std::string::npos);
  EXPECT_NE(p.find("torch.clamp()"), std::string::npos);
  const std::vector<llm::Message> m = InitialMessages(task);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].role, "system");
  EXPECT_EQ(m[1].content, p);
}

TEST(PromptTest, TaskRulesAndPositiveComponentsAreListed) {
  tasks::TaskSpec task = testing::Hovering();
  task.prompt.rules = {"Never reward flying backwards."};
  task.rules.positive_components = true;
  const std::string p = InitialPrompt(task);
  EXPECT_NE(p.find("3) Every reward component must be zero or positive."), std::string::npos);
  EXPECT_NE(p.find("4) Never reward flying backwards."), std::string::npos);
}

TEST(PromptTest, RepairCarriesTheDiagnostics) {
  const std::vector<llm::Message> request = InitialMessages(testing::Hovering());
  const std::vector<llm::Message> m =
      RepairMessages(request, "the answer", "answer:3:5: error[E0101]: unknown name `q`\n");
  ASSERT_EQ(m.size(), 4u);
  EXPECT_EQ(m[2].role, "assistant");
  EXPECT_EQ(m[2].content, "the answer");
  EXPECT_NE(m[3].content.find("error[E0101]: unknown name `q`"), std::string::npos);
  EXPECT_NE(m[3].content.find("Fix"), std::string::npos);
}

TEST(PromptTest, RefinementShowsAWindowOfRounds) {
  std::vector<HistoryEntry> h;
  for (int i = 0; i < 4; ++i)
    h.push_back(
        {i, "def reward_function():  # " + std::to_string(i), "feedback " + std::to_string(i)});
  const std::vector<llm::Message> m = RefineMessages(testing::Hovering(), h, 2);
  ASSERT_EQ(m.size(), 2u + 2 * 2);
  EXPECT_NE(m[2].content.find("# 2"), std::string::npos);
  EXPECT_NE(m[3].content.find("2 earlier rounds are not shown"), std::string::npos);
  EXPECT_NE(m[3].content.find("feedback 2"), std::string::npos);
  EXPECT_NE(m[5].content.find("feedback 3"), std::string::npos);
  EXPECT_EQ(m[5].role, "user");
}

}  // namespace
}  // namespace rewardc::design
