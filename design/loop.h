// The self-refinement loop (Song et al. 2023, Sec. III): ask the model for a
// reward, compile it, train and evaluate, feed the results back, repeat.
//
// Consumes: a task, a ChatClient, a DesignConfig, an env factory and a
// session folder. Produces: every round's artefacts in the folder
// (design/session.h), result.json, report.html (report/report.h; rewritten
// after every round), and a DesignResult with the best reward.
//
// The order of work, top to bottom:
//   iteration 0 asks with the zero-shot prompt, iteration i >= 1 with the
//   feedback of the rounds before it; each iteration asks `samples` times
//   (one request each, one after another)
//   for each answer: extract and compile it (the model's text is compiled,
//   never executed); with errors, ask for a repair, at most `repairs` times
//   per candidate; these repair rounds do not count as iterations; an answer
//   without code is a failed attempt like any other compile error
//   once every candidate of the iteration has compiled (or run out of
//   repairs), the compiled rewards are trained with PPO (the task's [ppo]
//   settings) and their policies evaluated over eval_trials seeded trials,
//   as work items (design/work.h, dist/dist.h): under `mpirun -n P` on P
//   ranks at once, otherwise one after another here; each result's files
//   are written as it arrives. A work item that fails (bad settings, a
//   training that fails) is that candidate's error ("training failed: ..."),
//   not evaluated; the iteration goes on. Every candidate trains with the
//   same seed (train_seed), whichever rank runs it
//   with config.tune.enabled (`--tune`), the reward is then tuned (design/
//   tune_round.h); the feedback says which constants the tuner changed and
//   what that did on held-out seeds; the round is still scored by the model's
//   own reward, the tuned one is recorded beside it (tuned.py, tune.json)
//   the best candidate of the iteration (success rate, then mean robustness)
//   goes into the history the next request shows
//   with train_seeds S > 1 (`--train-seeds S`), each candidate trains S
//   times (seeds train_seed .. train_seed + S - 1, all work items at once);
//   it is ranked by its mean success over the seeds (then mean robustness),
//   its worst seed is shown beside it (round.json, result.json, the table,
//   the feedback), a seed whose training fails counts as 0 %, and it is
//   `good` only when every seed's evaluation is; with --tune, the tuner's
//   points are scored over the same S seeds
//   stop once a reward is `good` (success >= 95 %) or after `iterations`
//   refinement iterations; the best reward over all rounds is the result.
//
// Resuming: the loop always starts from the beginning and takes every step
// whose result is already on disk from there (see session.h), so a resumed
// session repeats no answered request and no finished training (under
// mpirun or not: a killed job reruns only the items that were in flight). Since every
// step is deterministic given its inputs, the rounds come out the same.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "design/assess.h"
#include "design/session.h"
#include "llm/chat.h"
#include "tasks/task_spec.h"

namespace rewardc::design {

// One request to the model and what became of its answer.
struct RoundRecord {
  int round = 0;       // 1-based, in the order of the requests
  int iteration = 0;   // 0 = initial design, then refinements
  int candidate = 0;   // 0 .. samples - 1
  std::string kind;    // "initial" | "repair" | "refine"
  std::string folder;  // its folder in the session
  int errors = 0;      // compiler errors (0 when it compiled)
  int warnings = 0;
  std::string message;  // one line: what happened ("no code block in the answer", ...)
  bool compiled = false;
  bool evaluated = false;
  double success_rate = 0.0;        // when evaluated; with train_seeds > 1 the mean over seeds
  int train_seeds = 1;              // trainings it was judged by
  double worst_success_rate = 0.0;  // with train_seeds > 1: the worst seed's
  std::vector<double> seed_success_rates;  // with train_seeds > 1: each seed's (a failed one: 0)
  double robustness = 0.0;                 // MeanRobustness, when evaluated
  std::string verdict;                     // "good" | "bad" when evaluated
  std::string reward;                      // the extracted code
  int reward_first_line = 1;               // the answer's line that is the code's line 1
  llm::Usage usage;                        // tokens of this request
  bool reused_answer = false;              // the answer came from the session folder
  bool reused_training = false;            // the training came from the session folder
  double llm_seconds = 0.0, compile_seconds = 0.0, train_seconds = 0.0, eval_seconds = 0.0;

  nlohmann::json ToJson() const;
};

struct DesignResult {
  std::string error;        // set when the loop could not go on (model or I/O failure)
  std::string stop_reason;  // "good" | "max_iterations" | "error"
  std::vector<RoundRecord> rounds;
  int best = -1;             // index into rounds of the best evaluated reward, -1 if none
  llm::Usage tokens;         // over every round, recorded ones included
  int llm_calls = 0;         // requests actually sent in this run
  int trainings = 0;         // trainings actually run in this run
  nlohmann::json best_eval;  // eval.json of the best round (null if none)
  std::string ranked_by;     // which figure ranks the candidates (result.json says so)

  bool ok() const { return error.empty(); }
  const RoundRecord* best_round() const { return best >= 0 ? &rounds[best] : nullptr; }
  // {"task", "best_round", "best_success_rate", "best_reward", "stop_reason",
  //  "error", "rounds": [...], "tokens": {...}, ...}
  nlohmann::json ToJson(const std::string& task) const;
  // One line per round, for a terminal.
  std::string Table() const;
};

// Progress lines ("round 2 (repair): compiled, training ..."); may be empty.
using LogFn = std::function<void(const std::string& line)>;

// Runs (or resumes) the loop in session_dir, which must exist. Writes
// session.json when it is absent. The client is asked only for rounds whose
// answer.txt is missing.
DesignResult RunDesign(const tasks::TaskSpec& task, llm::ChatClient& client,
                       const DesignConfig& config, const EnvFactory& make_env,
                       const std::string& session_dir, const LogFn& log = {});

// The reward code of an answer: the extracted block, blank lines trimmed;
// the answer itself when the compiler finds no block. *first_line (when not
// null) is set to the answer's line (1-based) that became the code's first.
std::string ExtractedCode(const std::string& code_mask, int* first_line = nullptr);

}  // namespace rewardc::design
