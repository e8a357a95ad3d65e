// The messages the design loop sends to the language model.
//
// Consumes: a TaskSpec (its four prompt parts and observables), the builtin
// table, rendered diagnostics and feedback texts. Produces: chat messages.
//
// Three kinds of request, as in the paper's method:
//   initial  zero-shot: the environment, the numbered goals, the observables
//            (name, type, meaning, unit), the rules (common ones and the
//            task's), the signature to write and the functions the compiler
//            accepts; no example reward.
//   repair   the answer did not compile: the compiler's diagnostics, exactly
//            as `rewardc check` prints them, and a request to fix them.
//   refine   the reward compiled and was trained and evaluated: the feedback
//            text (eval/report.h) after a window of earlier rounds, each one
//            the reward code the model wrote and the feedback it received.
// The wording is this project's own; the structure follows the paper.
#pragma once

#include <string>
#include <vector>

#include "llm/chat.h"
#include "tasks/task_spec.h"

namespace rewardc::design {

// One evaluated round, as the refinement prompt shows it.
struct HistoryEntry {
  int iteration = 0;     // 0 for the initial design, then 1, 2, ...
  std::string reward;    // the reward code (extracted, not the whole answer)
  std::string feedback;  // eval::RenderFeedback text for that reward
};

// The short system message.
std::string SystemMessage();

// `def reward_function(copter_pos, ...):` with every observable in task order.
std::string SignatureLine(const tasks::TaskSpec& task);

// The callable functions, grouped by module, one compact line per group.
std::string BuiltinSummary();

// The zero-shot task prompt (the user message of the first request).
std::string InitialPrompt(const tasks::TaskSpec& task);

// The user message after an answer that did not compile.
std::string RepairPrompt(const std::string& rendered_diagnostics);

// The user message carrying one round's feedback.
std::string FeedbackPrompt(const std::string& feedback);

// Messages of the first request: system + initial prompt.
std::vector<llm::Message> InitialMessages(const tasks::TaskSpec& task);

// Messages of a refinement request: system, initial prompt, then for each of
// the last `window` entries of history the reward (as the assistant's turn)
// and its feedback (as the user's turn). Older rounds are left out; a note in
// the first shown feedback says how many. history must not be empty.
std::vector<llm::Message> RefineMessages(const tasks::TaskSpec& task,
                                         const std::vector<HistoryEntry>& history, int window);

// Messages of a repair request: the request that produced the broken answer,
// the broken answer (assistant), and the repair prompt.
std::vector<llm::Message> RepairMessages(const std::vector<llm::Message>& request,
                                         const std::string& answer,
                                         const std::string& rendered_diagnostics);

}  // namespace rewardc::design
