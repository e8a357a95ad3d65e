// Helpers for the design tests: a scripted ChatClient, reward answers,
// tiny training settings and session-folder utilities.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "design/loop.h"
#include "llm/chat.h"
#include "tasks/task_spec.h"

namespace rewardc::design::testing {

// Answers with the scripted texts in order; counts and records requests.
// Reads an API key from an environment variable, as a real client would.
class FakeChat : public llm::ChatClient {
 public:
  explicit FakeChat(std::vector<std::string> answers, std::string key_env = "");
  llm::ChatResult Complete(const llm::ChatRequest& request) override;
  std::string Describe() const override { return "fake chat"; }
  int calls() const { return static_cast<int>(requests_.size()); }
  const std::vector<llm::ChatRequest>& requests() const { return requests_; }

 private:
  std::vector<std::string> answers_;
  std::string key_;  // never written anywhere
  std::vector<llm::ChatRequest> requests_;
};

// Answers for quadcopter/hovering.
std::string BrokenAnswer();   // prose + code with an unknown name (E0101)
std::string GoodAnswer();     // prose + a compiling reward
std::string RefinedAnswer();  // another compiling reward
std::string NoCodeAnswer();   // prose only

const tasks::TaskSpec& Hovering();
// Tiny training (one PPO iteration) and a short evaluation.
DesignConfig TinyConfig();
EnvFactory Envs();

// A fresh empty folder under the test temp dir.
std::string FreshDir(const std::string& name);
// Every regular file below dir: relative path -> contents.
std::map<std::string, std::string> ReadTree(const std::string& dir);

}  // namespace rewardc::design::testing
