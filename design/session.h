// A design session on disk: its configuration, and one folder per round.
//
// Consumes: the loop's settings and each round's artefacts. Produces: files,
// every one written atomically (base/files.h), so a crash loses at most
// the step in flight and `--resume` can continue from what is there.
//
// Layout of a session folder DIR:
//   session.json             the configuration (never an API key or other secret)
//   result.json              the summary so far; rewritten after every round
//   report.html              every round's reward, feedback and plots (report/report.h),
//                            rewritten after every round
//   round-NNN-<kind>/        one per request to the model; kind is initial | repair | refine
//     prompt.json            the request: messages, temperature, max_tokens, seed
//     answer.txt             the model's raw answer
//     usage.json             tokens, model, finish reason, attempts, seconds
//     reward.py              the code extracted from the answer
//     diagnostics.json       the compiler's diagnostics (compiler/render.h JSON)
//     params.json            the reward's tunable constants (when it compiled)
//     summary.json, curve.csv, policy.bin   the training run
//     eval.json, feedback.txt               the evaluation and the text the model is shown
//     trials.json            every trial's outcome and a few trials' traces (for the report)
//     tuned.py, tune.json, history.csv      with --tune: the tuned reward, the tuning
//                            summary and every evaluation (design/tune_round.h)
//     seed-<S>/              with --train-seeds: training seed S's summary.json, curve.csv,
//                            policy.bin, eval.json, trials.json, feedback.txt (the round
//                            folder's own files are the first seed's)
//     seeds.json             with --train-seeds: every seed's success, the mean and the worst
//     timings.json           seconds per step of this round
//     round.json             the round's outcome (written last)
// What counts as done, for resuming: a round's answer when answer.txt exists,
// its training when summary.json and policy.bin exist, its evaluation when
// eval.json and feedback.txt exist.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/status.h"
#include "design/assess.h"
#include "design/tune_round.h"
#include "llm/chat.h"

namespace rewardc::design {

// Everything that decides what a session does; stored in session.json.
struct DesignConfig {
  std::string task;             // task id or path
  std::string llm;              // how the model was chosen: "replay:DIR", "openai:MODEL", ...
  std::string llm_description;  // ChatClient::Describe() (no secrets)
  std::string llm_base_url;     // endpoint for HTTP clients ("" = the provider's default)
  std::string llm_key_env;      // the NAME of the variable holding the API key, never its value
  int iterations = 5;           // refinement iterations after the initial design
  int samples = 1;              // candidate rewards per iteration (one request each)
  int repairs = 3;              // repair requests per candidate, counted apart from iterations
  int history_window = 3;       // earlier rounds shown in a refinement request
  double temperature = 0.7;     // sampling temperature of every request
  int max_tokens = 2048;        // answer length limit of every request
  uint64_t llm_seed = 1;        // request r is sent with seed llm_seed + r (where supported)
  AssessOptions assess;         // training and evaluation
  // training seeds per candidate: seed k (0-based) trains with
  // assess.train_seed + k; a candidate is ranked by its mean success over
  // them and shown its worst (design/loop.h); 1..64
  int train_seeds = 1;
  TuneConfig tune;  // `--tune`: tune each round's reward before its feedback is written
};

nlohmann::json ToJson(const DesignConfig& config);
// Reads what ToJson wrote into *out (missing keys keep their defaults); *out
// is left as it was on an error.
base::Status FromJson(const nlohmann::json& j, DesignConfig* out);

// "round-003-repair"
std::string RoundFolderName(int round, std::string_view kind);
// The round number of a folder name ("round-003-repair" -> 3), or -1.
int RoundNumberOf(std::string_view folder_name);
// The round folders of a session, sorted by round number.
std::vector<std::string> ListRoundFolders(const std::string& session_dir);

// {"messages": [{"role", "content"}], "temperature", "max_tokens", "seed"}
nlohmann::json ToJson(const llm::ChatRequest& request);
std::vector<llm::Message> MessagesFromJson(const nlohmann::json& j);

// {"prompt_tokens", "completion_tokens", "model", "finish_reason", "attempts", "seconds"}
nlohmann::json ToJson(const llm::ChatResponse& response);
// The response recorded by ToJson, with content set to answer.
llm::ChatResponse ResponseFromJson(const nlohmann::json& j, std::string answer);

// Writes j (pretty, with a final newline) atomically.
base::Status WriteJson(const std::string& path, const nlohmann::json& j);
// Reads a JSON file; a discarded value when it is missing or malformed.
nlohmann::json ReadJson(const std::string& path);

}  // namespace rewardc::design
