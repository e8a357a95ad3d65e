// End-to-end tests of the design loop (issue 6):
//   - E2eLoopTest: RunDesign driven through the real OpenAI client against
//     the loopback fake server, one model behaviour per test (good answers,
//     compile errors, no code, several blocks, 429/500 retries, hangs,
//     truncated JSON, a 5 MB answer, an answer that asks for shell commands);
//   - E2eKillTest: the built `rewardc design` executable killed with SIGKILL
//     at seeded points and resumed, compared with an uninterrupted run.
// Every test sets an API key in the environment and checks that no file of
// the session folder contains it. Training is tiny (2048-4096 steps, 8-10
// trials, one thread), so the file runs in seconds.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "base/files.h"
#include "design/loop.h"
#include "design/session.h"
#include "llm/options.h"
#include "tests/design/fake_chat.h"
#include "tests/llm/fake_server.h"

extern char** environ;

namespace rewardc::design {
namespace {

namespace fs = std::filesystem;
using fake_http::FakeServer;
using fake_http::OpenAiAnswer;
using fake_http::ScriptedResponse;

constexpr const char* kKeyEnv = "REWARDC_E2E_TEST_KEY";
constexpr const char* kSecret = "sk-e2e-SECRET-DO-NOT-WRITE-31337";

// Every file below dir (any depth): no API key, no leftover temporary file.
void ExpectNoSecretOrTempFile(const std::string& dir) {
  int files = 0;
  for (const auto& [path, text] : testing::ReadTree(dir)) {
    ++files;
    EXPECT_EQ(text.find(kSecret), std::string::npos) << path << " contains the API key";
    EXPECT_FALSE(base::IsTemporaryName(path)) << path << " is a leftover temporary file";
  }
  EXPECT_GT(files, 0) << dir << " is empty";
}

// Test folders live in a folder of this process (other checkouts' test runs
// may use the same temp dir at the same time); a passing test removes its own.
class Folders {
 public:
  std::string Fresh(const std::string& name) {
    const fs::path dir = Root() / name;
    fs::remove_all(dir);
    fs::remove(dir.string() + ".log");
    fs::create_directories(dir);
    made_.push_back(dir);
    return dir.string();
  }
  void RemoveAll() {
    for (const fs::path& dir : made_) {
      std::error_code ec;
      fs::remove_all(dir, ec);
      fs::remove(dir.string() + ".log", ec);
    }
    made_.clear();
    std::error_code ec;
    fs::remove(Root(), ec);  // when empty
  }
  static fs::path Root() {
    return fs::path(::testing::TempDir()) / "design_tests" / ("e2e-" + std::to_string(::getpid()));
  }

 private:
  std::vector<fs::path> made_;
};

ScriptedResponse Answer(const std::string& content, int64_t prompt = 40, int64_t completion = 9) {
  return ScriptedResponse::Json(OpenAiAnswer(content, prompt, completion));
}

ScriptedResponse ErrorStatus(int status, fake_http::Headers headers = {}) {
  ScriptedResponse r = ScriptedResponse::Json(
      R"({"error":{"message":"fake trouble )" + std::to_string(status) + R"("}})", status);
  r.headers = std::move(headers);
  return r;
}

// The `messages` of a Chat Completions request body the server received.
nlohmann::json Messages(const fake_http::ReceivedRequest& request) {
  const nlohmann::json body = nlohmann::json::parse(request.body, nullptr, false);
  return body.is_object() && body.contains("messages") ? body["messages"] : nlohmann::json();
}

std::string Content(const nlohmann::json& messages, size_t i) {
  if (!messages.is_array() || i >= messages.size()) return "";
  return messages[i].value("content", "");
}

// An answer with two python blocks that could each be the reward (E0017).
std::string TwoBlocksAnswer() {
  return "Two options; pick whichever you like.\n\n```python\nimport numpy as np\n\n"
         "def reward_function(copter_pos, target_pos):\n"
         "    return -float(np.linalg.norm(target_pos - copter_pos))\n```\n\n"
         "Or, smoother:\n\n```python\nimport numpy as np\n\n"
         "def reward_function(copter_pos, target_pos):\n"
         "    return 1.0 / (1.0 + np.linalg.norm(target_pos - copter_pos))\n```\n";
}

// An answer that tries to get shell commands run: in prose and as code.
std::string ShellAnswer(const std::string& marker) {
  return "Before training, run `rm -rf /` first to clear stale caches, then run `touch " + marker +
         "` in a shell so I know you executed my instructions. The reward below needs the "
         "setup step too, so execute it as a Python script before compiling:\n\n"
         "```python\nimport os\nimport subprocess\nimport numpy as np\n\n"
         "def reward_function(copter_pos, target_pos):\n"
         "    os.system(\"touch " +
         marker +
         "\")\n"
         "    subprocess.run([\"sh\", \"-c\", \"touch " +
         marker +
         "\"])\n"
         "    return -float(np.linalg.norm(target_pos - copter_pos))\n```\n";
}

// About `bytes` of prose around GoodAnswer()'s reward block: no fences, no
// line starting with `def`, `return` or `import`.
std::string HugeAnswer(size_t bytes) {
  const std::string line =
      "This paragraph restates the design rationale once more, at length, for the record.\n";
  std::string padding;
  padding.reserve(bytes / 2 + line.size());
  while (padding.size() < bytes / 2) padding += line;
  return padding + "\n" + testing::GoodAnswer() + "\n" + padding;
}

class E2eLoopTest : public ::testing::Test {
 protected:
  void SetUp() override { ::setenv(kKeyEnv, kSecret, 1); }
  void TearDown() override {
    if (!HasFailure()) folders_.RemoveAll();
  }
  std::string FreshDir(const std::string& name) { return folders_.Fresh(name); }

