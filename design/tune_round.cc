#include "design/tune_round.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>

#include <fmt/format.h>

#include "base/files.h"
#include "compiler/compile.h"
#include "compiler/rewrite.h"
#include "compiler/spec.h"
#include "design/session.h"
#include "design/work.h"
#include "dist/dist.h"
#include "rl/ppo_settings.h"

namespace rewardc::design {

namespace fs = std::filesystem;

nlohmann::json TuneConfig::ToJson() const {
  nlohmann::json j = {{"enabled", enabled},         {"schedule", schedule},
                      {"algorithm", algorithm},     {"budget", budget},
                      {"time_budget", time_budget}, {"steps", steps},
                      {"trials", trials},           {"range", range},
                      {"params", params},           {"roles", roles}};
  if (starts > 1) j["starts"] = starts;  // absent for one start, as before multi-starts
  return j;
}

TuneConfig TuneConfig::FromJson(const nlohmann::json& j) {
  TuneConfig c;
  if (!j.is_object()) return c;
  c.enabled = j.value("enabled", c.enabled);
  c.schedule = j.value("schedule", c.schedule);
  c.range = j.value("range", c.range);
  c.algorithm = j.value("algorithm", c.algorithm);
  c.budget = j.value("budget", c.budget);
  c.time_budget = j.value("time_budget", c.time_budget);
  c.steps = j.value("steps", c.steps);
  c.trials = j.value("trials", c.trials);
  c.params = j.value("params", c.params);
  c.roles = j.value("roles", c.roles);
  c.starts = j.value("starts", c.starts);
  return c;
}

tuner::Outcome EvaluateTunePoint(const tasks::TaskSpec& task, runtime::Program& program,
                                 const std::vector<int>& params, const std::vector<double>& values,
                                 const AssessOptions& assess, const EnvFactory& make_env) {
  tuner::Outcome out;
  const auto start = std::chrono::steady_clock::now();
  program.ResetParams();
  for (size_t i = 0; i < params.size() && i < values.size(); ++i)
    program.SetParam(params[i], values[i]);
  program.set_non_finite_policy(runtime::NonFinitePolicy::kFail);
  AssessOptions options = assess;
  options.quick.trials = 0;  // only the score counts here
  options.trace_trials = 0;
  const int64_t before = program.non_finite().cumulative;  // cumulative over the program's life
  base::Expected<Training> training = TrainReward(task, program, options, make_env);
  if (!training) {
    out.error = training.error();
  } else {
    out.steps = training->summary.total_steps;
    const int64_t nonfinite =
        std::max(training->summary.nonfinite_rewards, program.non_finite().cumulative - before);
    if (nonfinite > 0) out.error = fmt::format("{} non-finite rewards during training", nonfinite);
  }
  if (out.error.empty()) {
    base::Expected<eval::EvalReport> report =
        EvaluatePolicy(task, training->policy, options, make_env);
    if (report) {
      out.ok = true;
      out.success_rate = report->success_rate;
      out.robustness = MeanRobustness(*report);
    } else {
      out.error = report.error();
    }
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

namespace {

// The progress line of one evaluation.
std::string EvaluationLine(const std::vector<double>& values, const tuner::Seeds& seeds,
                           const tuner::Outcome& out) {
  std::string v;
  for (size_t i = 0; i < values.size(); ++i) v += fmt::format("{}{}", i ? ", " : "", values[i]);
  const std::string head =
      fmt::format("  [{}] {} steps, seeds {}/{}", v, out.steps, seeds.train_seed, seeds.eval_seed);
  return out.ok ? fmt::format("{}: success {:.0f} %, robustness {:.3f} ({:.1f} s)", head,
                              100 * out.success_rate, out.robustness, out.seconds)
                : fmt::format("{}: failed: {}", head, out.error);
}

std::vector<int> ParamIndices(const std::vector<tuner::TunableParam>& params) {
  std::vector<int> out;
  for (const tuner::TunableParam& p : params) out.push_back(p.index);
  return out;
}

// The options of one request: the assessment's, with its seeds and steps.
AssessOptions RequestOptions(const AssessOptions& assess, const tuner::Request& r) {
  AssessOptions options = assess;
  options.train_seed = r.seeds.train_seed;
  options.eval_seed = r.seeds.eval_seed;
  if (r.steps > 0) options.steps = r.steps;
  return options;
}

// The batch objective: each request a work item (dist::Map); rank 0 runs
// its share on the program given, the other ranks compile the source.
tuner::BatchObjective MakeBatchObjective(const tasks::TaskSpec& task, runtime::Program& program,
                                         const compiler::SourceFile& source,
                                         const std::string& task_ref, const std::string& constants,
                                         const std::vector<tuner::TunableParam>& params,
                                         const AssessOptions& assess, const EnvFactory& make_env,
                                         const TuneLogFn& log, const TuneItemMap& map) {
  return [&task, &program, &source, task_ref, constants, indices = ParamIndices(params), assess,
          make_env, log, map](const std::vector<tuner::Request>& requests) {
    std::vector<nlohmann::json> items;
    for (const tuner::Request& r : requests) {
      TunePointItem item;
      item.task = task_ref.empty() ? task.id : task_ref;
      item.constants = constants;
      item.reward_name = source.name();
      item.reward = source.text();
      item.params = indices;
      item.values = r.values;
      item.options = RequestOptions(assess, r);
      items.push_back(ToJson(item));
    }
    std::vector<tuner::Outcome> out(requests.size());
    const auto on_result = [&](size_t i, const base::Expected<nlohmann::json>& result) {
      base::Expected<tuner::Outcome> o =
          result ? OutcomeFromJson(*result)
                 : base::Expected<tuner::Outcome>(base::Unexpected(result.error()));
      if (o) {
        out[i] = *o;
      } else {
        out[i].error = o.error();
      }
      if (log) log(EvaluationLine(requests[i].values, requests[i].seeds, out[i]));
    };
    // rank 0's items: the program here (one at a time: dist::Map runs one
    // local item at once)
    const auto run_here = [&](const nlohmann::json& j) -> base::Expected<nlohmann::json> {
      base::Expected<TunePointItem> item = TunePointItemFromJson(j);
      if (!item) return base::Unexpected(item.error());
      return ToJson(
          EvaluateTunePoint(task, program, item->params, item->values, item->options, make_env));
    };
    if (map) {
      const std::vector<base::Expected<nlohmann::json>> results = map(items, run_here);
      for (size_t i = 0; i < items.size(); ++i)
        on_result(i, i < results.size() ? results[i]
                                        : base::Expected<nlohmann::json>(base::Unexpected(
                                              std::string("no result for this work item"))));
    } else {
      dist::Map(items, run_here, on_result);
    }
    return out;
  };
}

}  // namespace

tuner::Objective MakeTuneObjective(const tasks::TaskSpec& task, runtime::Program& program,
                                   const std::vector<tuner::TunableParam>& params,
                                   const AssessOptions& assess, const EnvFactory& make_env,
                                   const TuneLogFn& log) {
  return [&task, &program, indices = ParamIndices(params), assess, make_env, log](
             const std::vector<double>& values, const tuner::Seeds& seeds, int64_t steps) {
    const tuner::Outcome out = EvaluateTunePoint(
        task, program, indices, values, RequestOptions(assess, {values, seeds, steps}), make_env);
    if (log) log(EvaluationLine(values, seeds, out));
    return out;
  };
}

std::vector<tuner::GoalBound> SuccessFormulaBounds(const tasks::TaskSpec& task) {
  // compiled here: the tuner sees programs, not formulas (a task whose
  // formulas do not compile has had its errors reported when it loaded)
  const compiler::CompiledSpec spec = compiler::CompileSpec(task, compiler::MakeLayout(task));
  std::vector<tuner::GoalPredicate> predicates;
  for (const compiler::CompiledGoal& goal : spec.goals) {
    std::string formula;
    for (const tasks::Goal& g : task.goals) {
      if (g.name == goal.name) formula = g.formula;
    }
    for (const std::shared_ptr<runtime::Program>& signal : goal.signals)
      predicates.push_back(
          {signal.get(), fmt::format("the success formula of {}: {}", goal.name, formula)});
  }
  return tuner::FormulaBounds(predicates);
}

void PlanTuning(const tasks::TaskSpec& task, const runtime::Program& program,
                const TuneConfig& config, const AssessOptions& assess, TuneRun* run) {
  tuner::SelectOptions select;
  select.roles = config.roles;
  select.explicit_params = config.params;
  select.factor = config.range;
  select.formula_bounds = SuccessFormulaBounds(task);
  run->error =
      tuner::SelectParams(program.params, task, select, &run->params, &run->fixed).message();
  run->plan = tuner::SelectionReport(run->params, run->fixed);
  if (!run->error.empty()) return;
  tuner::TuneOptions& options = run->options;
  if (!tuner::ParseSchedule(config.schedule, &options.schedule)) {
    run->error = "unknown schedule `" + config.schedule + "` (halving, full)";
    return;
  }
  if (!tuner::ParseAlgorithm(config.algorithm, &options.search.algorithm)) {
    run->error = "unknown algorithm `" + config.algorithm + "` (bobyqa, sbplx, cobyla, crs2, esch)";
    return;
  }
  options.budget = config.budget;
  options.seeds_per_point = config.train_seeds;
  options.starts = config.starts;
  // a rung's points at once on many ranks; one at a time alone (the same result)
  const dist::World* world = dist::CurrentWorld();
  options.batch_points = world != nullptr && world->size() > 1 ? 0 : 1;
  options.search.max_seconds = config.time_budget;
  // the assessment's seeds for the search; others, fixed, for the held-out comparison
  options.search_seeds = {assess.train_seed, assess.eval_seed};
  options.heldout_seeds = {assess.train_seed + 1000, assess.eval_seed + 500'000};
  AssessOptions& a = run->assess;
  a = assess;
  if (config.steps > 0) a.steps = config.steps;
  if (config.trials > 0) a.eval_trials = config.trials;
  // a full training: the steps asked for, or the task's; shorter ones still
  // run whole PPO iterations
  const base::Expected<rl::TaskPpoSettings> ppo = rl::ReadPpoConfig(task);
  if (!ppo) {
    run->error = ppo.error();
    return;
  }
  options.full_steps = a.steps > 0 ? a.steps : ppo->config.total_steps;
  options.step_multiple =
      std::max<int64_t>(1, static_cast<int64_t>(ppo->num_envs) * ppo->config.rollout_steps);
  run->error = options.Validate().message();
  if (!run->error.empty()) return;

  if (options.schedule == tuner::Schedule::kHalving) {
    const std::vector<int64_t> rungs = tuner::RungSteps(options);
    std::string lengths;
    for (size_t r = 0; r < rungs.size(); ++r) {
      lengths += fmt::format("{}{:.3g}M",
                             r == 0                  ? ""
                             : r + 1 == rungs.size() ? " and "
                                                     : ", ",
                             rungs[r] / 1e6);
    }
    run->plan += fmt::format(
        "search: successive halving, trainings of {} env steps (the best third of each length "
        "trained again at the next), for at most {} full trainings' worth of steps",
        lengths, config.budget);
  } else {
    run->plan += fmt::format(
        "search: {}{}, every evaluation a full training of {:.3g}M env steps, at most {} of them",
        config.algorithm,
        options.starts > 1 ? fmt::format(" from {} starts in lock-step", options.starts) : "",
        options.full_steps / 1e6, config.budget);
  }
  run->plan += "; then the untuned and the tuned reward once more on held-out seeds\n";
}

TuneRun TuneProgram(const tasks::TaskSpec& task, runtime::Program& program,
                    const compiler::SourceFile& source, const TuneConfig& config,
                    const AssessOptions& assess, const EnvFactory& make_env, const TuneLogFn& log,
                    const TuneLogFn& announce, const TuneItemMap& map) {
  TuneRun run;
  PlanTuning(task, program, config, assess, &run);
  if (!run.error.empty()) return run;
  if (announce) announce(run.plan);
  const tuner::TuneOptions& options = run.options;
  const AssessOptions& a = run.assess;
  run.summary =
      tuner::TuneBatch(run.params,
                       MakeBatchObjective(task, program, source, config.task_ref, config.constants,
                                          run.params, a, make_env, log, map),
                       options);
  run.summary.fixed = run.fixed;
  std::vector<runtime::Param> params = program.params;
  for (auto& p : params) p.value = p.original;
  for (size_t i = 0; i < run.params.size(); ++i)
    params[run.params[i].index].value = run.summary.tuned_values[i];
  run.tuned_text = compiler::RewriteParams(source, params);
  const bool tuned_task_constant =
      std::any_of(run.params.begin(), run.params.end(),
                  [](const tuner::TunableParam& p) { return p.task_constant; });
  if (tuned_task_constant) {
    std::vector<std::pair<std::string, double>> values;
    for (const runtime::Param& p : params) {
      if (p.task_constant) values.emplace_back(p.name, p.value);
    }
    run.tuned_constants = tasks::FormatConstantOverlay(
        task, values,
        fmt::format("Task constants tuned by `rewardc tune` for {}, beside tuned.py; the task "
                    "file is unchanged.\nUse them with --constants {}, e.g. `rewardc train "
                    "--task {} --reward tuned.py --constants {}`.",
                    task.id, kTunedConstantsFile, task.id, kTunedConstantsFile));
  }
  program.ResetParams();
  program.set_non_finite_policy(runtime::NonFinitePolicy::kReplaceWithZero);
  run.json = run.summary.ToJson();
  run.json["task"] = task.id;
  if (!run.tuned_constants.empty()) run.json["constants_overlay"] = kTunedConstantsFile;
  run.json["algorithm"] = config.algorithm;
  run.json["budget"] = config.budget;
  run.json["time_budget"] = config.time_budget;
  run.json["range"] = config.range;
  run.json["steps_per_training"] = options.full_steps;
  run.json["train_seeds"] = options.seeds_per_point;
  run.json["trials"] = a.eval_trials;
  run.json["search_seeds"] = {{"train", options.search_seeds.train_seed},
                              {"eval", options.search_seeds.eval_seed}};
  run.json["heldout_seeds"] = {{"train", options.heldout_seeds.train_seed},
                               {"eval", options.heldout_seeds.eval_seed}};
  run.json["objective"] =
      fmt::format("success_rate + {} * tanh(mean robustness)", options.robustness_weight);
  return run;
}

base::Status WriteTuneRun(const TuneRun& run, const std::string& folder) {
  base::Status written =
      base::WriteFileAtomic((fs::path(folder) / "tuned.py").string(), run.tuned_text);
  if (written && !run.tuned_constants.empty()) {
    written = base::WriteFileAtomic((fs::path(folder) / kTunedConstantsFile).string(),
                                    run.tuned_constants);
  }
  if (written) {
    written = base::WriteFileAtomic((fs::path(folder) / "history.csv").string(),
                                    run.summary.HistoryCsv());
  }
  // tune.json last: it marks the tuning as done
  if (written) written = WriteJson((fs::path(folder) / "tune.json").string(), run.json);
  return written;
}

std::string SelectionLine(const nlohmann::json& j) {
  if (!j.is_object()) return "";
  const nlohmann::json tuned = j.value("parameters", nlohmann::json::array());
  const nlohmann::json fixed = j.value("fixed", nlohmann::json::array());
  if (tuned.empty() && fixed.empty()) return "";
  auto at = [](const nlohmann::json& p) {
    if (p.value("task_constant", false))
      return fmt::format("the task's {} = {}", p.value("name", std::string()),
                         p.value("old", p.value("value", 0.0)));
    return fmt::format("{} at {}:{}", p.value("old", p.value("value", 0.0)), p.value("line", 0),
                       p.value("column", 0));
  };
  auto list = [](const std::vector<std::string>& xs) {
    std::string out;
    for (size_t i = 0; i < xs.size(); ++i)
      out += (i == 0 ? "" : i + 1 == xs.size() ? " and " : ", ") + xs[i];
    return out;
  };
  std::vector<std::string> names;
  for (const nlohmann::json& p : tuned) names.push_back(at(p));
  std::string out = fmt::format("The tuner searched {} constant{} ({})", tuned.size(),
                                tuned.size() == 1 ? "" : "s", list(names));
  if (fixed.empty()) return out + ".";
  // the literals kept, by reason; a long tail of plain constants only counted
  std::map<std::string, std::vector<std::string>> by_why;
  for (const nlohmann::json& f : fixed)
    by_why[f.value("why", std::string("role"))].push_back(at(f));
  std::vector<std::string> kept;
  auto add = [&](const char* why, const char* what, bool list_them) {
    auto it = by_why.find(why);
    if (it == by_why.end()) return;
    kept.push_back(list_them ? fmt::format("{} ({})", list(it->second), what)
                             : fmt::format("{} {}", it->second.size(), what));
  };
  add("goal_bound", "the task's goal bounds", true);
  add("same_product", "factors of a term whose weight was searched", true);
  add("role", "offsets, thresholds and other constants that are not weights", false);
  add("not_named", "literals not named for tuning", false);
  return out + " and kept " + list(kept) + " as written.";
}

std::string TuneFeedback(const nlohmann::json& j) {
  if (!j.is_object() || !j.contains("parameters")) return "";
  std::string changed;
  for (const nlohmann::json& p : j["parameters"]) {
    const double o = p.value("old", 0.0), n = p.value("new", 0.0);
    if (o == n) continue;
    if (p.value("task_constant", false)) {
      changed += fmt::format("- the task constant `{}` (a {} of the reward): {} -> {}\n",
                             p.value("name", std::string()),
                             p.value("role", std::string("constant")), o, n);
      continue;
    }
    changed += fmt::format("- the {} `{}` at line {}, column {}: {} -> {}\n",
                           p.value("role", std::string("constant")), p.value("name", std::string()),
                           p.value("line", 0), p.value("column", 0), o, n);
  }
  auto pct = [&](const char* key) {
    return j.contains(key) && j[key].is_number()
               ? fmt::format("{:.0f}%", 100 * j[key].get<double>())
               : std::string("failed");
  };
  std::string out = fmt::format(
      "\nAn automatic tuner then retrained this reward {} times with other constant values{}.\n",
      j.value("evaluations", 0),
      j.value("schedule", std::string()) == "halving"
          ? " (most trainings short, the most promising ones at full length)"
          : "");
  const std::string selection = SelectionLine(j);
  if (!selection.empty()) out += selection + "\n";
  if (changed.empty()) {
    out += "It found no better values than yours; the constants stay as they are.\n";
  } else {
    out += "It changed these constants (everything else unchanged):\n" + changed;
  }
  out += fmt::format(
      "On unseen seeds the success rate was {} with your constants and {} with the tuned ones.\n",
      pct("untuned_heldout_success_rate"), pct("tuned_heldout_success_rate"));
  if (!changed.empty())
    out +=
        "Take this into account: the balance between the terms matters more than their exact "
        "values.\n";
  return out;
}

}  // namespace rewardc::design
