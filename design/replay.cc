#include "design/replay.h"

#include <filesystem>

#include "base/files.h"
#include "design/session.h"

namespace rewardc::design {

namespace fs = std::filesystem;

base::Expected<std::unique_ptr<ReplayClient>> ReplayClient::Open(const std::string& session_dir) {
  std::error_code ec;
  if (!fs::is_directory(session_dir, ec)) {
    return base::Unexpected("replay: `" + session_dir + "` is not a folder");
  }
  auto client = std::unique_ptr<ReplayClient>(new ReplayClient());
  client->dir_ = session_dir;
  for (const std::string& folder : ListRoundFolders(session_dir)) {
    base::Expected<std::string> answer = base::ReadFile((fs::path(folder) / "answer.txt").string());
    if (!answer) continue;  // a round whose request was never answered
    Recorded r;
    r.folder = folder;
    const nlohmann::json prompt = ReadJson((fs::path(folder) / "prompt.json").string());
    if (!prompt.is_discarded()) {
      r.messages = MessagesFromJson(prompt);
      if (prompt.contains("seed") && prompt["seed"].is_number_integer()) {
        r.has_seed = true;
        r.seed = prompt["seed"].get<int64_t>();
      }
    }
    r.response =
        ResponseFromJson(ReadJson((fs::path(folder) / "usage.json").string()), std::move(*answer));
    r.response.seconds = 0;  // replaying takes no time
    client->rounds_.push_back(std::move(r));
  }
  if (client->rounds_.empty()) {
    return base::Unexpected("replay: `" + session_dir +
                            "` holds no answered rounds (round-NNN-*/answer.txt)");
  }
  return client;
}

namespace {

bool SameMessages(const std::vector<llm::Message>& a, const std::vector<llm::Message>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].role != b[i].role || a[i].content != b[i].content) return false;
  }
  return true;
}

}  // namespace

llm::ChatResult ReplayClient::Complete(const llm::ChatRequest& request) {
  ++calls_;
  size_t pick = rounds_.size();
  for (size_t i = cursor_; i < rounds_.size(); ++i) {
    const Recorded& r = rounds_[i];
    const bool seed_matches = !r.has_seed || !request.seed || r.seed == *request.seed;
    if (seed_matches && SameMessages(r.messages, request.messages)) {
      pick = i;
      break;
    }
  }
  // no exact match (the prompt embeds feedback that may differ, e.g. after the
  // PPO settings changed): the round recorded with the same seed, which the
  // loop derives from the round number, so a resumed session asks for it too
  if (pick == rounds_.size() && request.seed) {
    for (size_t i = 0; i < rounds_.size(); ++i) {
      if (rounds_[i].has_seed && rounds_[i].seed == *request.seed) {
        pick = i;
        break;
      }
    }
  }
  if (pick == rounds_.size()) pick = cursor_;
  if (pick >= rounds_.size()) {
    llm::ChatError e;
    e.kind = llm::ChatError::Kind::kConfig;
    e.message = "replay: the recorded session `" + dir_ + "` has no answer left (" +
                std::to_string(rounds_.size()) + " recorded)";
    return base::Unexpected(std::move(e));
  }
  cursor_ = pick + 1;
  llm::ChatResponse response = rounds_[pick].response;
  if (response.model.empty()) response.model = "replay";
  return response;
}

std::string ReplayClient::Describe() const {
  return "replay:" + dir_ + " (" + std::to_string(rounds_.size()) + " recorded answers)";
}

}  // namespace rewardc::design
