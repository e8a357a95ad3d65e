#include "design/loop.h"

#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include "base/files.h"
#include "design/replay.h"
#include "llm/options.h"
#include "tests/design/fake_chat.h"
#include "tests/llm/fake_server.h"

namespace rewardc::design {
namespace {

namespace fs = std::filesystem;
using testing::FakeChat;

DesignResult RunOn(llm::ChatClient& client, const DesignConfig& config, const std::string& dir) {
  return RunDesign(testing::Hovering(), client, config, testing::Envs(), dir);
}

nlohmann::json ResultJson(const std::string& dir) { return ReadJson(dir + "/result.json"); }

TEST(LoopTest, RepairRoundAfterACompileError) {
  const std::string dir = testing::FreshDir("repair");
  FakeChat chat({testing::BrokenAnswer(), testing::GoodAnswer()});
  const DesignResult r = RunOn(chat, testing::TinyConfig(), dir);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(chat.calls(), 2);
  ASSERT_EQ(r.rounds.size(), 2u);
  EXPECT_EQ(r.rounds[0].kind, "initial");
  EXPECT_GT(r.rounds[0].errors, 0);
  EXPECT_FALSE(r.rounds[0].compiled);
  EXPECT_EQ(r.rounds[1].kind, "repair");
  EXPECT_TRUE(r.rounds[1].evaluated);
  EXPECT_EQ(r.best, 1);
  EXPECT_EQ(r.trainings, 1);
  // the repair request quotes the compiler's diagnostic and the broken answer
  const llm::ChatRequest& repair = chat.requests()[1];
  ASSERT_EQ(repair.messages.size(), 4u);
  EXPECT_EQ(repair.messages[2].content, testing::BrokenAnswer());
  EXPECT_NE(repair.messages[3].content.find("error[E0101]: unknown name `copter_linvel`"),
            std::string::npos);
  // result.json
  const nlohmann::json j = ResultJson(dir);
  EXPECT_EQ(j["task"], "quadcopter/hovering");
  EXPECT_EQ(j["best_round"], 2);
  EXPECT_EQ(j["rounds"][0]["kind"], "initial");
  EXPECT_EQ(j["rounds"][1]["kind"], "repair");
  EXPECT_TRUE(j["rounds"][0]["success_rate"].is_null());
  EXPECT_TRUE(j["best_success_rate"].is_number());
  EXPECT_EQ(j["tokens"]["total"], 100 + 10 + 101 + 10);
  // the round's files
  for (const char* f : {"prompt.json", "answer.txt", "usage.json", "reward.py", "diagnostics.json",
                        "params.json", "summary.json", "curve.csv", "policy.bin", "eval.json",
                        "trials.json", "feedback.txt", "timings.json", "round.json"}) {
    EXPECT_TRUE(base::FileExists(dir + "/round-002-repair/" + f)) << f;
  }
  // the session's report, with both rounds
  const std::string html = base::ReadFile(dir + "/report.html").value_or("");
  EXPECT_NE(html.find("id=\"round-1\""), std::string::npos);
  EXPECT_NE(html.find("id=\"round-2\""), std::string::npos);
  EXPECT_EQ(base::ReadFile(dir + "/round-002-repair/reward.py")
                .value_or("")
                .rfind("import numpy as np\n", 0),
            0u);
}

TEST(LoopTest, AnswerWithoutCodeIsAFailedAttempt) {
  const std::string dir = testing::FreshDir("no_code");
  FakeChat chat({testing::NoCodeAnswer(), testing::GoodAnswer()});
  const DesignResult r = RunOn(chat, testing::TinyConfig(), dir);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(r.rounds.size(), 2u);
  EXPECT_EQ(r.rounds[0].errors, 1);
  EXPECT_NE(r.rounds[0].message.find("no reward code"), std::string::npos);
  EXPECT_NE(chat.requests()[1].messages.back().content.find("E0016"), std::string::npos);
  EXPECT_EQ(r.rounds[1].kind, "repair");
  EXPECT_TRUE(r.rounds[1].compiled);
  EXPECT_NE(ResultJson(dir)["rounds"][0]["message"].get<std::string>().find("no reward code"),
            std::string::npos);
}

TEST(LoopTest, RepairsAreBounded) {
  const std::string dir = testing::FreshDir("bounded");
  DesignConfig c = testing::TinyConfig();
  c.repairs = 2;
  FakeChat chat({testing::BrokenAnswer(), testing::NoCodeAnswer(), testing::BrokenAnswer(),
                 testing::GoodAnswer()});
  const DesignResult r = RunOn(chat, c, dir);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(chat.calls(), 3);  // the initial request and two repairs
  EXPECT_EQ(r.best, -1);
  EXPECT_EQ(r.trainings, 0);
  EXPECT_TRUE(ResultJson(dir)["best_round"].is_null());
}

TEST(LoopTest, RefinementShowsFeedbackAndStopsAfterTheIterations) {
  const std::string dir = testing::FreshDir("refine");
  DesignConfig c = testing::TinyConfig();
  c.iterations = 1;
  FakeChat chat({testing::GoodAnswer(), testing::RefinedAnswer(), testing::GoodAnswer()});
  const DesignResult r = RunOn(chat, c, dir);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(chat.calls(), 2);
  EXPECT_EQ(r.stop_reason, r.rounds[r.best].verdict == "good" ? "good" : "max_iterations");
  ASSERT_EQ(r.rounds.size(), 2u);
  EXPECT_EQ(r.rounds[1].kind, "refine");
  const std::vector<llm::Message>& m = chat.requests()[1].messages;
  ASSERT_EQ(m.size(), 4u);
  EXPECT_EQ(m[2].role, "assistant");
  EXPECT_NE(m[2].content.find("closeness = 1.0 / (1.0 + distance)"), std::string::npos);
  EXPECT_NE(m[3].content.find("Overall assessment"), std::string::npos);
  EXPECT_EQ(m[3].content.find(base::ReadFile(dir + "/round-001-initial/feedback.txt").value()) ==
                std::string::npos,
            false);
}

TEST(LoopTest, SamplesAskSeveralCandidatesAndKeepTheBest) {
  const std::string dir = testing::FreshDir("samples");
  DesignConfig c = testing::TinyConfig();
  c.samples = 2;
  FakeChat chat({testing::GoodAnswer(), testing::RefinedAnswer()});
  const DesignResult r = RunOn(chat, c, dir);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(r.rounds.size(), 2u);
  EXPECT_EQ(r.rounds[1].candidate, 1);
  EXPECT_NE(chat.requests()[0].seed, chat.requests()[1].seed);
  const RoundRecord& a = r.rounds[0];
  const RoundRecord& b = r.rounds[1];
  const int expected = (b.success_rate > a.success_rate ||
                        (b.success_rate == a.success_rate && b.robustness > a.robustness))
                           ? 1
                           : 0;
  EXPECT_EQ(r.best, expected);
}

// Replaying a session reproduces its rewards and results exactly, twice.
TEST(LoopTest, ReplayIsDeterministic) {
  const std::string original = testing::FreshDir("replay_src");
  DesignConfig c = testing::TinyConfig();
  c.iterations = 1;
  FakeChat chat({testing::BrokenAnswer(), testing::GoodAnswer(), testing::RefinedAnswer()});
  const DesignResult first = RunOn(chat, c, original);
  ASSERT_TRUE(first.ok()) << first.error;
  std::vector<std::map<std::string, std::string>> trees;
  for (const char* name : {"replay_a", "replay_b"}) {
    const std::string dir = testing::FreshDir(name);
    base::Expected<std::unique_ptr<ReplayClient>> replay = ReplayClient::Open(original);
    ASSERT_TRUE(replay) << replay.error();
    const DesignResult again = RunOn(**replay, c, dir);
    ASSERT_TRUE(again.ok()) << again.error;
    EXPECT_EQ((*replay)->calls(), 3);
    EXPECT_EQ(again.Table(), first.Table());
    trees.push_back(testing::ReadTree(dir));
  }
  const std::map<std::string, std::string> src = testing::ReadTree(original);
  for (const auto& [path, text] : src) {
    const std::string file = fs::path(path).filename().string();
    if (file == "timings.json" || file == "round.json" || file == "session.json" ||
        file == "summary.json" || file == "result.json" || file == "usage.json" ||
        file == "report.html") {
      continue;  // wall times, the folder's name and the client's description differ
    }
    EXPECT_EQ(trees[0].at(path), text) << path;
    EXPECT_EQ(trees[1].at(path), text) << path;
  }
}

// A crash after the last round's answer: resuming trains that round and
// asks nothing; a crash before its answer: resuming asks once.
TEST(LoopTest, ResumeRepeatsNothingFinished) {
  const std::string dir = testing::FreshDir("resume");
  DesignConfig c = testing::TinyConfig();
  c.iterations = 1;
  FakeChat chat({testing::BrokenAnswer(), testing::GoodAnswer(), testing::RefinedAnswer()});
  const DesignResult full = RunOn(chat, c, dir);
  ASSERT_TRUE(full.ok()) << full.error;
  ASSERT_EQ(full.rounds.size(), 3u);
  const std::string last = dir + "/" + full.rounds[2].folder;
  const std::string eval_before = base::ReadFile(last + "/eval.json").value();

  // the crash came during the last training
  for (const char* f : {"summary.json", "curve.csv", "policy.bin", "eval.json", "feedback.txt",
                        "timings.json", "round.json"}) {
    fs::remove(last + "/" + f);
  }
  fs::remove(dir + "/result.json");
  {
    FakeChat none({});
    const DesignResult resumed = RunOn(none, c, dir);
    ASSERT_TRUE(resumed.ok()) << resumed.error;
    EXPECT_EQ(none.calls(), 0);
    EXPECT_EQ(resumed.llm_calls, 0);
    EXPECT_EQ(resumed.trainings, 1);
    EXPECT_EQ(resumed.Table(), full.Table());
    EXPECT_EQ(base::ReadFile(last + "/eval.json").value(), eval_before);
    EXPECT_EQ(ResultJson(dir)["tokens"],
              nlohmann::json::parse(R"({"prompt": 303, "completion": 30, "total": 333})"));
  }
  // the crash came while the last request was in flight
  fs::remove(last + "/answer.txt");
  fs::remove(last + "/usage.json");
  {
    FakeChat one({testing::RefinedAnswer()});
    const DesignResult resumed = RunOn(one, c, dir);
    ASSERT_TRUE(resumed.ok()) << resumed.error;
    EXPECT_EQ(one.calls(), 1);
    EXPECT_EQ(resumed.trainings, 0);  // its training had finished and is reused
    EXPECT_EQ(one.requests()[0].messages.size(), 4u);
  }
  // nothing left to do
  {
    FakeChat none({});
    const DesignResult resumed = RunOn(none, c, dir);
    EXPECT_EQ(none.calls(), 0);
    EXPECT_EQ(resumed.trainings, 0);
  }
}

// --train-seeds 2: each candidate trains twice (in its folder and in
// seed-<seed + 1>/), is ranked by the mean and shown its worst; resuming
// after the second seed's files (and the feedback waiting for them) are
// lost trains that seed alone and ends with the same files.
TEST(LoopTest, TrainSeedsRankByTheMeanAndShowTheWorst) {
  const std::string dir = testing::FreshDir("train_seeds");
  DesignConfig c = testing::TinyConfig();
  c.samples = 2;
  c.train_seeds = 2;
  FakeChat chat({testing::GoodAnswer(), testing::RefinedAnswer()});
  const DesignResult r = RunOn(chat, c, dir);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(r.rounds.size(), 2u);
  EXPECT_EQ(r.trainings, 4);
  const std::string second = "seed-" + std::to_string(c.assess.train_seed + 1);
  for (const RoundRecord& round : r.rounds) {
    ASSERT_TRUE(round.evaluated) << round.message;
    const std::string folder = dir + "/" + round.folder;
    EXPECT_EQ(ReadJson(folder + "/summary.json")["seed"], c.assess.train_seed);
    EXPECT_EQ(ReadJson(folder + "/" + second + "/summary.json")["seed"], c.assess.train_seed + 1);
    EXPECT_NE(base::ReadFile(folder + "/policy.bin").value(),
              base::ReadFile(folder + "/" + second + "/policy.bin").value());
    const nlohmann::json seeds = ReadJson(folder + "/seeds.json");
    ASSERT_EQ(seeds["seeds"].size(), 2u) << seeds.dump();
    const double a = seeds["seeds"][0]["success_rate"], b = seeds["seeds"][1]["success_rate"];
    EXPECT_DOUBLE_EQ(round.success_rate, (a + b) / 2);
    EXPECT_DOUBLE_EQ(round.worst_success_rate, std::min(a, b));
    EXPECT_EQ(round.train_seeds, 2);
    const nlohmann::json record = ReadJson(folder + "/round.json");
    EXPECT_EQ(record["train_seeds"], 2);
    EXPECT_DOUBLE_EQ(record["worst_success_rate"].get<double>(), std::min(a, b));
    const std::string feedback = base::ReadFile(folder + "/feedback.txt").value();
    EXPECT_NE(feedback.find("Success rate per seed"), std::string::npos) << feedback;
    EXPECT_NE(feedback.find("ranked by the mean"), std::string::npos) << feedback;
    EXPECT_NE(round.message.find("worst"), std::string::npos) << round.message;
  }
  const nlohmann::json result = ResultJson(dir);
  EXPECT_NE(result["ranked_by"].get<std::string>().find("mean success rate over 2 training seeds"),
            std::string::npos)
      << result["ranked_by"];
  EXPECT_TRUE(result.contains("best_worst_success_rate"));
  EXPECT_EQ(ReadJson(dir + "/session.json")["train_seeds"], 2);

  const std::map<std::string, std::string> before = testing::ReadTree(dir);
  const std::string last = dir + "/" + r.rounds[1].folder;
  fs::remove_all(last + "/" + second);
  for (const char* f : {"feedback.txt", "seeds.json", "timings.json", "round.json"})
    fs::remove(last + "/" + f);
  fs::remove(dir + "/result.json");
  FakeChat none({});
  const DesignResult resumed = RunOn(none, c, dir);
  ASSERT_TRUE(resumed.ok()) << resumed.error;
  EXPECT_EQ(none.calls(), 0);
  EXPECT_EQ(resumed.trainings, 1);
  EXPECT_EQ(resumed.Table(), r.Table());
  const std::map<std::string, std::string> after = testing::ReadTree(dir);
  EXPECT_EQ(after.size(), before.size());
  for (const auto& [path, text] : before) {
    const std::string file = fs::path(path).filename().string();
    if (file == "timings.json" || file == "summary.json" || file == "result.json" ||
        file == "report.html")
      continue;  // clock readings and this run's counts
    ASSERT_TRUE(after.count(path) > 0) << path;
    EXPECT_EQ(after.at(path), text) << path;
  }
}

TEST(LoopTest, ModelFailureStopsWithTheSessionSaved) {
  const std::string dir = testing::FreshDir("failure");
  FakeChat chat({testing::BrokenAnswer()});
  const DesignResult r = RunOn(chat, testing::TinyConfig(), dir);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.stop_reason, "error");
  EXPECT_NE(r.error.find("no scripted answer left"), std::string::npos);
  EXPECT_EQ(ResultJson(dir)["stop_reason"], "error");
  EXPECT_TRUE(base::FileExists(dir + "/round-002-repair/prompt.json"));
  EXPECT_FALSE(base::FileExists(dir + "/round-002-repair/answer.txt"));
}

void ExpectNoSecretOrTempFile(const std::string& dir, const std::string& secret) {
  for (const auto& [path, text] : testing::ReadTree(dir)) {
    EXPECT_EQ(text.find(secret), std::string::npos) << path << " contains the API key";
    EXPECT_FALSE(base::IsTemporaryName(path)) << path;
  }
}

TEST(LoopTest, ApiKeyNeverReachesTheSession) {
  const std::string secret = "sk-test-DO-NOT-WRITE-4242";
  ::setenv("REWARDC_DESIGN_TEST_KEY", secret.c_str(), 1);
  const std::string dir = testing::FreshDir("api_key");
  DesignConfig c = testing::TinyConfig();
  c.llm_key_env = "REWARDC_DESIGN_TEST_KEY";
  FakeChat chat({testing::BrokenAnswer(), testing::GoodAnswer()}, "REWARDC_DESIGN_TEST_KEY");
  const DesignResult r = RunOn(chat, c, dir);
  ASSERT_TRUE(r.ok()) << r.error;
  ExpectNoSecretOrTempFile(dir, secret);
  EXPECT_EQ(ReadJson(dir + "/session.json")["llm_key_env"], "REWARDC_DESIGN_TEST_KEY");
}

// End to end through the OpenAI client and the loopback server: the key is
// sent in the header and written nowhere.
TEST(LoopTest, OpenAiClientThroughTheLoopbackServer) {
  const std::string secret = "sk-test-LOOPBACK-777";
  ::setenv("REWARDC_DESIGN_TEST_KEY2", secret.c_str(), 1);
  fake_http::FakeServer server(
      {fake_http::ScriptedResponse::Json(fake_http::OpenAiAnswer(testing::BrokenAnswer(), 50, 20)),
       fake_http::ScriptedResponse::Json(fake_http::OpenAiAnswer(testing::GoodAnswer(), 60, 25))});
  ASSERT_TRUE(server.ok()) << server.error();
  llm::LlmOptions options;
  options.model = "fake-model";
  options.base_url = server.url() + "/v1";
  options.api_key_env = "REWARDC_DESIGN_TEST_KEY2";
  auto made = llm::MakeChatClient(options);
  ASSERT_TRUE(made.ok());
  llm::ChatClient& client = *made.value();
  const std::string dir = testing::FreshDir("openai");
  DesignConfig c = testing::TinyConfig();
  c.llm = "openai:fake-model";
  c.llm_description = client.Describe();
  c.llm_key_env = options.api_key_env;
  const DesignResult r = RunOn(client, c, dir);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(server.request_count(), 2);
  EXPECT_EQ(server.requests()[0].Header("Authorization").value_or(""), "Bearer " + secret);
  EXPECT_EQ(r.tokens.total(), 50 + 20 + 60 + 25);
  EXPECT_TRUE(r.rounds[1].evaluated);
  ExpectNoSecretOrTempFile(dir, secret);
}

}  // namespace
}  // namespace rewardc::design
