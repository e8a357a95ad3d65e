#include "design/prompt.h"

#include <map>

#include <fmt/format.h>

#include "compiler/builtins.h"

namespace rewardc::design {

namespace {

// "vector of 3", "scalar", "unit quaternion (4 numbers)"
std::string ShapeWords(const tasks::Observable& obs) {
  switch (obs.kind) {
    case tasks::ObsKind::kScalar:
      return obs.elem == tasks::ObsElem::kInt    ? "integer"
             : obs.elem == tasks::ObsElem::kBool ? "truth value, 0 or 1"
                                                 : "scalar";
    case tasks::ObsKind::kQuaternion:
      return "quaternion, 4 numbers";
    case tasks::ObsKind::kMatrix:
      return fmt::format("matrix of {} x {}", obs.rows, obs.cols);
    case tasks::ObsKind::kVector:
      break;
  }
  return fmt::format("vector of {}", obs.dim);
}

std::string ModuleLabel(compiler::Library library) {
  switch (library) {
    case compiler::Library::kNumpy:
      return "numpy (as np)";
    case compiler::Library::kTorch:
      return "torch";
    case compiler::Library::kMath:
      return "math";
    case compiler::Library::kMethod:
      return "methods on vectors";
    case compiler::Library::kBuiltins:
      return "Python builtins";
    case compiler::Library::kIsaacGym:
      return "Isaac Gym's quaternion helpers (quaternions in the task's order)";
  }
  return "";
}

}  // namespace

std::string SystemMessage() {
  return "You write reward functions for reinforcement learning in robotics. Answer with one "
         "Python "
         "function in a single ```python code block. It is compiled, never executed, so it must "
         "stay "
         "within the functions listed in the request.";
}

std::string SignatureLine(const tasks::TaskSpec& task) {
  std::string params;
  for (const tasks::Observable& o : task.observables)
    params += (params.empty() ? "" : ", ") + o.name;
  return "def reward_function(" + params + "):";
}

std::string BuiltinSummary() {
  // group names by module in the table's order; methods keep their receiver
  std::vector<compiler::Library> order;
  std::map<compiler::Library, std::string> lines;
  for (const compiler::Builtin& b : compiler::AllBuiltins()) {
    if (!lines.contains(b.library)) order.push_back(b.library);
    std::string& line = lines[b.library];
    const std::string name = std::string(compiler::LibraryPrefix(b.library)) + b.name;
    const bool constant = b.rule == compiler::ShapeRule::kConstant;
    line += (line.empty() ? "" : ", ") + name + (constant ? "" : "()");
  }
  std::string out;
  for (compiler::Library library : order)
    out += "- " + ModuleLabel(library) + ": " + lines[library] + "\n";
  return out;
}

std::string InitialPrompt(const tasks::TaskSpec& task) {
  const tasks::PromptParts& p = task.prompt;
  std::string s = "Please design a reward function for a reinforcement learning task.\n\n";
  s += "Environment:\n" + p.environment + "\n\n";
  s += "The task has these goals:\n";
  for (size_t i = 0; i < p.goals.size(); ++i) s += fmt::format("{}. {}\n", i + 1, p.goals[i]);
  s += "\nThe reward function can read these variables (one environment's values each):\n";
  for (size_t i = 0; i < task.observables.size(); ++i) {
    const tasks::Observable& o = task.observables[i];
    std::string extra = o.unit.empty() ? "" : ", unit " + o.unit;
    if (!o.invariant.empty()) extra += "; " + o.invariant;
    s += fmt::format("{}. {} ({}{}): {}\n", i + 1, o.name, ShapeWords(o), extra, o.meaning);
  }
  s += "\nRules for the reward function:\n";
  std::vector<std::string> rules = {
      "Use only the variables listed above; nothing else about the robot or the scene is "
      "available.",
      "Do not rely on quantities that are not given, such as desired joint angles or a reference "
      "trajectory.",
  };
  if (task.rules.positive_components)
    rules.push_back("Every reward component must be zero or positive.");
  for (const std::string& r : p.rules) rules.push_back(r);
  for (size_t i = 0; i < rules.size(); ++i) s += fmt::format("{}) {}\n", i + 1, rules[i]);
  s += "\nWrite the function with this signature (parameters you do not need may be left out):\n";
  s += "    " + SignatureLine(task) + "\n";
  s +=
      "It returns the total reward as a float, or a pair (total, {name: term}) that also names the "
      "terms of the total.\n\n";
  s += "The compiler accepts arithmetic, comparisons, if/else, `for i in range(N)` with a constant "
       "N, "
       "helper functions and these functions:\n";
  s += BuiltinSummary();
  s += "\nDesign a complete reward function for this task.\n";
  return s;
}

std::string RepairPrompt(const std::string& rendered_diagnostics) {
  return "Your reward function does not compile. The compiler reports:\n\n" + rendered_diagnostics +
         "\nFix these problems and answer with the complete corrected function in one ```python "
         "block.\n";
}

std::string FeedbackPrompt(const std::string& feedback) {
  return "We trained a policy with your reward function and evaluated it. The results:\n\n" +
         feedback;
}

std::vector<llm::Message> InitialMessages(const tasks::TaskSpec& task) {
  return {{"system", SystemMessage()}, {"user", InitialPrompt(task)}};
}

std::vector<llm::Message> RefineMessages(const tasks::TaskSpec& task,
                                         const std::vector<HistoryEntry>& history, int window) {
  std::vector<llm::Message> m = InitialMessages(task);
  const size_t shown = std::min(history.size(), static_cast<size_t>(std::max(window, 1)));
  const size_t first = history.size() - shown;
  for (size_t i = first; i < history.size(); ++i) {
    m.push_back({"assistant", "```python\n" + history[i].reward + "\n```\n"});
    std::string user;
    if (i == first && first > 0) {
      user =
          fmt::format("({} earlier round{} not shown.)\n\n", first, first == 1 ? " is" : "s are");
    }
    m.push_back({"user", user + FeedbackPrompt(history[i].feedback)});
  }
  return m;
}

std::vector<llm::Message> RepairMessages(const std::vector<llm::Message>& request,
                                         const std::string& answer,
                                         const std::string& rendered_diagnostics) {
  // The answer goes back so the model sees what it wrote; a huge one is cut
  // (an endpoint would reject it, and the diagnostics point at what matters).
  constexpr size_t kMaxEchoedAnswerBytes = 64 << 10;
  std::vector<llm::Message> m = request;
  if (answer.size() <= kMaxEchoedAnswerBytes) {
    m.push_back({"assistant", answer});
  } else {
    size_t cut = kMaxEchoedAnswerBytes;
    while (cut > 0 && (static_cast<unsigned char>(answer[cut]) & 0xC0) == 0x80) --cut;  // a whole UTF-8 character
    m.push_back({"assistant", answer.substr(0, cut) + "\n[... " + std::to_string(answer.size() - cut) +
                                  " more bytes of this answer omitted ...]\n"});
  }
  m.push_back({"user", RepairPrompt(rendered_diagnostics)});
  return m;
}

}  // namespace rewardc::design