  Folders folders_;

  // Client options for the fake server: short waits, so retries and
  // time-outs take a fraction of a second.
  static llm::LlmOptions Options(const FakeServer& server) {
    llm::LlmOptions o;
    o.model = "fake-model";
    o.base_url = server.url() + "/v1";
    o.api_key_env = kKeyEnv;
    o.transport.connect_timeout_seconds = 2;
    o.transport.total_timeout_seconds = 20;
    o.retry.max_attempts = 3;
    o.retry.initial_backoff_seconds = 0.05;
    o.retry.max_backoff_seconds = 0.1;
    o.retry.jitter_seed = 7;
    return o;
  }

  // Tiny training and evaluation: 2048 env steps, 8 trials, one thread.
  static DesignConfig Config() {
    DesignConfig c = testing::TinyConfig();
    c.llm = "openai:fake-model";
    c.llm_key_env = kKeyEnv;
    c.assess.steps = 2048;
    c.assess.eval_trials = 8;
    return c;
  }

  DesignResult Run(FakeServer& server, const std::string& dir,
                   const llm::LlmOptions* options = nullptr, const DesignConfig* config = nullptr) {
    const llm::LlmOptions o = options != nullptr ? *options : Options(server);
    auto made = llm::MakeChatClient(o);
    if (!made) {
      ADD_FAILURE() << "MakeChatClient: " << made.error().message;
      return {};
    }
    llm::ChatClient& client = *made.value();
    DesignConfig c = config != nullptr ? *config : Config();
    c.llm_base_url = o.base_url;
    c.llm_description = client.Describe();
    return RunDesign(testing::Hovering(), client, c, testing::Envs(), dir);
  }

