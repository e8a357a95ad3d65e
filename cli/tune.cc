// `rewardc tune --task T --reward FILE`: tunes a reward's weights (or the
// parameters named) by training and evaluating it over and over under a
// derivative-free search; prints, before the first training, what it tunes
// and what it keeps as written (and why); writes tuned.py (the source with
// the changed literals), tune.json and history.csv, and prints old -> new per
// parameter and the held-out comparison of the untuned and tuned reward.
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "base/files.h"
#include "cli/commands.h"
#include "cli/io.h"
#include "compiler/compile.h"
#include "compiler/render.h"
#include "design/tune_round.h"
#include "report/report.h"
#include "runtime/native.h"
#include "sim/task_env.h"
#include "tasks/task_spec.h"
#include "tuner/params.h"

namespace rewardc::cli {
namespace {

namespace fs = std::filesystem;

struct TuneArgs {
  std::string task;
  std::string reward;
  std::string constants;  // a constants overlay (--constants)
  std::string out = "tune-out";
  design::TuneConfig tune;
  design::AssessOptions assess;
  bool quiet = false;
  bool dry_run = false;
};

int RunTune(TuneArgs a) {
  tasks::LoadResult r = tasks::LoadTask(a.task);
  if (!r.spec) {
    for (const tasks::TaskError& e : r.errors) std::cerr << tasks::ToString(e) << "\n";
    return kExitUsage;
  }
  if (!ApplyConstantsOrReport(a.constants, &*r.spec)) return kExitUsage;
  const tasks::TaskSpec& task = *r.spec;
  std::string error;
  base::Expected<std::string> text = ReadInput(a.reward);
  if (!text) {
    std::cerr << "rewardc: " << text.error() << "\n";
    return kExitUsage;
  }
  compiler::Compiled compiled =
      compiler::Compile(a.reward == "-" ? "<stdin>" : a.reward, *text, task);
  if (!compiled.program) {
    std::cerr << compiler::RenderText(*compiled.front_end.source,
                                      compiled.front_end.sink.diagnostics());
    std::cerr << "rewardc: the reward does not compile; nothing was tuned\n";
    return kExitErrors;
  }
  if (a.dry_run) {
    design::TuneRun plan;
    design::PlanTuning(task, *compiled.program, a.tune, a.assess, &plan);
    std::cout << plan.plan;
    if (!plan.error.empty()) {
      std::cerr << "rewardc: " << plan.error << "\n";
      return kExitUsage;
    }
    return kExitOk;
  }
  std::error_code ec;
  fs::create_directories(a.out, ec);
  if (ec) {
    std::cerr << "rewardc: cannot create `" << a.out << "`: " << ec.message() << "\n";
    return kExitUsage;
  }
  design::TuneLogFn log;
  if (!a.quiet) {
    int n = 0;
    log = [n](const std::string& line) mutable {
      std::cerr << fmt::format("eval {:>3}", ++n) << line << "\n";
    };
  }
  const design::EnvFactory make_env = sim::MakeTaskEnv;
  if (a.assess.native) {
    const runtime::NativeResult built = runtime::AttachNative(*compiled.program);
    if (!built.warning.empty()) std::cerr << "rewardc: warning: " << built.warning << "\n";
    if (!built.ok)
      std::cerr << "rewardc: warning: no native kernel, the reward stays interpreted: "
                << built.error << "\n";
  }
  // what is tuned and what is kept, before the first training
  const design::TuneLogFn announce = [](const std::string& text) {
    std::cout << text << std::flush;
  };
  a.tune.task_ref = a.task;  // what a worker rank loads, with the same overlay
  if (!a.constants.empty()) {
    base::Expected<std::string> overlay = base::ReadFile(a.constants);
    if (!overlay) {
      std::cerr << "rewardc: " << overlay.error() << "\n";
      return kExitUsage;
    }
    a.tune.constants = std::move(overlay).value();
  }
  const design::TuneRun run =
      design::TuneProgram(task, *compiled.program, *compiled.front_end.source, a.tune, a.assess,
                          make_env, log, announce);
  if (!run.error.empty()) {
    // a selection that found nothing still says what it saw
    if (run.params.empty() && !run.fixed.empty()) std::cout << run.plan;
    std::cerr << "rewardc: " << run.error << "\n";
    return kExitUsage;
  }
  nlohmann::json j = run.json;
  j["reward"] = a.reward;
  design::TuneRun written = run;
  written.json = j;
  if (const base::Status saved = design::WriteTuneRun(written, a.out); !saved) {
    std::cerr << "rewardc: " << saved.message() << "\n";
    return kExitUsage;
  }
  const base::Status report = report::WriteReport(a.out);
  std::cout << run.summary.BriefReport();
  std::cout << fmt::format("wrote {}/tuned.py, {}tune.json, history.csv{}\n", a.out,
                           run.tuned_constants.empty()
                               ? ""
                               : fmt::format("{} (the tuned task constants; use it with "
                                             "--constants), ",
                                             design::kTunedConstantsFile),
                           report ? ", report.html" : "");
  if (!report) std::cerr << "rewardc: warning: no report.html: " << report.message() << "\n";
  return run.summary.ok() ? kExitOk : kExitErrors;
}

}  // namespace

void AddTune(CLI::App& app, Runner* run) {
  auto a = std::make_shared<TuneArgs>();
  a->assess.eval_trials = 100;
  CLI::App* cmd = app.add_subcommand(
      "tune", "tune a reward's weights: train, evaluate, search (successive halving or NLopt)");
  cmd->add_option("--task,-t", a->task, "task id or path to a task .toml")->required();
  cmd->add_option("--reward,-r", a->reward, "reward source file; - for stdin")->required();
  cmd->add_option("--constants", a->constants, kConstantsHelp);
  cmd->add_option(
         "--params", a->tune.params,
         "parameters to tune, by name or line:col (default: the weights; goal bounds stay)")
      ->delimiter(',');
  cmd->add_option("--roles", a->tune.roles, "roles tuned by default (weight, threshold, ...)")
      ->delimiter(',');
  cmd->add_option("--schedule", a->tune.schedule,
                  "halving: short trainings for many points, full ones for the best; full: "
                  "every evaluation a full training (NLopt)")
      ->check(CLI::IsMember({"halving", "full"}));
  cmd->add_option("--algorithm,-a", a->tune.algorithm, "search algorithm of --schedule full")
      ->check(CLI::IsMember({"bobyqa", "sbplx", "cobyla", "crs2", "esch"}));
  cmd->add_option("--starts", a->tune.starts,
                  "--schedule full: independent NLopt searches sharing the budget, advanced in "
                  "lock-step so that each round's points train at once (under mpirun, on the "
                  "ranks); 1: one search")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--budget,-n", a->tune.budget,
                  "full trainings' worth of env steps for the search (a training of a ninth of "
                  "the length costs a ninth)")
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--range", a->tune.range,
                  "a weight w is searched in [w / R, w * R] on a log scale")
      ->check(CLI::Range(1.001, 1e6));
  cmd->add_option("--time-budget", a->tune.time_budget, "seconds for the search (0: no limit)")
      ->check(CLI::Range(0.0, 1e7));
  cmd->add_option("--steps", a->assess.steps,
                  "env steps of a full training (default: the task's [ppo] total_steps)");
  cmd->add_option("--trials", a->assess.eval_trials, "evaluation trials per training")
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--seed,-s", a->assess.train_seed,
                  "training seed of the search (held-out: seed + 1000)");
  cmd->add_option("--eval-seed", a->assess.eval_seed,
                  "seed of the search's initial states (held-out: + 500000)");
  cmd->add_option("--threads", a->assess.threads,
                  "threads per training (results do not depend on it); under mpirun, per rank")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--train-seeds", a->tune.train_seeds,
                  "training seeds per point (seed, seed + 1, ...): a point scores the mean over "
                  "them; the budget counts every seed's training")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--out,-o", a->out,
                  "output folder (tuned.py, tune.json, history.csv, report.html)");
  cmd->add_flag("--quiet,-q", a->quiet, "no progress lines");
  cmd->add_flag("--dry-run", a->dry_run,
                "print what would be tuned and what kept (and why), train nothing");
  cmd->add_flag("--native", a->assess.native,
                "evaluate the reward through a native kernel built by the system C++ compiler "
                "(same results)");
  cmd->callback([a, run] { *run = [a] { return RunTune(*a); }; });
}

}  // namespace rewardc::cli
