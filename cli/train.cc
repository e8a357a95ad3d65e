// `rewardc train --task T --reward FILE|manual`: PPO on the task's simulator
// with the compiled reward; writes the policy, the training summary and the
// learning curve (with periodic quick evaluations of the success rate).
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "base/files.h"
#include "base/rng.h"
#include "cli/commands.h"
#include "cli/io.h"
#include "compiler/compile.h"
#include "compiler/render.h"
#include "design/assess.h"
#include "eval/evaluate.h"
#include "eval/report.h"
#include "report/report.h"
#include "rl/policy_file.h"
#include "rl/ppo.h"
#include "rl/ppo_settings.h"
#include "runtime/native.h"
#include "sim/task_env.h"
#include "tasks/task_spec.h"

namespace rewardc::cli {
namespace {

namespace fs = std::filesystem;

struct TrainArgs {
  std::string task;
  std::string reward = "manual";
  std::string out = "train-out";
  int64_t steps = 0;  // 0: the task's [ppo] total_steps
  uint64_t seed = 1;
  int threads = 2;
  int eval_every = 0;  // iterations between quick evaluations (0: about ten per run)
  int eval_trials = 20;
  std::vector<std::string> set;  // key=value overrides of [ppo]
  bool quiet = false;
  bool native = false;
};

std::string Bar(double fraction, int width) {
  const int full = static_cast<int>(std::clamp(fraction, 0.0, 1.0) * width);
  return std::string(full, '#') + std::string(width - full, '.');
}

int RunTrain(const TrainArgs& a) {
  tasks::LoadResult r = tasks::LoadTask(a.task);
  if (!r.spec) {
    for (const tasks::TaskError& e : r.errors) std::cerr << tasks::ToString(e) << "\n";
    return kExitUsage;
  }
  const tasks::TaskSpec& task = *r.spec;
  // the reward: a file, or the task's manual reward
  std::string reward_path = a.reward;
  if (a.reward == "manual") {
    if (task.manual_reward.empty()) {
      std::cerr << "rewardc: " << task.id << " names no manual reward\n";
      return kExitUsage;
    }
    reward_path = task.manual_reward.string();
  }
  base::Expected<std::string> text = ReadInput(reward_path);
  if (!text) {
    std::cerr << "rewardc: " << text.error() << "\n";
    return kExitUsage;
  }
  const std::string reward_text = *text;
  compiler::Compiled compiled =
      compiler::Compile(reward_path == "-" ? "<stdin>" : reward_path, reward_text, task);
  if (!compiled.program) {
    std::cerr << compiler::RenderText(*compiled.front_end.source,
                                      compiled.front_end.sink.diagnostics());
    std::cerr << "rewardc: the reward does not compile; nothing was trained\n";
    return kExitErrors;
  }
  // PPO settings: the task's, then the command line's
  base::Expected<rl::TaskPpoSettings> settings = rl::ReadPpoConfig(task);
  if (!settings) {
    std::cerr << "rewardc: " << settings.error() << "\n";
    return kExitUsage;
  }
  for (const std::string& kv : a.set) {
    const size_t eq = kv.find('=');
    if (eq == std::string::npos) {
      std::cerr << "rewardc: --set expects key=value, got `" << kv << "`\n";
      return kExitUsage;
    }
    const base::Status set =
        rl::SetPpoField(kv.substr(0, eq), rl::ParsePpoValueText(kv.substr(eq + 1)), &*settings);
    if (!set) {
      std::cerr << "rewardc: --set " << kv << ": " << set.message() << "\n";
      return kExitUsage;
    }
  }
  rl::PpoConfig& config = settings->config;
  if (a.steps > 0) config.total_steps = a.steps;
  config.num_threads = a.threads;
  if (const base::Status valid = rl::ValidatePpoConfig(config, settings->num_envs); !valid) {
    std::cerr << "rewardc: PPO settings: " << valid.message() << "\n";
    return kExitUsage;
  }
  base::Expected<std::unique_ptr<sim::VecEnv>> env =
      sim::MakeTaskEnv(task, settings->num_envs, a.threads);
  if (!env) {
    std::cerr << "rewardc: " << env.error() << "\n";
    return kExitUsage;
  }
  std::error_code ec;
  fs::create_directories(a.out, ec);
  if (ec) {
    std::cerr << "rewardc: cannot create `" << a.out << "`: " << ec.message() << "\n";
    return kExitUsage;
  }

  // quick evaluations during training, on their own env and seeds
  design::QuickEvalOptions quick_options;
  quick_options.trials = a.eval_trials;
  quick_options.every = a.eval_every;
  base::Expected<std::unique_ptr<design::QuickEvaluator>> made_quick = design::QuickEvaluator::Make(
      task, sim::MakeTaskEnv, quick_options, design::PlannedIterations(config, settings->num_envs));
  if (!made_quick) {
    std::cerr << "rewardc: " << made_quick.error() << "\n";
    return kExitUsage;
  }
  design::QuickEvaluator* quick = made_quick->get();
  const bool tty = ::isatty(STDERR_FILENO) == 1;
  double last_print = -1;
  auto progress = [&](const rl::TrainProgress& p) {
    quick->OnProgress(p);
    if (a.quiet) return;
    const double frac = p.total_steps > 0 ? static_cast<double>(p.step) / p.total_steps : 0;
    const double rate = p.elapsed_seconds > 0 ? p.step / p.elapsed_seconds : 0;
    const double eta = rate > 0 ? (p.total_steps - p.step) / rate : 0;
    const double latest = quick->latest_success_rate();
    const std::string success = std::isnan(latest) ? "-" : fmt::format("{:.0f}%", 100 * latest);
    const std::string line = fmt::format(
        "[{}] {:>3.0f}% {:>9} steps {:>7.0f} steps/s  ep.reward {:>9.3f}  success {:>4}  ETA "
        "{:>4.0f} s",
        Bar(frac, 24), 100 * frac, p.step, rate, p.episode_reward, success, eta);
    if (tty) {
      std::cerr << "\r" << line << std::flush;
    } else if (frac - last_print >= 0.1 ||
               p.iteration == p.iterations) {  // plain lines, every tenth
      std::cerr << line << "\n";
      last_print = frac;
    }
  };
  if (a.native) {
    const runtime::NativeResult built = runtime::AttachNative(*compiled.program);
    if (!built.warning.empty()) std::cerr << "rewardc: warning: " << built.warning << "\n";
    if (!built.ok) {
      std::cerr << "rewardc: warning: no native kernel, the reward stays interpreted: "
                << built.error << "\n";
    } else if (!a.quiet) {
      std::cerr << fmt::format("native kernel {} in {:.0f} ms\n", built.cached ? "found" : "built",
                               built.build_ms);
    }
  }
  base::Rng rng(a.seed);
  base::Expected<rl::TrainResult> trained =
      rl::Train(**env, *compiled.program, config, rng, progress);
  if (tty && !a.quiet) std::cerr << "\n";
  if (!trained) {
    std::cerr << "rewardc: training failed: " << trained.error() << "\n";
    return kExitUsage;
  }
  rl::TrainResult& result = *trained;

  // the quick evaluations: in the curve and the summary's checkpoints
  result.curve.quick_evals = quick->results();
  result.summary.checkpoints = rl::SelectCheckpoints(result.curve);

  // Outputs: the policy first (what the run cost), then the curve and the
  // summary. Each is written whole or not at all (atomically), and each is
  // tried whatever happened to the ones before, so no failure after
  // training loses more than the file that failed. Nothing here parses text
  // rewardc wrote: the success rates join the curve as values.
  int failures = 0;
  const auto write = [&](const std::string& file, const std::string& data) {
    const base::Status written = base::WriteFileAtomic((fs::path(a.out) / file).string(), data);
    if (written.ok()) return;
    std::cerr << "rewardc: " << written.message() << "\n";
    ++failures;
  };
  const std::string policy_path = (fs::path(a.out) / "policy.bin").string();
  const std::vector<uint8_t> policy_bytes = rl::SerializePolicy(result.policy);
  write("policy.bin", std::string(policy_bytes.begin(), policy_bytes.end()));
  // the curve, with the success rate of the latest quick evaluation at each row
  write("curve.csv", result.curve.ToCsv());
  nlohmann::json summary = result.summary.ToJson();
  summary["task"] = task.id;
  summary["reward"] = reward_path;
  summary["seed"] = a.seed;
  summary["reward_notes"] = eval::RewardNotes(result.summary);
  nlohmann::json ppo = nlohmann::json::object();
  for (const auto& [k, v] : rl::PpoValues(*settings)) {
    std::visit([&](const auto& x) { ppo[k] = x; }, v);
  }
  summary["ppo"] = ppo;
  nlohmann::json quick_json = nlohmann::json::array();
  for (const rl::QuickEval& e : result.curve.quick_evals) {
    quick_json.push_back({{"step", e.step},
                          {"success_rate", e.success_rate},
                          {"mean_episode_steps", e.mean_episode_steps},
                          {"trials", e.trials}});
  }
  summary["quick_evaluations"] = quick_json;
  // (a path given on the command line need not be UTF-8: replaced, never thrown on)
  write("summary.json",
        summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  write("reward.py", reward_text);
  if (failures > 0) {
    std::cerr << fmt::format("rewardc: {} of the run's files could not be written to {}\n",
                             failures, a.out);
    return kExitUsage;
  }
  const base::Status report = report::WriteReport(a.out);
  std::cout << result.summary.BriefReport() << "\n";
  const std::string reflection = eval::RenderRewardReflection(result.summary);
  if (!reflection.empty()) std::cout << reflection << "\n";
  std::cout << fmt::format("wrote {}/policy.bin, summary.json, curve.csv{}\n", a.out,
                           report ? ", report.html" : "");
  if (!report) std::cerr << "rewardc: warning: no report.html: " << report.message() << "\n";
  std::cout << fmt::format(
      "evaluate with (--out adds the evaluation to the report):\n  {} eval --task {} --policy {} "
      "--out {}\n",
      ShellQuote(ProgramName()), ShellQuote(task.id), ShellQuote(policy_path), ShellQuote(a.out));
  return kExitOk;
}

}  // namespace

void AddTrain(CLI::App& app, Runner* run) {
  auto a = std::make_shared<TrainArgs>();
  CLI::App* cmd = app.add_subcommand("train", "train a PPO policy with a compiled reward");
  cmd->add_option("--task,-t", a->task, "task id or path to a task .toml")->required();
  cmd->add_option("--reward,-r", a->reward,
                  "reward source file, or `manual` for the task's manual reward");
  cmd->add_option("--out,-o", a->out, "output folder (policy.bin, summary.json, curve.csv)");
  cmd->add_option("--steps", a->steps,
                  "env steps to train (default: the task's [ppo] total_steps)");
  cmd->add_option("--seed,-s", a->seed, "training seed");
  cmd->add_option("--threads", a->threads, "threads (results do not depend on it)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--eval-every", a->eval_every, "iterations between quick evaluations");
  cmd->add_option("--eval-trials", a->eval_trials, "trials per quick evaluation")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--set", a->set, "override a [ppo] setting, key=value (repeatable)");
  cmd->add_flag("--quiet,-q", a->quiet, "no progress output");
  cmd->add_flag("--native", a->native,
                "evaluate the reward through a native kernel built by the system C++ compiler "
                "(falls back to the interpreter, with a warning, when that fails)");
  cmd->callback([a, run] { *run = [a] { return RunTrain(*a); }; });
}

}  // namespace rewardc::cli
