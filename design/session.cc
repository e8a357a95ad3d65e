#include "design/session.h"

#include <algorithm>
#include <charconv>
#include <filesystem>

#include <fmt/format.h>

#include "base/files.h"

namespace rewardc::design {

namespace fs = std::filesystem;

nlohmann::json ToJson(const DesignConfig& c) {
  nlohmann::json j = {
      {"task", c.task},
      {"llm", c.llm},
      {"llm_description", c.llm_description},
      {"llm_base_url", c.llm_base_url},
      {"llm_key_env", c.llm_key_env},
      {"iterations", c.iterations},
      {"samples", c.samples},
      {"repairs", c.repairs},
      {"history_window", c.history_window},
      {"temperature", c.temperature},
      {"max_tokens", c.max_tokens},
      {"llm_seed", c.llm_seed},
      {"steps", c.assess.steps},
      {"train_seed", c.assess.train_seed},
      {"threads", c.assess.threads},
      {"eval_trials", c.assess.eval_trials},
      {"eval_seed", c.assess.eval_seed},
      {"native", c.assess.native},
  };
  if (c.train_seeds > 1) j["train_seeds"] = c.train_seeds;  // absent for one seed, as before
  if (c.tune.enabled) j["tune"] = c.tune.ToJson();  // absent for untuned sessions, as before
  return j;
}

base::Status FromJson(const nlohmann::json& j, DesignConfig* out) {
  if (!j.is_object()) return base::Status::Error("session.json is not a JSON object");
  try {
    DesignConfig c;
    c.task = j.value("task", c.task);
    c.llm = j.value("llm", c.llm);
    c.llm_description = j.value("llm_description", c.llm_description);
    c.llm_base_url = j.value("llm_base_url", c.llm_base_url);
    c.llm_key_env = j.value("llm_key_env", c.llm_key_env);
    c.iterations = j.value("iterations", c.iterations);
    c.samples = j.value("samples", c.samples);
    c.repairs = j.value("repairs", c.repairs);
    c.history_window = j.value("history_window", c.history_window);
    c.temperature = j.value("temperature", c.temperature);
    c.max_tokens = j.value("max_tokens", c.max_tokens);
    c.llm_seed = j.value("llm_seed", c.llm_seed);
    c.assess.steps = j.value("steps", c.assess.steps);
    c.assess.train_seed = j.value("train_seed", c.assess.train_seed);
    c.assess.threads = j.value("threads", c.assess.threads);
    c.assess.eval_trials = j.value("eval_trials", c.assess.eval_trials);
    c.assess.eval_seed = j.value("eval_seed", c.assess.eval_seed);
    c.assess.native = j.value("native", c.assess.native);
    c.train_seeds = j.value("train_seeds", c.train_seeds);
    if (c.train_seeds < 1 || c.train_seeds > 64)
      return base::Status::Error("session.json: train_seeds must be 1 to 64");
    if (j.contains("tune")) c.tune = TuneConfig::FromJson(j["tune"]);
    if (c.task.empty()) return base::Status::Error("session.json names no task");
    *out = std::move(c);
  } catch (const nlohmann::json::exception& e) {
    return base::Status::Error(std::string("session.json: ") + e.what());
  }
  return base::Status::Ok();
}

std::string RoundFolderName(int round, std::string_view kind) {
  return fmt::format("round-{:03d}-{}", round, kind);
}

int RoundNumberOf(std::string_view name) {
  constexpr std::string_view kPrefix = "round-";
  if (name.substr(0, kPrefix.size()) != kPrefix) return -1;
  name.remove_prefix(kPrefix.size());
  int n = -1;
  const auto [end, ec] = std::from_chars(name.data(), name.data() + name.size(), n);
  if (ec != std::errc() || end == name.data() || end == name.data() + name.size() || *end != '-')
    return -1;
  return n;
}

std::vector<std::string> ListRoundFolders(const std::string& session_dir) {
  std::vector<std::pair<int, std::string>> found;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(session_dir, ec)) {
    const std::string name = e.path().filename().string();
    const int n = RoundNumberOf(name);
    if (n >= 0 && e.is_directory()) found.emplace_back(n, e.path().string());
  }
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  for (auto& [n, path] : found) out.push_back(std::move(path));
  return out;
}

nlohmann::json ToJson(const llm::ChatRequest& request) {
  nlohmann::json messages = nlohmann::json::array();
  for (const llm::Message& m : request.messages)
    messages.push_back({{"role", m.role}, {"content", m.content}});
  nlohmann::json j = {{"messages", messages},
                      {"temperature", request.temperature},
                      {"max_tokens", request.max_tokens}};
  j["seed"] = request.seed ? nlohmann::json(*request.seed) : nlohmann::json(nullptr);
  return j;
}

std::vector<llm::Message> MessagesFromJson(const nlohmann::json& j) {
  std::vector<llm::Message> out;
  if (!j.is_object() || !j.contains("messages") || !j["messages"].is_array()) return out;
  for (const nlohmann::json& m : j["messages"]) {
    if (!m.is_object()) continue;
    out.push_back({m.value("role", ""), m.value("content", "")});
  }
  return out;
}

nlohmann::json ToJson(const llm::ChatResponse& r) {
  return {{"prompt_tokens", r.usage.prompt_tokens},
          {"completion_tokens", r.usage.completion_tokens},
          {"model", r.model},
          {"finish_reason", r.finish_reason},
          {"attempts", r.attempts},
          {"seconds", r.seconds}};
}

llm::ChatResponse ResponseFromJson(const nlohmann::json& j, std::string answer) {
  llm::ChatResponse r;
  r.content = std::move(answer);
  if (!j.is_object()) return r;
  r.usage.prompt_tokens = j.value("prompt_tokens", int64_t{0});
  r.usage.completion_tokens = j.value("completion_tokens", int64_t{0});
  r.model = j.value("model", "");
  r.finish_reason = j.value("finish_reason", "");
  r.attempts = j.value("attempts", 1);
  r.seconds = j.value("seconds", 0.0);
  return r;
}

base::Status WriteJson(const std::string& path, const nlohmann::json& j) {
  // Invalid UTF-8 (a path from the command line, say) is replaced, never
  // thrown on: a session file must not fail to be written over one byte.
  return base::WriteFileAtomic(
      path, j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
}

nlohmann::json ReadJson(const std::string& path) {
  base::Expected<std::string> text = base::ReadFile(path);
  if (!text) return nlohmann::json(nlohmann::json::value_t::discarded);
  return nlohmann::json::parse(*text, nullptr, false);
}

}  // namespace rewardc::design