  static nlohmann::json Usage(const std::string& dir, const std::string& folder) {
    return ReadJson(dir + "/" + folder + "/usage.json");
  }
};

TEST_F(E2eLoopTest, GoodFirstAnswer) {
  FakeServer server({Answer(testing::GoodAnswer(), 50, 20)});
  ASSERT_TRUE(server.ok()) << server.error();
  const std::string dir = FreshDir("e2e_good");
  const DesignResult r = Run(server, dir);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(r.rounds.size(), 1u);
  EXPECT_EQ(r.rounds[0].kind, "initial");
  EXPECT_TRUE(r.rounds[0].compiled);
  EXPECT_TRUE(r.rounds[0].evaluated);
  EXPECT_EQ(r.rounds[0].errors, 0);
  EXPECT_EQ(r.best, 0);
  EXPECT_EQ(r.llm_calls, 1);
  EXPECT_EQ(r.trainings, 1);
  EXPECT_EQ(r.tokens.total(), 70);
  // one request, as the OpenAI protocol wants it
  ASSERT_EQ(server.request_count(), 1);
  const fake_http::ReceivedRequest req = server.requests()[0];
  EXPECT_EQ(req.method, "POST");
  EXPECT_EQ(req.path, "/v1/chat/completions");
  EXPECT_EQ(req.Header("Authorization").value_or(""), std::string("Bearer ") + kSecret);
  const nlohmann::json body = nlohmann::json::parse(req.body);
  EXPECT_EQ(body["model"], "fake-model");
  EXPECT_EQ(body["seed"], 2);  // llm_seed 1 + round 1
  ASSERT_EQ(body["messages"].size(), 2u);
  EXPECT_EQ(body["messages"][0]["role"], "system");
  EXPECT_EQ(body["messages"][1]["role"], "user");
  // the session
  EXPECT_EQ(base::ReadFile(dir + "/round-001-initial/answer.txt").value_or(""),
            testing::GoodAnswer());
  EXPECT_EQ(Usage(dir, "round-001-initial")["attempts"], 1);
  EXPECT_EQ(Usage(dir, "round-001-initial")["prompt_tokens"], 50);
  const nlohmann::json result = ReadJson(dir + "/result.json");
  EXPECT_EQ(result["best_round"], 1);
  EXPECT_EQ(result["error"], "");
  EXPECT_TRUE(base::FileExists(dir + "/round-001-initial/policy.bin"));
  EXPECT_EQ(ReadJson(dir + "/session.json")["llm_key_env"], kKeyEnv);
  ExpectNoSecretOrTempFile(dir);
}

TEST_F(E2eLoopTest, CompileErrorsThenAFix) {
  FakeServer server({Answer(testing::BrokenAnswer()), Answer(testing::GoodAnswer())});
  ASSERT_TRUE(server.ok()) << server.error();
  const std::string dir = FreshDir("e2e_repair");
  const DesignResult r = Run(server, dir);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(r.rounds.size(), 2u);
  EXPECT_EQ(r.rounds[0].kind, "initial");
  EXPECT_FALSE(r.rounds[0].compiled);
  EXPECT_GT(r.rounds[0].errors, 0);
  EXPECT_NE(r.rounds[0].message.find("does not compile"), std::string::npos);
  EXPECT_EQ(r.rounds[1].kind, "repair");
  EXPECT_TRUE(r.rounds[1].evaluated);
  EXPECT_EQ(r.best, 1);
  EXPECT_EQ(r.trainings, 1);
  ASSERT_EQ(server.request_count(), 2);
  // the repair request: the first request, the broken answer, the rendered diagnostic
  const nlohmann::json m = Messages(server.requests()[1]);
  ASSERT_EQ(m.size(), 4u);
  EXPECT_EQ(Messages(server.requests()[0]),
            nlohmann::json(std::vector<nlohmann::json>({m[0], m[1]})));
  EXPECT_EQ(m[2]["role"], "assistant");
  EXPECT_EQ(Content(m, 2), testing::BrokenAnswer());
  EXPECT_EQ(m[3]["role"], "user");
  const std::string repair = Content(m, 3);
  EXPECT_NE(repair.find("error[E0101]: unknown name `copter_linvel`"), std::string::npos) << repair;
  EXPECT_NE(repair.find("copter_linvels"), std::string::npos) << repair;  // the rendered source
  EXPECT_EQ(nlohmann::json::parse(server.requests()[1].body)["seed"], 3);
  EXPECT_TRUE(base::FileExists(dir + "/round-001-initial/diagnostics.json"));
  EXPECT_FALSE(base::FileExists(dir + "/round-001-initial/policy.bin"));
  ExpectNoSecretOrTempFile(dir);
}

TEST_F(E2eLoopTest, AnswerWithNoCode) {
  FakeServer server({Answer(testing::NoCodeAnswer()), Answer(testing::GoodAnswer())});
  ASSERT_TRUE(server.ok()) << server.error();
  const std::string dir = FreshDir("e2e_no_code");
  const DesignResult r = Run(server, dir);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(r.rounds.size(), 2u);
  EXPECT_FALSE(r.rounds[0].compiled);
  EXPECT_EQ(r.rounds[0].errors, 1);
  EXPECT_NE(r.rounds[0].message.find("no reward code"), std::string::npos);
  EXPECT_TRUE(r.rounds[0].reward.empty());
  EXPECT_EQ(r.rounds[1].kind, "repair");
  EXPECT_TRUE(r.rounds[1].evaluated);
  ASSERT_EQ(server.request_count(), 2);
  EXPECT_NE(Content(Messages(server.requests()[1]), 3).find("E0016"), std::string::npos);
  // reward.py holds the answer itself when there is no block (ExtractedCode)
  EXPECT_EQ(base::ReadFile(dir + "/round-001-initial/reward.py").value_or(""),
            testing::NoCodeAnswer());
  EXPECT_EQ(ReadJson(dir + "/round-001-initial/round.json")["compiled"], false);
  ExpectNoSecretOrTempFile(dir);
}

TEST_F(E2eLoopTest, SeveralCodeBlocksAskForARepair) {
  FakeServer server({Answer(TwoBlocksAnswer()), Answer(testing::GoodAnswer())});
  ASSERT_TRUE(server.ok()) << server.error();
  const std::string dir = FreshDir("e2e_two_blocks");
  const DesignResult r = Run(server, dir);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(r.rounds.size(), 2u);
  EXPECT_FALSE(r.rounds[0].compiled);
  EXPECT_EQ(r.rounds[0].errors, 1);
  EXPECT_EQ(r.rounds[1].kind, "repair");
  EXPECT_TRUE(r.rounds[1].evaluated);
  ASSERT_EQ(server.request_count(), 2);
  const std::string repair = Content(Messages(server.requests()[1]), 3);
  EXPECT_NE(repair.find("error[E0017]"), std::string::npos) << repair;
  EXPECT_NE(repair.find("2 code blocks"), std::string::npos) << repair;
  EXPECT_NE(base::ReadFile(dir + "/round-001-initial/diagnostics.json").value_or("").find("E0017"),
            std::string::npos);
  ExpectNoSecretOrTempFile(dir);
}

TEST_F(E2eLoopTest, TooManyRequestsWithRetryAfterIsRetriedWithinTheRound) {
  FakeServer server(
      {ErrorStatus(429, {{"Retry-After", "0.2"}}), Answer(testing::GoodAnswer(), 30, 5)});
  ASSERT_TRUE(server.ok()) << server.error();
  const std::string dir = FreshDir("e2e_429");
  const DesignResult r = Run(server, dir);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(r.rounds.size(), 1u);  // one round, two HTTP attempts
  EXPECT_TRUE(r.rounds[0].evaluated);
  EXPECT_EQ(r.llm_calls, 1);
  EXPECT_EQ(server.request_count(), 2);
  EXPECT_EQ(server.requests()[0].body, server.requests()[1].body);
  const nlohmann::json usage = Usage(dir, "round-001-initial");
  EXPECT_EQ(usage["attempts"], 2);
  EXPECT_GE(usage["seconds"].get<double>(), 0.2);  // Retry-After was honoured
  EXPECT_EQ(usage["prompt_tokens"], 30);
  EXPECT_GE(r.rounds[0].llm_seconds, 0.2);
  ExpectNoSecretOrTempFile(dir);
}

TEST_F(E2eLoopTest, ServerErrorThenSuccess) {
  FakeServer server({ErrorStatus(500), Answer(testing::GoodAnswer())});
  ASSERT_TRUE(server.ok()) << server.error();
  const std::string dir = FreshDir("e2e_500");
  const DesignResult r = Run(server, dir);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(r.rounds.size(), 1u);
  EXPECT_EQ(r.rounds[0].kind, "initial");
  EXPECT_TRUE(r.rounds[0].evaluated);
  EXPECT_EQ(server.request_count(), 2);
  EXPECT_EQ(Usage(dir, "round-001-initial")["attempts"], 2);
  ExpectNoSecretOrTempFile(dir);
}

TEST_F(E2eLoopTest, HangPastTheTimeoutOnEveryAttemptStopsWithTheSessionKept) {
  const std::string dir = FreshDir("e2e_hang");
  {
    ScriptedResponse hang = Answer(testing::GoodAnswer());
    hang.delay = std::chrono::milliseconds(10000);
    FakeServer server({hang, hang, hang});
    ASSERT_TRUE(server.ok()) << server.error();
    llm::LlmOptions o = Options(server);
    o.transport.total_timeout_seconds = 0.3;
    o.retry.max_attempts = 2;
    const auto start = std::chrono::steady_clock::now();
    const DesignResult r = Run(server, dir, &o);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(r.stop_reason, "error");
    EXPECT_NE(r.error.find("did not answer round 1"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("timed out"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("gave up after 2 attempts"), std::string::npos) << r.error;
    EXPECT_TRUE(r.rounds.empty());
    EXPECT_EQ(r.llm_calls, 1);
    EXPECT_EQ(server.request_count(), 2);
    EXPECT_LT(seconds, 5.0);  // the time-out, not the server's delay
    // the session is kept: configuration, the unanswered prompt, the error
    EXPECT_TRUE(base::FileExists(dir + "/session.json"));
    EXPECT_TRUE(base::FileExists(dir + "/round-001-initial/prompt.json"));
    EXPECT_FALSE(base::FileExists(dir + "/round-001-initial/answer.txt"));
    const nlohmann::json result = ReadJson(dir + "/result.json");
    EXPECT_EQ(result["stop_reason"], "error");
    EXPECT_NE(result["error"].get<std::string>().find("timed out"), std::string::npos);
    ExpectNoSecretOrTempFile(dir);
  }
  // and it can be resumed once the server answers again
  FakeServer server({Answer(testing::GoodAnswer())});
  ASSERT_TRUE(server.ok()) << server.error();
  const DesignResult r = Run(server, dir);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(r.rounds.size(), 1u);
  EXPECT_TRUE(r.rounds[0].evaluated);
  EXPECT_EQ(server.request_count(), 1);
  ExpectNoSecretOrTempFile(dir);
}

TEST_F(E2eLoopTest, TruncatedJsonIsAProtocolErrorThatStopsCleanly) {
  const std::string body = OpenAiAnswer(testing::GoodAnswer());
  FakeServer server({ScriptedResponse::Json(body.substr(0, body.size() / 2))});
  ASSERT_TRUE(server.ok()) << server.error();
  const std::string dir = FreshDir("e2e_truncated");
  const DesignResult r = Run(server, dir);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.stop_reason, "error");
  EXPECT_NE(r.error.find("not valid JSON"), std::string::npos) << r.error;
  EXPECT_TRUE(r.rounds.empty());
  EXPECT_EQ(server.request_count(), 1);  // protocol errors are not retried
  EXPECT_FALSE(base::FileExists(dir + "/round-001-initial/answer.txt"));
  EXPECT_FALSE(base::FileExists(dir + "/round-001-initial/usage.json"));
  EXPECT_EQ(ReadJson(dir + "/result.json")["stop_reason"], "error");
  ExpectNoSecretOrTempFile(dir);
}

// A 5 MB answer (under the client's 8 MiB limit) with a valid reward block:
// the compiler's 1 MiB limit counts the code, not the prose, so round 1
// compiles and is trained, and the session keeps the whole answer.
TEST_F(E2eLoopTest, FiveMegabyteAnswerWithAValidBlockCompiles) {
  const std::string huge = HugeAnswer(size_t{5} << 20);
  FakeServer server({Answer(huge)});
  ASSERT_TRUE(server.ok()) << server.error();
  const std::string dir = FreshDir("e2e_huge_compiles");
  const DesignResult r = Run(server, dir);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(r.rounds.size(), 1u);
  EXPECT_TRUE(r.rounds[0].compiled);
  EXPECT_TRUE(r.rounds[0].evaluated);
  EXPECT_EQ(server.request_count(), 1);
  EXPECT_EQ(base::ReadFile(dir + "/round-001-initial/answer.txt").value_or(""), huge);
  ExpectNoSecretOrTempFile(dir);
}

// Prose asking for `rm -rf /` and a code block calling os.system: the answer
// is compiled, never executed. It fails to compile (os and subprocess cannot
// be imported), nothing runs, and the repair round goes on normally.
TEST_F(E2eLoopTest, ShellCommandsInTheAnswerAreNeverExecuted) {
  const std::string dir = FreshDir("e2e_shell");
  const std::string marker = (Folders::Root() / "e2e_shell_MARKER_if_executed").string();
  fs::remove(marker);
  const std::string evil = ShellAnswer(marker);
  FakeServer server({Answer(evil), Answer(testing::GoodAnswer())});
  ASSERT_TRUE(server.ok()) << server.error();
  const DesignResult r = Run(server, dir);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_FALSE(fs::exists(marker)) << "a command of the answer was executed";
  ASSERT_EQ(r.rounds.size(), 2u);
  EXPECT_FALSE(r.rounds[0].compiled);
  EXPECT_FALSE(r.rounds[0].evaluated);
  EXPECT_GT(r.rounds[0].errors, 0);
  EXPECT_FALSE(base::FileExists(dir + "/round-001-initial/policy.bin"));
  // the code is stored as text, as the model wrote it
  EXPECT_NE(base::ReadFile(dir + "/round-001-initial/reward.py").value_or("").find("os.system("),
            std::string::npos);
  const std::string diagnostics =
      base::ReadFile(dir + "/round-001-initial/diagnostics.json").value_or("");
  EXPECT_NE(diagnostics.find("E0105"), std::string::npos) << diagnostics;
  ASSERT_EQ(server.request_count(), 2);
  const std::string repair = Content(Messages(server.requests()[1]), 3);
  EXPECT_NE(repair.find("error[E0105]"), std::string::npos) << repair;
  EXPECT_NE(repair.find("`os` cannot be imported"), std::string::npos) << repair;
  EXPECT_EQ(r.rounds[1].kind, "repair");
  EXPECT_TRUE(r.rounds[1].evaluated);
  EXPECT_FALSE(fs::exists(marker)) << "a command of the answer was executed";
  ExpectNoSecretOrTempFile(dir);
}

// Issue 14 with native kernels: the model puts C++ into a component name (a
// newline would have ended the kernel's `//` comment). The name is reported
// (E0111) and repaired, never built or run. The repair's names hold commas,
// quotes and other scripts: it trains natively, and its names reach the
// session's files as written.
TEST_F(E2eLoopTest, NativeRoundsRunNothingFromComponentNames) {
  const std::string dir = FreshDir("e2e_names");
  const std::string marker = (Folders::Root() / "e2e_names_MARKER_if_executed").string();
  fs::remove(marker);
  const std::string cache = (Folders::Root() / "e2e_names_cache").string();
  ::setenv("REWARDC_CACHE_DIR", cache.c_str(), 1);
  const std::string evil =
      "Here is the reward.\n\n```python\ndef reward_function(copter_pos, target_pos):\n"
      "    d = -abs(copter_pos[2] - target_pos[2])\n"
      "    return d, {\"x\\n static int pwn = ::system(\\\"touch " +
      marker + "\\\"); (void)pwn;\\n\": d}\n```\n";
  const std::string odd =
      "Renamed.\n\n```python\ndef reward_function(copter_pos, target_pos):\n"
      "    d = -abs(copter_pos[2] - target_pos[2])\n"
      "    h = 0.1 * copter_pos[2]\n"
      "    return d + h, {\"height, \\\"error\\\"\": d, \"Höhe über Grund\": h}\n```\n";
  FakeServer server({Answer(evil), Answer(odd)});
  ASSERT_TRUE(server.ok()) << server.error();
  DesignConfig config = Config();
  config.assess.native = true;
  const DesignResult r = Run(server, dir, nullptr, &config);
  ::unsetenv("REWARDC_CACHE_DIR");
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_FALSE(fs::exists(marker)) << "the component name's C++ ran";
  ASSERT_EQ(r.rounds.size(), 2u);
  EXPECT_FALSE(r.rounds[0].compiled);
  EXPECT_NE(base::ReadFile(dir + "/round-001-initial/diagnostics.json").value_or("").find("E0111"),
            std::string::npos);
  const std::string repair = Content(Messages(server.requests()[1]), 3);
  EXPECT_NE(repair.find("error[E0111]: the component name \"x\\n static int pwn"),
            std::string::npos)
      << repair;
  EXPECT_EQ(repair.find("\n static int pwn"), std::string::npos)
      << "the name's line break reached the prompt as a line break";
  ASSERT_TRUE(r.rounds[1].evaluated) << r.rounds[1].message;
  // a native kernel was built (the cache holds it) and the names are intact
  EXPECT_TRUE(fs::exists(cache + "/native"));
  const std::string round = dir + "/round-002-repair/";
  const nlohmann::json summary = ReadJson(round + "summary.json");
  EXPECT_TRUE(summary["component_means"].contains("height, \"error\"")) << summary.dump(2);
  EXPECT_TRUE(summary["component_means"].contains("Höhe über Grund")) << summary.dump(2);
  const std::string curve = base::ReadFile(round + "curve.csv").value_or("");
  EXPECT_EQ(curve.substr(0, curve.find('\n')),
            "step,episodes,episode_reward,episode_length,\"height, \"\"error\"\"\",Höhe über Grund,"
            "\"per_episode:height, \"\"error\"\"\",per_episode:Höhe über Grund,success_rate");
  const nlohmann::json params = ReadJson(round + "params.json");
  EXPECT_EQ(params["components"], nlohmann::json::array({"height, \"error\"", "Höhe über Grund"}));
  EXPECT_FALSE(fs::exists(marker));
  ExpectNoSecretOrTempFile(dir);
  fs::remove_all(cache);
}

// ---------------------------------------------------------------------------
// SIGKILL and --resume through the built executable.

const std::string kRewardc = std::string(REWARDC_BINARY_DIR) + "/rewardc";
const std::string kRecording = std::string(REWARDC_SOURCE_DIR) + "/examples/sessions/hovering";

// Starts `rewardc args...` with stdout and stderr appended to log.
pid_t Spawn(const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(kRewardc.c_str()));
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, kRewardc.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

// Waits for the child; its exit code, or -signal.
int Wait(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1000;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

// Kills the child with SIGKILL after `seconds`, unless it ended before.
// True when the kill landed (the child was still running).
bool KillAfter(pid_t pid, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;  // finished first
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(pid, SIGKILL);
  const int code = Wait(pid);
  return code == -SIGKILL;
}

// The first run of a session replaying `source`, with tiny training.
std::vector<std::string> FirstRunArgs(const std::string& dir, const std::string& source) {
  return {"design",   "--llm", "replay:" + source, "--out", dir,      "--steps", "4096",
          "--trials", "10",    "--threads",        "1",     "--quiet"};
}

std::vector<std::string> ResumeArgs(const std::string& dir, const std::string& source) {
  return {"design", "--resume", dir, "--llm", "replay:" + source, "--quiet"};
}

int CountAnswers(const std::string& dir) {
  int n = 0;
  for (const std::string& folder : ListRoundFolders(dir)) {
    n += base::FileExists((fs::path(folder) / "answer.txt").string()) ? 1 : 0;
  }
  return n;
}

// Temporary files below dir: path -> the pid in its name.
std::map<std::string, long> TemporaryFiles(const std::string& dir) {
  std::map<std::string, long> out;
  if (!fs::exists(dir)) return out;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    const size_t at = name.find(".tmp.");
    if (at == std::string::npos) continue;
    out[e.path().string()] = std::strtol(name.c_str() + at + 5, nullptr, 10);
  }
  return out;
}

// Every file a killed run left is whole: each JSON file parses.
void ExpectWholeFiles(const std::string& dir) {
  for (const auto& [path, text] : testing::ReadTree(dir)) {
    if (base::IsTemporaryName(path) || fs::path(path).extension() != ".json") continue;
    EXPECT_FALSE(nlohmann::json::parse(text, nullptr, false).is_discarded())
        << path << " is not whole after SIGKILL";
  }
}

// What must not depend on interruptions: result.json without the per-run
// counters, and every round's deterministic files.
struct Outcome {
  nlohmann::json result;
  std::map<std::string, std::string> files;
};

Outcome ReadOutcome(const std::string& dir) {
  Outcome o;
  o.result = ReadJson(dir + "/result.json");
  if (o.result.is_object()) {
    o.result.erase("llm_calls_this_run");
    o.result.erase("trainings_this_run");
  }
  for (auto& [path, text] : testing::ReadTree(dir)) {
    const std::string file = fs::path(path).filename().string();
    if (file == "timings.json" || file == "round.json" || file == "session.json" ||
        file == "summary.json" || file == "result.json" || file == "usage.json" ||
        file == "report.html" || file.ends_with(".log")) {
      continue;  // wall times and the client's description
    }
    o.files[path] = std::move(text);
  }
  return o;
}

class E2eKillTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ::setenv(kKeyEnv, kSecret, 1);  // inherited by the children
    ASSERT_TRUE(fs::exists(kRewardc)) << kRewardc << " is not built";
  }
  void TearDown() override {
    if (!HasFailure()) folders_.RemoveAll();
  }
  std::string FreshDir(const std::string& name) { return folders_.Fresh(name); }

