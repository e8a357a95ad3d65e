// `rewardc train --task T --reward FILE|manual`: PPO on the task's simulator
// with the compiled reward; writes the policy, the training summary and the
// learning curve (with periodic quick evaluations of the success rate).
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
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
#include "design/work.h"
#include "dist/dist.h"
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
  std::string constants;  // a constants overlay (--constants)
  std::string out = "train-out";
  int64_t steps = 0;  // 0: the task's [ppo] total_steps
  uint64_t seed = 1;
  int seeds = 1;  // trainings with seeds seed, seed + 1, ...: one folder each and a summary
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

// summary.json of one training: the summary and what the run was.
nlohmann::json SummaryJson(const rl::TrainSummary& summary, const tasks::TaskSpec& task,
                           const std::string& reward_path, uint64_t seed,
                           const rl::TaskPpoSettings& settings,
                           const std::vector<rl::QuickEval>& quick_evals) {
  nlohmann::json j = summary.ToJson();
  j["task"] = task.id;
  j["reward"] = reward_path;
  j["seed"] = seed;
  j["reward_notes"] = eval::RewardNotes(summary);
  nlohmann::json ppo = nlohmann::json::object();
  for (const auto& [k, v] : rl::PpoValues(settings)) {
    std::visit([&](const auto& x) { ppo[k] = x; }, v);
  }
  j["ppo"] = ppo;
  nlohmann::json quick_json = nlohmann::json::array();
  for (const rl::QuickEval& e : quick_evals) {
    quick_json.push_back({{"step", e.step},
                          {"success_rate", e.success_rate},
                          {"mean_episode_steps", e.mean_episode_steps},
                          {"trials", e.trials}});
  }
  j["quick_evaluations"] = quick_json;
  return j;
}

