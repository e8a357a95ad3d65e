#include "design/work.h"

#include <chrono>
#include <exception>

#include "compiler/compile.h"
#include "compiler/render.h"
#include "eval/report.h"
#include "rl/policy_file.h"
#include "runtime/native.h"
#include "tasks/task_spec.h"

namespace rewardc::design {
namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

nlohmann::json ToJson(const AssessItem& item) {
  const AssessOptions& o = item.options;
  return {
      {"kind", "assess"},
      {"task", item.task},
      {"reward_name", item.reward_name},
      {"reward", item.reward},
      {"evaluate", item.evaluate},
      {"steps", o.steps},
      {"train_seed", o.train_seed},
      {"threads", o.threads},
      {"ppo_set", o.ppo_set},
      {"eval_trials", o.eval_trials},
      {"eval_seed", o.eval_seed},
      {"native", o.native},
      {"trace_trials", o.trace_trials},
      {"quick", {{"trials", o.quick.trials}, {"every", o.quick.every}, {"seed", o.quick.seed}}}};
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
    AssessOptions& o = item.options;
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
    if (o.threads < 1 || o.threads > 64) return base::Unexpected("threads must be 1 to 64");
    return item;
  } catch (const std::exception& e) {
    return base::Unexpected(std::string("malformed work item: ") + e.what());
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
  out.train_seconds = SecondsSince(start);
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
  out.eval_seconds = SecondsSince(start);
  out.evaluated = true;
  out.eval = eval::ToJson(*report);
  out.trials = eval::TrialsToJson(*report);
  out.feedback = eval::RenderFeedback(*report, task, &training->summary);
  return out;
}

base::Expected<nlohmann::json> RunWorkItem(const nlohmann::json& item, const tasks::TaskSpec* task,
                                           const EnvFactory& make_env) {
  base::Expected<AssessItem> decoded = AssessItemFromJson(item);
  if (!decoded) return base::Unexpected(decoded.error());
  base::Expected<AssessOutput> output = RunAssess(*decoded, task, make_env);
  if (!output) return base::Unexpected(output.error());
  return ToJson(*output);
}

}  // namespace rewardc::design