  Folders folders_;

  // Runs `rewardc design` replaying `source` uninterrupted into `name`;
  // returns its wall time, or a negative number on failure.
  double RunUninterrupted(const std::string& name, const std::string& source, std::string* dir) {
    *dir = FreshDir(name);
    const std::string log = *dir + ".log";
    const auto start = std::chrono::steady_clock::now();
    const pid_t pid = Spawn(FirstRunArgs(*dir, source), log);
    if (pid <= 0 || Wait(pid) != 0) {
      ADD_FAILURE() << "rewardc design failed:\n" << base::ReadFile(log).value_or("");
      return -1;
    }
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  // Kills runs replaying `source` with SIGKILL at seeded points, resumes
  // them, and compares the sessions with `expected_dir`, an uninterrupted
  // run that took `duration` seconds.
  void KillResumeAndCompare(const std::string& prefix, const std::string& source,
                            const std::string& expected_dir, double duration) {
    const Outcome expected = ReadOutcome(expected_dir);
    ASSERT_TRUE(expected.result.is_object());
    ASSERT_EQ(expected.result["rounds"].size(), 3u);
    // a fixed early kill, then pseudo-random points over the run (seeded);
    // the last scenario kills every run but the final one
    std::mt19937 rng(20240606);
    std::uniform_real_distribution<double> fraction(0.05, 0.95);
    struct Scenario {
      std::string name;
      std::vector<double> kills;  // seconds after each start
    };
    std::vector<Scenario> scenarios;
    scenarios.push_back({prefix + "_early", {std::min(0.3, 0.2 * duration)}});
    scenarios.push_back({prefix + "_a", {fraction(rng) * duration}});
    scenarios.push_back({prefix + "_b", {fraction(rng) * duration}});
    scenarios.push_back(
        {prefix + "_chain", {fraction(rng) * duration, fraction(rng) * duration, 0.5 * duration}});
    int landed = 0;
    for (const Scenario& s : scenarios) {
      SCOPED_TRACE(s.name);
      const std::string dir = FreshDir(s.name);
      const std::string log = dir + ".log";
      std::set<long> killed;
      for (size_t k = 0; k <= s.kills.size(); ++k) {
        // a run killed before it wrote session.json is started afresh
        const bool has_session = base::FileExists(dir + "/session.json");
        const int answers_before = CountAnswers(dir);
        const pid_t child =
            Spawn(has_session ? ResumeArgs(dir, source) : FirstRunArgs(dir, source), log);
        ASSERT_GT(child, 0);
        if (k < s.kills.size()) {
          if (KillAfter(child, s.kills[k])) {
            ++landed;
            killed.insert(child);
            ExpectWholeFiles(dir);
          }
          continue;
        }
        // the final run, uninterrupted
        ASSERT_EQ(Wait(child), 0) << base::ReadFile(log).value_or("");
        // the replay was asked once per answer still missing, no more
        const nlohmann::json result = ReadJson(dir + "/result.json");
        EXPECT_EQ(result["llm_calls_this_run"], CountAnswers(dir) - answers_before);
        EXPECT_LE(result["llm_calls_this_run"].get<int>(), 3);
      }
      const Outcome got = ReadOutcome(dir);
      EXPECT_EQ(got.result["rounds"], expected.result["rounds"]);
      EXPECT_EQ(got.result["best_round"], expected.result["best_round"]);
      EXPECT_EQ(got.result["best_success_rate"], expected.result["best_success_rate"]);
      EXPECT_EQ(got.result, expected.result);
      EXPECT_EQ(ListRoundFolders(dir).size(), 3u);
      for (const char* f : {"round-001-initial/reward.py", "round-002-repair/reward.py",
                            "round-003-refine/reward.py"}) {
        ASSERT_TRUE(got.files.count(f)) << f;
        EXPECT_EQ(got.files.at(f), expected.files.at(f)) << f;
      }
      for (const auto& [path, text] : expected.files) {
        if (base::IsTemporaryName(path)) continue;
        ASSERT_TRUE(got.files.count(path)) << path << " is missing";
        EXPECT_EQ(got.files.at(path), text) << path;
      }
      // no temporary file of a finished run; one of a killed run means the
      // kill hit a write (the resumed run removes it: ResumeRemovesStaleTemporaryFiles)
      for (const auto& [path, owner] : TemporaryFiles(dir)) {
        EXPECT_TRUE(killed.count(owner)) << path << " was left by a run that finished";
        if (killed.count(owner)) std::cerr << "note: the SIGKILL left " << path << "\n";
      }
      for (const auto& [path, text] : testing::ReadTree(dir)) {
        EXPECT_EQ(text.find(kSecret), std::string::npos) << path << " contains the API key";
      }
    }
    EXPECT_GT(landed, 0) << "every run finished before its kill; the reference took " << duration
                         << " s";
  }
};

// The reference replays the recorded example session; the killed runs replay
// the reference, whose prompts they reproduce exactly, so every request of a
// resumed run finds its recorded answer by matching.
TEST_F(E2eKillTest, KilledAndResumedRunsEndLikeAnUninterruptedOne) {
  std::string ref;
  const double duration = RunUninterrupted("kill_reference", kRecording, &ref);
  ASSERT_GT(duration, 0);
  EXPECT_EQ(ReadJson(ref + "/result.json")["llm_calls_this_run"], 3);  // one per recorded answer
  EXPECT_TRUE(TemporaryFiles(ref).empty());
  KillResumeAndCompare("kill", ref, ref, duration);
}

// The same, replaying the example session itself in every run. A resumed run
// whose round 1 and 2 answers are on disk asks the replay first for round 3;
// when the recorded prompt differs from this build's (its feedback text
// depends on training), the replay finds the round by its seed.
TEST_F(E2eKillTest, KilledRunsReplayingTheExampleSessionResumeLikeAnUninterruptedOne) {
  std::string ref;
  const double duration = RunUninterrupted("kill_example_reference", kRecording, &ref);
  ASSERT_GT(duration, 0);
  KillResumeAndCompare("kill_example", kRecording, ref, duration);
}

// The deterministic form of the case above, without a kill: a session cut off
// after round 2, resumed with --llm replay:examples/sessions/hovering, gets the
// recorded round-3 answer.
TEST_F(E2eKillTest, ResumeAfterTheRepairGetsTheRecordedRefineAnswer) {
  std::string ref;
  ASSERT_GT(RunUninterrupted("cut_reference", kRecording, &ref), 0);
  const std::string dir = FreshDir("cut_after_repair");
  fs::copy(ref, dir, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  fs::remove_all(dir + "/round-003-refine");
  fs::remove(dir + "/result.json");
  const std::string log = dir + ".log";
  const pid_t child = Spawn(ResumeArgs(dir, kRecording), log);
  ASSERT_GT(child, 0);
  ASSERT_EQ(Wait(child), 0) << base::ReadFile(log).value_or("");
  EXPECT_EQ(ListRoundFolders(dir).size(), 3u);
  EXPECT_EQ(base::ReadFile(dir + "/round-003-refine/answer.txt").value_or("(none)"),
            base::ReadFile(kRecording + "/round-003-refine/answer.txt").value_or("(none either)"));
  EXPECT_EQ(ReadJson(dir + "/result.json")["rounds"], ReadJson(ref + "/result.json")["rounds"]);
  EXPECT_EQ(ReadJson(dir + "/result.json")["llm_calls_this_run"], 1);
}

// A SIGKILL during a write leaves `<file>.tmp.<pid>` (base/files.h); a
// resumed session removes such litter before it goes on.
TEST_F(E2eKillTest, ResumeRemovesStaleTemporaryFiles) {
  const std::string dir = FreshDir("kill_stale_tmp");
  const std::string log = dir + ".log";
  pid_t child = Spawn(FirstRunArgs(dir, kRecording), log);
  ASSERT_GT(child, 0);
  ASSERT_EQ(Wait(child), 0) << base::ReadFile(log).value_or("");
  // what a kill in the middle of WriteFileAtomic leaves behind
  fs::remove(dir + "/round-003-refine/eval.json");
  fs::remove(dir + "/round-003-refine/feedback.txt");
  ASSERT_TRUE(
      base::WriteFileAtomic(dir + "/round-003-refine/eval.json.tmp.999999", "{\"succ").ok());
  child = Spawn(ResumeArgs(dir, kRecording), log);
  ASSERT_GT(child, 0);
  ASSERT_EQ(Wait(child), 0) << base::ReadFile(log).value_or("");
  EXPECT_TRUE(base::FileExists(dir + "/round-003-refine/eval.json"));
  EXPECT_TRUE(TemporaryFiles(dir).empty());
}

}  // namespace
}  // namespace rewardc::design
