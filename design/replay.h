// A ChatClient that answers from a recorded session (`--llm replay:DIR`).
//
// Consumes: a session folder (design/session.h layout); only each round's
// answer.txt is required, prompt.json and usage.json are used when present.
// Produces: the recorded answers, deterministically, with their recorded
// token usage. No network is involved.
//
// Which answer a request gets: the first recorded round, at or after the
// cursor, whose prompt.json has the same messages and seed as the request;
// when none matches, the round at the cursor (the recording's order). The
// cursor then moves past the round used. Matching keeps a resumed session in
// step (its earlier answers come from its own folder, so the replay is asked
// only from a later round on); the fallback replays hand-written sessions
// that carry answers only.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "base/status.h"
#include "llm/chat.h"

namespace rewardc::design {

class ReplayClient : public llm::ChatClient {
 public:
  struct Recorded {
    std::string folder;                  // the round folder it came from
    std::vector<llm::Message> messages;  // empty when prompt.json is absent
    bool has_seed = false;
    int64_t seed = 0;
    llm::ChatResponse response;
  };

  // Reads every round of the session; an error when the folder has no
  // readable rounds.
  static base::Expected<std::unique_ptr<ReplayClient>> Open(const std::string& session_dir);

  llm::ChatResult Complete(const llm::ChatRequest& request) override;
  std::string Describe() const override;

  int calls() const { return calls_; }
  int recorded() const { return static_cast<int>(rounds_.size()); }

 private:
  std::string dir_;
  std::vector<Recorded> rounds_;
  size_t cursor_ = 0;
  int calls_ = 0;
};

}  // namespace rewardc::design
