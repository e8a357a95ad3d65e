#include "design/session.h"

#include <gtest/gtest.h>

namespace rewardc::design {
namespace {

TEST(SessionTest, RoundFolderNamesRoundTrip) {
  EXPECT_EQ(RoundFolderName(3, "repair"), "round-003-repair");
  EXPECT_EQ(RoundNumberOf("round-003-repair"), 3);
  EXPECT_EQ(RoundNumberOf("round-12-initial"), 12);
  EXPECT_EQ(RoundNumberOf("round-x-initial"), -1);
  EXPECT_EQ(RoundNumberOf("result.json"), -1);
}

TEST(SessionTest, ConfigRoundTrips) {
  DesignConfig c;
  c.task = "quadcopter/hovering";
  c.iterations = 2;
  c.samples = 3;
  c.assess.steps = 1234;
  c.llm_key_env = "MY_KEY";
  DesignConfig back;
  ASSERT_TRUE(FromJson(ToJson(c), &back).ok());
  EXPECT_EQ(ToJson(back), ToJson(c));
  EXPECT_FALSE(FromJson(nlohmann::json::array(), &back).ok());
}

TEST(SessionTest, RequestAndResponseRoundTrip) {
  llm::ChatRequest request;
  request.messages = {{"system", "s"}, {"user", "u"}};
  request.seed = 7;
  const nlohmann::json j = ToJson(request);
  EXPECT_EQ(j["seed"], 7);
  const std::vector<llm::Message> m = MessagesFromJson(j);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[1].content, "u");
  llm::ChatResponse r;
  r.usage.prompt_tokens = 5;
  r.usage.completion_tokens = 6;
  r.model = "m";
  const llm::ChatResponse back = ResponseFromJson(ToJson(r), "text");
  EXPECT_EQ(back.content, "text");
  EXPECT_EQ(back.usage.total(), 11);
  EXPECT_EQ(back.model, "m");
}

}  // namespace
}  // namespace rewardc::design
