// `rewardc design --task T --llm SPEC`: the self-refinement loop. Asks the
// model for a reward, compiles it (repairing compile errors), trains and
// evaluates it, feeds the results back, and keeps the best reward. Every
// step is saved in a session folder (design/session.h); `--resume DIR`
// continues one, `--llm replay:DIR` answers from a recorded one offline.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "base/files.h"
#include "cli/commands.h"
#include "cli/io.h"
#include "compiler/compile.h"
#include "design/assess.h"
#include "design/loop.h"
#include "design/replay.h"
#include "design/session.h"
#include "dist/dist.h"
#include "llm/options.h"
#include "report/report.h"
#include "sim/task_env.h"
#include "tasks/task_spec.h"

namespace rewardc::cli {
namespace {

namespace fs = std::filesystem;

struct DesignArgs {
  std::string task;
  std::string llm;
  std::string base_url;
  std::string api_key_env;
  std::string out = "design-out";
  std::string resume;
  design::DesignConfig config;
  bool quiet = false;
  // which options the command line set (the rest may come from a replayed session)
  std::vector<CLI::Option*> tunables;
  bool native = false;  // may be switched on when resuming too: it changes no result
};

// The model client for a spec: replay:DIR, or a provider of llm/options.h.
base::Expected<std::unique_ptr<llm::ChatClient>> MakeClient(const design::DesignConfig& c) {
  if (c.llm.rfind("replay:", 0) == 0) {
    base::Expected<std::unique_ptr<design::ReplayClient>> replay =
        design::ReplayClient::Open(c.llm.substr(7));
    if (!replay) return base::Unexpected(replay.error());
    return std::unique_ptr<llm::ChatClient>(std::move(replay).value());
  }
  base::Expected<llm::LlmOptions, llm::ChatError> parsed = llm::ParseLlmSpec(c.llm);
  if (!parsed) {
    return base::Unexpected(parsed.error().message +
                            " (use replay:DIR, openai:MODEL or anthropic:MODEL)");
  }
  llm::LlmOptions options = std::move(parsed).value();
  options.base_url = c.llm_base_url;
  options.api_key_env = c.llm_key_env;
  options.temperature = c.temperature;
  options.max_tokens = c.max_tokens;
  base::Expected<std::unique_ptr<llm::ChatClient>, llm::ChatError> made =
      llm::MakeChatClient(options);
  if (!made) return base::Unexpected(made.error().message);
  return std::move(made).value();
}

int RunDesign(DesignArgs a) {
  design::DesignConfig config = a.config;
  std::string dir = a.out;
  if (!a.resume.empty()) {
    // resuming: the session's own configuration; only the model may be changed
    dir = a.resume;
    const nlohmann::json j = design::ReadJson((fs::path(dir) / "session.json").string());
    if (j.is_discarded()) {
      std::cerr << "rewardc: `" << dir << "` holds no readable session.json; nothing to resume\n";
      return kExitUsage;
    }
    if (const base::Status read = design::FromJson(j, &config); !read) {
      std::cerr << "rewardc: " << dir << ": " << read.message() << "\n";
      return kExitUsage;
    }
    if (!a.llm.empty()) config.llm = a.llm;
    if (a.native) config.assess.native = true;
  } else {
    if (a.llm.empty()) {
      std::cerr
          << "rewardc: --llm is required (replay:DIR answers offline from a recorded session)\n";
      return kExitUsage;
    }
    config.llm = a.llm;
    config.llm_base_url = a.base_url;
    config.llm_key_env = a.api_key_env;
    config.task = a.task;
    config.assess.native = a.native;
    // a replay reproduces its recording: options not given here come from it
    if (config.llm.rfind("replay:", 0) == 0) {
      const nlohmann::json j =
          design::ReadJson((fs::path(config.llm.substr(7)) / "session.json").string());
      design::DesignConfig recorded;
      if (!j.is_discarded() && design::FromJson(j, &recorded)) {
        nlohmann::json mine = design::ToJson(config);
        const nlohmann::json theirs = design::ToJson(recorded);
        for (CLI::Option* o : a.tunables) {
          const std::string key = o->get_lnames().empty() ? "" : o->get_lnames()[0];
          if (o->count() == 0 && theirs.contains(key)) mine[key] = theirs[key];
        }
        if (a.task.empty()) mine["task"] = recorded.task;
        // mine is this build's own ToJson with keys of a file that read back: it reads
        if (const base::Status merged = design::FromJson(mine, &config); !merged) {
          std::cerr << "rewardc: " << merged.message() << "\n";
          return kExitUsage;
        }
        config.llm = a.llm;
      }
    }
    if (config.task.empty()) {
      std::cerr << "rewardc: --task is required\n";
      return kExitUsage;
    }
    if (base::FileExists((fs::path(dir) / "session.json").string())) {
      std::cerr << "rewardc: `" << dir << "` already holds a session; continue it with --resume "
                << dir << " or choose another --out\n";
      return kExitUsage;
    }
  }
  tasks::LoadResult r = tasks::LoadTask(config.task);
  if (!r.spec) {
    for (const tasks::TaskError& e : r.errors) std::cerr << tasks::ToString(e) << "\n";
    return kExitUsage;
  }
  const tasks::TaskSpec& task = *r.spec;
  // before any request: a broken success formula would otherwise show only
  // when the first candidate's training is done
  if (const auto spec = design::CompileEvalSpec(task, compiler::MakeLayout(task)); !spec) {
    std::cerr << "rewardc: " << spec.error();
    return kExitUsage;
  }
  base::Expected<std::unique_ptr<llm::ChatClient>> made_client = MakeClient(config);
  if (!made_client) {
    std::cerr << "rewardc: " << made_client.error() << "\n";
    return kExitUsage;
  }
  std::unique_ptr<llm::ChatClient> client = std::move(made_client).value();
  config.llm_description = client->Describe();
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    std::cerr << "rewardc: cannot create `" << dir << "`: " << ec.message() << "\n";
    return kExitUsage;
  }
  if (!a.quiet) {
    std::cerr << fmt::format(
        "design {} with {}: {} refinement iteration(s), {} sample(s) each, up to {} repair(s){}; "
        "{}\n",
        task.id, config.llm_description, config.iterations, config.samples, config.repairs,
        config.train_seeds > 1
            ? fmt::format(", {} training seeds per candidate (ranked by the mean)",
                          config.train_seeds)
            : "",
        dist::CurrentWorld() != nullptr && dist::CurrentWorld()->size() > 1
            ? fmt::format("trainings on {} ranks at once", dist::CurrentWorld()->size())
            : "trainings one after another (mpirun -n P: P at once)");
  }
  const auto start = std::chrono::steady_clock::now();
  design::LogFn log;
  if (!a.quiet) log = [](const std::string& line) { std::cerr << line << "\n"; };
  design::DesignResult result =
      design::RunDesign(task, *client, config, sim::MakeTaskEnv, dir, log);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::cout << result.Table();
  if (const design::RoundRecord* best = result.best_round()) {
    std::cout << fmt::format("\nbest reward: round {} ({}), success {:.0f}%, {}\n", best->round,
                             best->folder, 100 * best->success_rate, best->verdict);
    std::cout << best->reward;
  } else {
    std::cout << "\nno reward compiled and trained\n";
  }
  std::cout << fmt::format(
      "\nstopped: {}; {} model request(s) sent, {} training(s) run, {} tokens; {:.1f} s\n",
      result.stop_reason, result.llm_calls, result.trainings, result.tokens.total(), seconds);
  // where to look next
  const std::string folder = ShellQuote(dir);
  std::cout << fmt::format("\nsession folder: {} (result.json holds the table above)\n", folder);
  std::cout << fmt::format("  every round's reward, feedback and plots: {}\n",
                           ShellQuote(report::DefaultReportPath(dir)));
  if (const design::RoundRecord* best = result.best_round()) {
    const std::string round_dir = ShellQuote((fs::path(dir) / best->folder).string());
    std::cout << fmt::format(
        "  the best round's reward and the feedback it got: {}/reward.py, {}/feedback.txt\n",
        round_dir, round_dir);
    std::cout << fmt::format(
        "  evaluate its policy again: {} eval --task {} --policy {}/policy.bin\n",
        ShellQuote(ProgramName()), ShellQuote(task.id), round_dir);
  }
  if (!result.ok()) {
    std::cerr << "rewardc: " << result.error << "\n";
    std::cerr << "rewardc: the session is saved; continue it with: " << ShellQuote(ProgramName())
              << " design --resume " << folder << "\n";
    return kExitErrors;
  }
  return kExitOk;
}

}  // namespace