// Writes a training's files to dir: the policy first (what the run cost),
// then the curve and the summary. Each is written whole or not at all
// (atomically), and each is tried whatever happened to the ones before, so
// no failure after training loses more than the file that failed. Returns
// how many could not be written (each reported).
int WriteTrainFolder(const std::string& dir, const std::vector<uint8_t>& policy_bytes,
                     const std::string& curve_csv, const nlohmann::json& summary,
                     const std::string& reward_text) {
  int failures = 0;
  const auto write = [&](const std::string& file, const std::string& data) {
    const base::Status written = base::WriteFileAtomic((fs::path(dir) / file).string(), data);
    if (written.ok()) return;
    std::cerr << "rewardc: " << written.message() << "\n";
    ++failures;
  };
  write("policy.bin", std::string(policy_bytes.begin(), policy_bytes.end()));
  write("curve.csv", curve_csv);
  // (a path given on the command line need not be UTF-8: replaced, never thrown on)
  write("summary.json",
        summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  write("reward.py", reward_text);
  return failures;
}

// The success rate of a training's last quick evaluation (NaN without one).
double FinalSuccess(const nlohmann::json& summary) {
  const nlohmann::json& q = summary["quick_evaluations"];
  return q.empty() ? std::nan("") : q.back().value("success_rate", std::nan(""));
}

// `--seeds S`: S trainings as work items (dist/dist.h; spread over the ranks
// under mpirun), each written to DIR/seed-<seed>/ as it arrives, then
// DIR/seeds.json: every seed's final success and episode reward, their mean
// and worst.
int RunSeeds(const TrainArgs& a, const tasks::TaskSpec& task, const std::string& reward_path,
             const std::string& reward_text, const rl::TaskPpoSettings& settings) {
  std::vector<nlohmann::json> items;
  for (int k = 0; k < a.seeds; ++k) {
    design::AssessItem item;
    item.task = a.task;
    item.reward_name = reward_path == "-" ? "<stdin>" : reward_path;
    item.reward = reward_text;
    item.evaluate = false;
    item.options.steps = a.steps;
    item.options.train_seed = a.seed + static_cast<uint64_t>(k);
    item.options.threads = a.threads;
    item.options.ppo_set = a.set;
    item.options.native = a.native;
    item.options.quick.trials = a.eval_trials;
    item.options.quick.every = a.eval_every;
    items.push_back(design::ToJson(item));
  }
  const dist::World* world = dist::CurrentWorld();
  if (!a.quiet) {
    std::cerr << fmt::format(
        "training {} seeds ({} to {}){}\n", a.seeds, a.seed,
        a.seed + static_cast<uint64_t>(a.seeds) - 1,
        world != nullptr && world->size() > 1 ? fmt::format(" on {} ranks", world->size()) : "");
  }
  int failures = 0;
  std::vector<nlohmann::json> summaries(items.size());
  std::vector<std::string> errors(items.size());
  const auto on_result = [&](size_t k, const base::Expected<nlohmann::json>& result) {
    const uint64_t seed = a.seed + k;
    base::Expected<design::AssessOutput> output =
        result ? design::AssessOutputFromJson(*result)
               : base::Expected<design::AssessOutput>(base::Unexpected(result.error()));
    base::Expected<rl::TrainSummary> parsed =
        output ? rl::TrainSummary::FromJson(output->summary)
               : base::Expected<rl::TrainSummary>(base::Unexpected(output.error()));
    if (!parsed) {
      errors[k] = parsed.error();
      std::cerr << fmt::format("rewardc: seed {}: {}\n", seed, parsed.error());
      return;
    }
    const rl::TrainSummary& summary = *parsed;
    const std::string dir = (fs::path(a.out) / fmt::format("seed-{}", seed)).string();
    std::error_code ec;
    fs::create_directories(dir, ec);
    summaries[k] = SummaryJson(summary, task, reward_path, seed, settings, output->quick_evals);
    failures += WriteTrainFolder(dir, output->policy, output->curve_csv, summaries[k], reward_text);
    const base::Status report = report::WriteReport(dir);
    if (!report)
      std::cerr << "rewardc: warning: no report.html in " << dir << ": " << report.message()
                << "\n";
    if (!a.quiet) {
      const double success = FinalSuccess(summaries[k]);
      const std::string brief = summary.BriefReport();
      std::cerr << fmt::format("seed {}: {}; success {}\n", seed, brief.substr(0, brief.find('\n')),
                               std::isnan(success) ? "-" : fmt::format("{:.0f}%", 100 * success));
    }
  };
  dist::Map(
      items,
      [&](const nlohmann::json& item) {
        return design::RunWorkItem(item, &task, sim::MakeTaskEnv);
      },
      on_result);

  // the summary over seeds, in seed order
  nlohmann::json per_seed = nlohmann::json::array();
  double sum = 0, worst = std::numeric_limits<double>::infinity();
  int trained = 0, with_success = 0;
  for (size_t k = 0; k < items.size(); ++k) {
    nlohmann::json s = {{"seed", a.seed + k}, {"folder", fmt::format("seed-{}", a.seed + k)}};
    if (!errors[k].empty()) {
      s["error"] = errors[k];
    } else {
      ++trained;
      const double success = FinalSuccess(summaries[k]);
      s["success_rate"] = std::isnan(success) ? nlohmann::json(nullptr) : nlohmann::json(success);
      s["mean_episode_reward"] = summaries[k].value("mean_episode_reward", nlohmann::json());
      if (!std::isnan(success)) {
        sum += success;
        worst = std::min(worst, success);
        ++with_success;
      }
    }
    per_seed.push_back(s);
  }
  nlohmann::json j = {{"task", task.id},
                      {"reward", reward_path},
                      {"seeds", per_seed},
                      {"trained", trained},
                      {"failed", static_cast<int>(items.size()) - trained}};
  j["mean_success_rate"] = with_success > 0 ? nlohmann::json(sum / with_success) : nlohmann::json();
  j["worst_success_rate"] = with_success > 0 ? nlohmann::json(worst) : nlohmann::json();
  const base::Status written =
      base::WriteFileAtomic((fs::path(a.out) / "seeds.json").string(),
                            j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  if (!written.ok()) {
    std::cerr << "rewardc: " << written.message() << "\n";
    ++failures;
  }
  std::cout << fmt::format("{} of {} seeds trained", trained, a.seeds);
  if (with_success > 0)
    std::cout << fmt::format("; success mean {:.1f}%, worst {:.1f}%", 100 * sum / with_success,
                             100 * worst);
  std::cout << fmt::format("\nwrote {}/seed-*/ and {}/seeds.json\n", a.out, a.out);
  if (failures > 0) {
    std::cerr << fmt::format("rewardc: {} of the run's files could not be written to {}\n",
                             failures, a.out);
    return kExitUsage;
  }
  return trained == a.seeds ? kExitOk : kExitUsage;
}

int RunTrain(const TrainArgs& a) {
  tasks::LoadResult r = tasks::LoadTask(a.task);
  if (!r.spec) {
    for (const tasks::TaskError& e : r.errors) std::cerr << tasks::ToString(e) << "\n";
    return kExitUsage;
  }
  if (!ApplyConstantsOrReport(a.constants, &*r.spec)) return kExitUsage;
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
  if (a.seeds > 1) return RunSeeds(a, task, reward_path, reward_text, *settings);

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

  // Outputs: nothing here parses text rewardc wrote: the success rates join
  // the curve as values.
  const std::string policy_path = (fs::path(a.out) / "policy.bin").string();
  const int failures = WriteTrainFolder(
      a.out, rl::SerializePolicy(result.policy), result.curve.ToCsv(),
      SummaryJson(result.summary, task, reward_path, a.seed, *settings, result.curve.quick_evals),
      reward_text);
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
  cmd->add_option("--constants", a->constants, kConstantsHelp);
  cmd->add_option("--out,-o", a->out, "output folder (policy.bin, summary.json, curve.csv)");
  cmd->add_option("--steps", a->steps,
                  "env steps to train (default: the task's [ppo] total_steps)");
  cmd->add_option("--seed,-s", a->seed, "training seed");
  cmd->add_option("--seeds", a->seeds,
                  "train with S seeds (--seed, --seed + 1, ...) as work items, spread over the "
                  "ranks under mpirun: one folder per seed in --out and seeds.json (mean and "
                  "worst success)")
      ->check(CLI::Range(1, 10000));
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
