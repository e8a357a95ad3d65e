// `rewardc eval --task T --policy P`: run a policy for n trials and report
// success per STL goal, robustness, metrics, and the feedback text the LLM
// would receive.
#include <filesystem>
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

#include "base/files.h"
#include "cli/commands.h"
#include "cli/io.h"
#include "design/assess.h"
#include "eval/evaluate.h"
#include "eval/report.h"
#include "report/report.h"
#include "rl/train_report.h"
#include "sim/task_env.h"
#include "tasks/task_spec.h"

namespace rewardc::cli {
namespace {

struct EvalArgs {
  std::string task;
  std::string policy;
  std::string summary;
  std::string format = "text";
  int trials = 100;
  uint64_t seed = 0;
  int threads = 2;
  std::string out;  // folder for eval.json, trials.json, feedback.txt, report.html
  int traces = 6;   // trials whose traces trials.json keeps (with --out)
};

int RunEval(const EvalArgs& a) {
  tasks::LoadResult r = tasks::LoadTask(a.task);
  if (!r.spec) {
    for (const tasks::TaskError& e : r.errors) std::cerr << tasks::ToString(e) << "\n";
    return kExitUsage;
  }
  const tasks::TaskSpec& task = *r.spec;
  if (a.trials < 1) {
    std::cerr << "rewardc: --trials must be at least 1\n";
    return kExitUsage;
  }
  base::Expected<std::unique_ptr<sim::VecEnv>> made =
      sim::MakeTaskEnv(task, std::min(a.trials, 100), a.threads);
  if (!made) {
    std::cerr << "rewardc: " << made.error() << "\n";
    return kExitUsage;
  }
  sim::VecEnv& env = **made;
  const base::Expected<design::EvalSpec> spec = design::CompileEvalSpec(task, env.layout());
  if (!spec) {
    std::cerr << "rewardc: " << spec.error() << "\n";
    return kExitUsage;
  }
  const base::Expected<eval::PolicyFn> policy = eval::ResolvePolicy(a.policy, env);
  if (!policy) {
    std::cerr << "rewardc: " << policy.error() << "\n";
    return kExitUsage;
  }
  // the training summary: given, or the summary.json beside the policy file
  std::optional<rl::TrainSummary> summary;
  std::string summary_path = a.summary;
  if (summary_path.empty() && a.policy.rfind("scripted:", 0) != 0) {
    const auto beside = std::filesystem::path(a.policy).parent_path() / "summary.json";
    if (std::filesystem::exists(beside)) summary_path = beside.string();
  }
  if (!summary_path.empty()) {
    base::Expected<std::string> text = ReadInput(summary_path);
    if (!text) {
      std::cerr << "rewardc: " << text.error() << "\n";
      return kExitUsage;
    }
    nlohmann::json j = nlohmann::json::parse(*text, nullptr, false);
    base::Expected<rl::TrainSummary> s =
        j.is_discarded() ? base::Unexpected("not valid JSON") : rl::TrainSummary::FromJson(j);
    if (!s) {
      std::cerr << "rewardc: " << summary_path << ": " << s.error() << "\n";
      return kExitUsage;
    }
    summary = std::move(s).value();
  }

  eval::EvalOptions options;
  options.task = task.id;
  options.trials = a.trials;
  options.seed = a.seed;
  if (!a.out.empty()) {
    options.keep_traces = a.traces;
    options.trace_observables = design::TraceObservables(task);
  }
  const base::Expected<eval::EvalReport> evaluated =
      eval::Evaluate(env, *policy, spec->goals, spec->metrics, options);
  if (!evaluated) {
    std::cerr << "rewardc: evaluation failed: " << evaluated.error() << "\n";
    return kExitUsage;
  }
  const eval::EvalReport& report = *evaluated;
  nlohmann::json j = eval::ToJson(report);
  if (summary) j["training"] = summary->ToJson();
  const std::string feedback = eval::RenderFeedback(report, task, summary ? &*summary : nullptr);
  if (a.format == "json") {
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << feedback;
  }
  if (!a.out.empty()) {
    // the files of an evaluation, and the folder's report
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(a.out, ec);
    if (ec) {
      std::cerr << "rewardc: cannot create `" << a.out << "`: " << ec.message() << "\n";
      return kExitUsage;
    }
    j["policy"] = a.policy;
    // (the policy's path need not be UTF-8: replaced, never thrown on)
    constexpr auto kReplace = nlohmann::json::error_handler_t::replace;
    base::Status written = base::WriteFileAtomic((fs::path(a.out) / "eval.json").string(),
                                                 j.dump(2, ' ', false, kReplace) + "\n");
    if (written.ok()) {
      written =
          base::WriteFileAtomic((fs::path(a.out) / "trials.json").string(),
                                eval::TrialsToJson(report).dump(-1, ' ', false, kReplace) + "\n");
    }
    if (written.ok())
      written = base::WriteFileAtomic((fs::path(a.out) / "feedback.txt").string(), feedback);
    if (!written.ok()) {
      std::cerr << "rewardc: " << written.message() << "\n";
      return kExitUsage;
    }
    if (const base::Status report_written = report::WriteReport(a.out); !report_written) {
      std::cerr << "rewardc: warning: no report.html: " << report_written.message() << "\n";
    } else {
      std::cerr << "wrote " << (fs::path(a.out) / "eval.json").string()
                << ", trials.json, feedback.txt, report.html\n";
    }
  }
  return kExitOk;
}

}  // namespace

void AddEval(CLI::App& app, Runner* run) {
  auto a = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "evaluate a policy on a task: STL success, robustness, metrics, feedback");
  cmd->add_option("--task,-t", a->task, "task id or path to a task .toml")->required();
  cmd->add_option("--policy,-p", a->policy,
                  "a policy file (rewardc train), or scripted:hover / scripted:zero")
      ->required();
  cmd->add_option("--trials,-n", a->trials, "trials from random initial states");
  cmd->add_option("--seed,-s", a->seed, "seed of the initial states");
  cmd->add_option("--threads", a->threads, "threads stepping the simulation")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--summary", a->summary,
                  "training summary JSON to include (default: summary.json beside the policy)");
  cmd->add_option("--format,-f", a->format, "output format")
      ->check(CLI::IsMember({"text", "json"}));
  cmd->add_option("--out,-o", a->out,
                  "also write eval.json, trials.json (every trial's outcome, a few traces), "
                  "feedback.txt and report.html into this folder (e.g. the training's)");
  cmd->add_option("--traces", a->traces, "trials whose traces trials.json keeps (with --out)")
      ->check(CLI::Range(0, 1000));
  cmd->callback([a, run] { *run = [a] { return RunEval(*a); }; });
}

}  // namespace rewardc::cli