void AddDesign(CLI::App& app, Runner* run) {
  auto a = std::make_shared<DesignArgs>();
  design::DesignConfig& c = a->config;
  CLI::App* cmd = app.add_subcommand(
      "design", "design a reward with a language model: ask, compile, train, refine");
  cmd->add_option("--task,-t", a->task, "task id or path to a task .toml");
  cmd->add_option(
      "--llm", a->llm,
      "the model: replay:DIR (a recorded session, offline), openai:MODEL, anthropic:MODEL");
  cmd->add_option("--base-url", a->base_url, "endpoint of an HTTP model (default: the provider's)");
  cmd->add_option("--api-key-env", a->api_key_env,
                  "NAME of the environment variable holding the API key");
  cmd->add_option("--out,-o", a->out, "session folder to create");
  cmd->add_option("--resume", a->resume, "continue the session in this folder");
  cmd->add_flag("--quiet,-q", a->quiet, "no progress lines");
  // --tune: each round's reward is tuned (tuner/) before its feedback is written
  cmd->add_flag("--tune", c.tune.enabled, "tune each round's weights before writing its feedback");
  cmd->add_option("--tune-schedule", c.tune.schedule, "halving | full (see rewardc tune --help)")
      ->check(CLI::IsMember({"halving", "full"}));
  cmd->add_option("--tune-algorithm", c.tune.algorithm,
                  "bobyqa | sbplx | cobyla | crs2 | esch (--tune-schedule full)")
      ->check(CLI::IsMember({"bobyqa", "sbplx", "cobyla", "crs2", "esch"}));
  cmd->add_option("--tune-budget", c.tune.budget, "full trainings' worth of env steps per tuning")
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--tune-time-budget", c.tune.time_budget, "seconds per tuning (0: no limit)");
  cmd->add_option("--tune-starts", c.tune.starts,
                  "NLopt searches per tuning, in lock-step (--tune-schedule full; see rewardc "
                  "tune --help)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--tune-steps", c.tune.steps,
                  "env steps of a full tuning training (default: --steps)");
  cmd->add_flag(
      "--native", a->native,
      "evaluate rewards through native kernels built by the system C++ compiler (same results)");
  // options a replay may take from its recording; long names match session.json keys
  a->tunables = {
      cmd->add_option("--iterations", c.iterations,
                      "refinement iterations after the initial design")
          ->check(CLI::Range(0, 100)),
      cmd->add_option("--samples", c.samples,
                      "candidate rewards per iteration (under mpirun, trained on the ranks at "
                      "once)")
          ->check(CLI::Range(1, 16)),
      cmd->add_option("--train_seeds,--train-seeds", c.train_seeds,
                      "trainings per candidate (seeds --seed, --seed + 1, ...): ranked by the "
                      "mean success over them, the worst shown beside it")
          ->check(CLI::Range(1, 64)),
      cmd->add_option("--repairs", c.repairs, "repair requests per candidate after compile errors")
          ->check(CLI::Range(0, 20)),
      cmd->add_option("--history_window,--history", c.history_window,
                      "earlier rounds shown when refining")
          ->check(CLI::Range(1, 100)),
      cmd->add_option("--steps", c.assess.steps,
                      "env steps per training (default: the task's [ppo] total_steps)"),
      cmd->add_option("--train_seed,--seed", c.assess.train_seed,
                      "training seed (the same for every reward)"),
      cmd->add_option("--eval_trials,--trials", c.assess.eval_trials, "evaluation trials")
          ->check(CLI::Range(1, 10000)),
      cmd->add_option("--eval_seed", c.assess.eval_seed, "seed of the evaluation's initial states"),
      cmd->add_option("--llm_seed,--llm-seed", c.llm_seed,
                      "request r is sent with seed llm_seed + r"),
      cmd->add_option("--temperature", c.temperature, "sampling temperature")
          ->check(CLI::Range(0.0, 2.0)),
      cmd->add_option("--max_tokens,--max-tokens", c.max_tokens, "answer length limit")
          ->check(CLI::Range(1, 1 << 20)),
      cmd->add_option("--threads", c.assess.threads, "threads (results do not depend on it)")
          ->check(CLI::Range(1, 64)),
  };
  cmd->callback([a, run] { *run = [a] { return RunDesign(*a); }; });
}

}  // namespace rewardc::cli
