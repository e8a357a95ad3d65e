#include "tests/design/fake_chat.h"

#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include "base/files.h"
#include "sim/task_env.h"

namespace rewardc::design::testing {

namespace fs = std::filesystem;

FakeChat::FakeChat(std::vector<std::string> answers, std::string key_env)
    : answers_(std::move(answers)) {
  if (!key_env.empty()) {
    const char* key = std::getenv(key_env.c_str());
    key_ = key != nullptr ? key : "";
  }
}

llm::ChatResult FakeChat::Complete(const llm::ChatRequest& request) {
  requests_.push_back(request);
  const size_t i = requests_.size() - 1;
  if (i >= answers_.size()) {
    llm::ChatError e;
    e.kind = llm::ChatError::Kind::kHttp;
    e.http_status = 410;
    e.message = "fake chat: no scripted answer left";
    return base::Unexpected(std::move(e));
  }
  llm::ChatResponse r;
  r.content = answers_[i];
  r.model = "fake";
  r.finish_reason = "stop";
  r.usage.prompt_tokens = 100 + static_cast<int64_t>(i);
  r.usage.completion_tokens = 10;
  return r;
}

std::string BrokenAnswer() {
  return "A first try.\n\n```python\nimport numpy as np\n\n"
         "def reward_function(copter_pos, target_pos, copter_linvels):\n"
         "    distance = np.linalg.norm(target_pos - copter_pos)\n"
         "    return 1.0 / (1.0 + distance) - 0.1 * np.linalg.norm(copter_linvel)\n```\n";
}

std::string GoodAnswer() {
  return "Fixed.\n\n```python\nimport numpy as np\n\n"
         "def reward_function(copter_pos, target_pos, copter_linvels):\n"
         "    distance = np.linalg.norm(target_pos - copter_pos)\n"
         "    closeness = 1.0 / (1.0 + distance)\n"
         "    speed = np.linalg.norm(copter_linvels)\n"
         "    return closeness - speed / 10.0, {\"closeness\": closeness, \"speed\": speed}\n```\n";
}

std::string RefinedAnswer() {
  return "Refined.\n\n```python\nimport numpy as np\n\n"
         "def reward_function(copter_pos, target_pos):\n"
         "    distance = np.linalg.norm(target_pos - copter_pos)\n"
         "    alive = 1.0 if copter_pos[2] >= 0.8 else 0.0\n"
         "    return 2.0 / (1.0 + distance) + alive\n```\n";
}

std::string NoCodeAnswer() {
  return "I would need more information about the robot before writing a reward.\n";
}

const tasks::TaskSpec& Hovering() {
  static const tasks::TaskSpec task = [] {
    tasks::LoadResult r = tasks::LoadTask("quadcopter/hovering");
    EXPECT_TRUE(r.spec.has_value());
    return *r.spec;
  }();
  return task;
}

DesignConfig TinyConfig() {
  DesignConfig c;
  c.task = "quadcopter/hovering";
  c.llm = "fake";
  c.iterations = 0;
  c.repairs = 3;
  c.assess.steps = 1;  // rounded up to one PPO iteration
  c.assess.eval_trials = 8;
  c.assess.threads = 1;
  return c;
}

EnvFactory Envs() { return sim::MakeTaskEnv; }

std::string FreshDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / "design_tests" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

std::map<std::string, std::string> ReadTree(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    out[fs::relative(e.path(), dir).string()] = base::ReadFile(e.path().string()).value_or("");
  }
  return out;
}

}  // namespace rewardc::design::testing
