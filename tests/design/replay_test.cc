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
    ASSERT_TRUE(WriteJson((folder / "prompt.json").string(), ToJson(r)).ok());
  }
}

llm::ChatRequest Ask(const std::string& text) {
  llm::ChatRequest r;
  r.messages = {{"user", text}};
  return r;
}

std::string Content(const llm::ChatResult& r) {
  return r ? r->content : "error: " + r.error().message;
}

TEST(ReplayTest, AnswersInRecordedOrderThenRunsOut) {
  const std::string dir = testing::FreshDir("replay_order");
  Record(dir, 2, "repair", "second");
  Record(dir, 1, "initial", "first");
  base::Expected<std::unique_ptr<ReplayClient>> opened = ReplayClient::Open(dir);
  ASSERT_TRUE(opened) << opened.error();
  ReplayClient* c = opened->get();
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
  base::Expected<std::unique_ptr<ReplayClient>> opened = ReplayClient::Open(dir);
  ASSERT_TRUE(opened) << opened.error();
  ReplayClient* c = opened->get();
  EXPECT_EQ(Content(c->Complete(Ask("c"))), "third");  // as a resumed session asks
}

TEST(ReplayTest, EmptyFolderIsAnError) {
  const auto opened = ReplayClient::Open(testing::FreshDir("replay_empty"));
  ASSERT_FALSE(opened);
  EXPECT_NE(opened.error().find("no answered rounds"), std::string::npos);
}

}  // namespace
}  // namespace rewardc::design
