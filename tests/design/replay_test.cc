#include "design/replay.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "base/files.h"
#include "design/session.h"
#include "tests/design/fake_chat.h"

namespace rewardc::design {
namespace {

namespace fs = std::filesystem;

void Record(const std::string& dir, int round, const std::string& kind, const std::string& answer,
            const std::vector<llm::Message>& messages = {}) {
  const fs::path folder = fs::path(dir) / RoundFolderName(round, kind);
  fs::create_directories(folder);
  ASSERT_TRUE(base::WriteFileAtomic((folder / "answer.txt").string(), answer).ok());
  if (!messages.empty()) {
    llm::ChatRequest r;
    r.messages = messages;
    ASSERT_EQ(WriteJson((folder / "prompt.json").string(), ToJson(r)), "");
  }
}

llm::ChatRequest Ask(const std::string& text) {
  llm::ChatRequest r;
  r.messages = {{"user", text}};
  return r;
}

std::string Content(const llm::ChatResult& r) {
  const auto* ok = std::get_if<llm::ChatResponse>(&r);
  return ok ? ok->content : "error: " + std::get<llm::ChatError>(r).message;
}

TEST(ReplayTest, AnswersInRecordedOrderThenRunsOut) {
  const std::string dir = testing::FreshDir("replay_order");
  Record(dir, 2, "repair", "second");
  Record(dir, 1, "initial", "first");
  std::string error;
  std::unique_ptr<ReplayClient> c = ReplayClient::Open(dir, &error);
  ASSERT_TRUE(c) << error;
  EXPECT_EQ(c->recorded(), 2);
  EXPECT_EQ(Content(c->Complete(Ask("a"))), "first");
  EXPECT_EQ(Content(c->Complete(Ask("b"))), "second");
  EXPECT_NE(Content(c->Complete(Ask("c"))).find("no answer left"), std::string::npos);
}

TEST(ReplayTest, MatchingPromptSkipsAhead) {
  const std::string dir = testing::FreshDir("replay_match");
  Record(dir, 1, "initial", "first", {{"user", "a"}});
  Record(dir, 2, "repair", "second", {{"user", "b"}});
  Record(dir, 3, "refine", "third", {{"user", "c"}});
  std::string error;
  std::unique_ptr<ReplayClient> c = ReplayClient::Open(dir, &error);
  ASSERT_TRUE(c) << error;
  EXPECT_EQ(Content(c->Complete(Ask("c"))), "third");  // as a resumed session asks
}

TEST(ReplayTest, EmptyFolderIsAnError) {
  std::string error;
  EXPECT_FALSE(ReplayClient::Open(testing::FreshDir("replay_empty"), &error));
  EXPECT_NE(error.find("no answered rounds"), std::string::npos);
}

}  // namespace
}  // namespace rewardc::design
