#include "design/work.h"

#include <chrono>
#include <exception>
#include <memory>
#include <mutex>

#include "base/clock.h"
#include "compiler/compile.h"
#include "compiler/render.h"
#include "design/tune_round.h"
#include "eval/report.h"
#include "rl/policy_file.h"
#include "runtime/native.h"
#include "tasks/task_spec.h"

namespace rewardc::design {
namespace {

// The settings both kinds of item carry, as fields of the item's object.
void AddOptions(const AssessOptions& o, nlohmann::json* j) {
  (*j)["steps"] = o.steps;
  (*j)["train_seed"] = o.train_seed;
  (*j)["threads"] = o.threads;
  (*j)["ppo_set"] = o.ppo_set;
  (*j)["eval_trials"] = o.eval_trials;
  (*j)["eval_seed"] = o.eval_seed;
  (*j)["native"] = o.native;
  (*j)["trace_trials"] = o.trace_trials;
  (*j)["quick"] = {{"trials", o.quick.trials}, {"every", o.quick.every}, {"seed", o.quick.seed}};
}

// Throws (nlohmann::json) on a missing or mistyped field.
AssessOptions ReadOptions(const nlohmann::json& j) {
  AssessOptions o;
  o.steps = j.at("steps").get<int64_t>();
  o.train_seed = j.at("train_seed").get<uint64_t>();
  o.threads = j.at("threads").get<int>();
  o.ppo_set = j.at("ppo_set").get<std::vector<std::string>>();
  o.eval_trials = j.at("eval_trials").get<int>();
  o.eval_seed = j.at("eval_seed").get<uint64_t>();
  o.native = j.at("native").get<bool>();
  o.trace_trials = j.at("trace_trials").get<int>();
  const nlohmann::json& q = j.at("quick");
  o.quick.trials = q.at("trials").get<int>();
  o.quick.every = q.at("every").get<int>();
  o.quick.seed = q.at("seed").get<uint64_t>();
  return o;
}

}  // namespace

nlohmann::json ToJson(const AssessItem& item) {
  nlohmann::json j = {{"kind", "assess"},
                      {"task", item.task},
                      {"reward_name", item.reward_name},
                      {"reward", item.reward},
                      {"evaluate", item.evaluate}};
  AddOptions(item.options, &j);
  return j;
}

base::Expected<AssessItem> AssessItemFromJson(const nlohmann::json& j) {
  try {
    if (!j.is_object() || j.value("kind", "") != "assess") {
      return base::Unexpected("not an assessment work item");
    }
    AssessItem item;
    item.task = j.at("task").get<std::string>();
    item.reward_name = j.at("reward_name").get<std::string>();
    item.reward = j.at("reward").get<std::string>();
    item.evaluate = j.at("evaluate").get<bool>();
    item.options = ReadOptions(j);
    if (item.options.threads < 1 || item.options.threads > 64)
      return base::Unexpected("threads must be 1 to 64");
    return item;
  } catch (const std::exception& e) {
    return base::Unexpected(std::string("malformed work item: ") + e.what());
  }
}

nlohmann::json ToJson(const TunePointItem& item) {
  nlohmann::json j = {
      {"kind", "tune_point"},  {"task", item.task},     {"reward_name", item.reward_name},
      {"reward", item.reward}, {"params", item.params}, {"values", item.values}};
  if (!item.constants.empty()) j["constants"] = item.constants;
  AddOptions(item.options, &j);
  return j;
}

base::Expected<TunePointItem> TunePointItemFromJson(const nlohmann::json& j) {
  try {
    if (!j.is_object() || j.value("kind", "") != "tune_point") {
      return base::Unexpected("not a tuner work item");
    }
    TunePointItem item;
    item.task = j.at("task").get<std::string>();
    item.reward_name = j.at("reward_name").get<std::string>();
    item.reward = j.at("reward").get<std::string>();
    item.constants = j.value("constants", std::string());
    item.params = j.at("params").get<std::vector<int>>();
    item.values = j.at("values").get<std::vector<double>>();
    item.options = ReadOptions(j);
    if (item.params.size() != item.values.size())
      return base::Unexpected("a tuner work item needs one value per parameter");
    if (item.options.threads < 1 || item.options.threads > 64)
      return base::Unexpected("threads must be 1 to 64");
    return item;
  } catch (const std::exception& e) {
    return base::Unexpected(std::string("malformed work item: ") + e.what());
  }
}

nlohmann::json ToJson(const tuner::Outcome& o) {
  return {{"ok", o.ok},
          {"error", o.error},
          {"success_rate", o.success_rate},
          {"robustness", o.robustness},
          {"steps", o.steps},
          {"seconds", o.seconds}};
}

base::Expected<tuner::Outcome> OutcomeFromJson(const nlohmann::json& j) {
  try {
    tuner::Outcome o;
    o.ok = j.at("ok").get<bool>();
    o.error = j.at("error").get<std::string>();
    o.success_rate = j.at("success_rate").get<double>();
    o.robustness = j.at("robustness").get<double>();
    o.steps = j.at("steps").get<int64_t>();
    o.seconds = j.at("seconds").get<double>();
    return o;
  } catch (const std::exception& e) {
    return base::Unexpected(std::string("malformed tuner result: ") + e.what());
  }
}

nlohmann::json ToJson(const AssessOutput& output) {
  nlohmann::json quick = nlohmann::json::array();
  for (const rl::QuickEval& q : output.quick_evals) {
    quick.push_back({{"step", q.step},
                     {"trials", q.trials},
                     {"success_rate", q.success_rate},
                     {"mean_episode_steps", q.mean_episode_steps}});
  }
  nlohmann::json j = {{"summary", output.summary},
                      {"planned_steps", output.planned_steps},
                      {"curve_csv", output.curve_csv},
                      {"quick_evals", quick},
                      {"policy", nlohmann::json::binary(output.policy)},
                      {"train_seconds", output.train_seconds},
                      {"evaluated", output.evaluated}};
  if (output.evaluated) {
    j["eval"] = output.eval;
    j["trials"] = output.trials;
    j["feedback"] = output.feedback;
    j["eval_seconds"] = output.eval_seconds;
  }
  return j;
}

base::Expected<AssessOutput> AssessOutputFromJson(const nlohmann::json& j) {
  try {
    AssessOutput out;
    out.summary = j.at("summary");
    out.planned_steps = j.at("planned_steps").get<int64_t>();
    out.curve_csv = j.at("curve_csv").get<std::string>();
    for (const nlohmann::json& q : j.at("quick_evals")) {
      out.quick_evals.push_back({.step = q.at("step").get<int64_t>(),
                                 .trials = q.at("trials").get<int>(),
                                 .success_rate = q.at("success_rate").get<double>(),
                                 .mean_episode_steps = q.at("mean_episode_steps").get<double>()});
    }
    out.policy = j.at("policy").get_binary();
    out.train_seconds = j.at("train_seconds").get<double>();
    out.evaluated = j.at("evaluated").get<bool>();
    if (out.evaluated) {
      out.eval = j.at("eval");
      out.trials = j.at("trials");
      out.feedback = j.at("feedback").get<std::string>();
      out.eval_seconds = j.at("eval_seconds").get<double>();
    }
    return out;
  } catch (const std::exception& e) {
    return base::Unexpected(std::string("malformed work item result: ") + e.what());
  }
}

base::Expected<AssessOutput> RunAssess(const AssessItem& item, const tasks::TaskSpec* given,
                                       const EnvFactory& make_env) {
  tasks::LoadResult loaded;
  if (given == nullptr) {
    loaded = tasks::LoadTask(item.task);
    if (!loaded.spec) {
      std::string message = "task `" + item.task + "` does not load";
      for (const tasks::TaskError& e : loaded.errors) message += "\n" + tasks::ToString(e);
      return base::Unexpected(message);
    }
  }
  const tasks::TaskSpec& task = given != nullptr ? *given : *loaded.spec;
  compiler::Compiled compiled = compiler::Compile(item.reward_name, item.reward, task);
  if (!compiled.program) {
    return base::Unexpected(
        "the reward does not compile:\n" +
        compiler::RenderText(*compiled.front_end.source, compiled.front_end.sink.diagnostics()));
  }
  if (item.options.native) {
    // no kernel is only slower: the interpreter gives the same results
    (void)runtime::AttachNative(*compiled.program);
  }
  AssessOutput out;
  auto start = std::chrono::steady_clock::now();
  base::Expected<Training> training = TrainReward(task, *compiled.program, item.options, make_env);
  if (!training) return base::Unexpected(training.error());
  out.train_seconds = base::SecondsSince(start);
  out.summary = training->summary.ToJson();
  out.planned_steps = training->planned_steps;
  out.curve_csv = std::move(training->curve_csv);
  out.quick_evals = std::move(training->quick_evals);
  out.policy = rl::SerializePolicy(training->policy);
  if (!item.evaluate) return out;
  start = std::chrono::steady_clock::now();
  base::Expected<eval::EvalReport> report =
      EvaluatePolicy(task, training->policy, item.options, make_env);
  if (!report) return base::Unexpected(report.error());
  out.eval_seconds = base::SecondsSince(start);
  out.evaluated = true;
  out.eval = eval::ToJson(*report);
  out.trials = eval::TrialsToJson(*report);
  out.feedback = eval::RenderFeedback(*report, task, &training->summary);
  return out;
}

namespace {

// A worker's compiled reward for tuner items: the tuner sends the same
// reward many times, and compiling it (natively, with --native) each time
// would cost more than a short training.
struct CompiledReward {
  std::string task, constants, name, text;
  bool native = false;
  tasks::LoadResult loaded;
  compiler::Compiled compiled;
};

base::Expected<nlohmann::json> RunTunePoint(const TunePointItem& item, const tasks::TaskSpec* given,
                                            const EnvFactory& make_env) {
  static std::mutex mutex;
  static std::unique_ptr<CompiledReward> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  if (cache == nullptr || cache->task != item.task || cache->constants != item.constants ||
      cache->name != item.reward_name || cache->text != item.reward ||
      cache->native != item.options.native) {
    auto c = std::make_unique<CompiledReward>();
    c->task = item.task;
    c->constants = item.constants;
    c->name = item.reward_name;
    c->text = item.reward;
    c->native = item.options.native;
    if (given == nullptr) {
      c->loaded = tasks::LoadTask(item.task);
      if (!c->loaded.spec) return base::Unexpected("task `" + item.task + "` does not load");
      // the caller's task had the overlay applied (a given task has it already)
      if (!item.constants.empty()) {
        const std::vector<tasks::TaskError> errors =
            tasks::ApplyConstantOverlay(item.constants, "<constants overlay>", &*c->loaded.spec);
        if (!errors.empty())
          return base::Unexpected("the work item's constants overlay does not apply: " +
                                  tasks::ToString(errors.front()));
      }
    }
    const tasks::TaskSpec& task = given != nullptr ? *given : *c->loaded.spec;
    c->compiled = compiler::Compile(item.reward_name, item.reward, task);
    if (!c->compiled.program) return base::Unexpected(std::string("the reward does not compile"));
    if (item.options.native) (void)runtime::AttachNative(*c->compiled.program);
    cache = std::move(c);
  }
  const tasks::TaskSpec& task = given != nullptr ? *given : *cache->loaded.spec;
  runtime::Program& program = *cache->compiled.program;
  for (int index : item.params) {
    if (index < 0 || static_cast<size_t>(index) >= program.params.size())
      return base::Unexpected("a tuner work item names a parameter the reward does not have");
  }
  return ToJson(EvaluateTunePoint(task, program, item.params, item.values, item.options, make_env));
}

}  // namespace

base::Expected<nlohmann::json> RunWorkItem(const nlohmann::json& item, const tasks::TaskSpec* task,
                                           const EnvFactory& make_env) {
  if (item.is_object() && item.value("kind", "") == "tune_point") {
    base::Expected<TunePointItem> decoded = TunePointItemFromJson(item);
    if (!decoded) return base::Unexpected(decoded.error());
    return RunTunePoint(*decoded, task, make_env);
  }
  base::Expected<AssessItem> decoded = AssessItemFromJson(item);
  if (!decoded) return base::Unexpected(decoded.error());
  base::Expected<AssessOutput> output = RunAssess(*decoded, task, make_env);
  if (!output) return base::Unexpected(output.error());
  return ToJson(*output);
}

}  // namespace rewardc::design
