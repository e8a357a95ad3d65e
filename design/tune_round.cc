#include "design/tune_round.h"

#include <algorithm>
#include <filesystem>

#include <fmt/format.h>

#include "base/files.h"
#include "compiler/rewrite.h"
#include "design/session.h"

namespace rewardc::design {

namespace fs = std::filesystem;

nlohmann::json TuneConfig::ToJson() const {
  return {{"enabled", enabled},         {"algorithm", algorithm}, {"budget", budget},
          {"time_budget", time_budget}, {"steps", steps},         {"trials", trials},
          {"params", params},           {"roles", roles}};
}

TuneConfig TuneConfig::FromJson(const nlohmann::json& j) {
  TuneConfig c;
  if (!j.is_object()) return c;
  c.enabled = j.value("enabled", c.enabled);
  c.algorithm = j.value("algorithm", c.algorithm);
  c.budget = j.value("budget", c.budget);
  c.time_budget = j.value("time_budget", c.time_budget);
  c.steps = j.value("steps", c.steps);
  c.trials = j.value("trials", c.trials);
  c.params = j.value("params", c.params);
  c.roles = j.value("roles", c.roles);
  return c;
}

tuner::Objective MakeTuneObjective(const tasks::TaskSpec& task, runtime::Program& program,
                                   const std::vector<tuner::TunableParam>& params,
                                   const AssessOptions& assess, const EnvFactory& make_env,
                                   const TuneLogFn& log) {
  return [&task, &program, params, assess, make_env, log](const std::vector<double>& values,
                                                          const tuner::Seeds& seeds) {
    tuner::Outcome out;
    program.ResetParams();
    for (size_t i = 0; i < params.size(); ++i) program.SetParam(params[i].index, values[i]);
    program.set_non_finite_policy(runtime::NonFinitePolicy::kFail);
    AssessOptions options = assess;
    options.train_seed = seeds.train_seed;
    options.eval_seed = seeds.eval_seed;
    options.quick.trials = 0;  // only the score counts here
    options.trace_trials = 0;
    Training training;
    const int64_t before = program.non_finite().cumulative;  // cumulative over the program's life
    out.error = TrainReward(task, program, options, make_env, &training);
    const int64_t nonfinite =
        std::max(training.summary.nonfinite_rewards, program.non_finite().cumulative - before);
    if (out.error.empty() && nonfinite > 0)
      out.error = fmt::format("{} non-finite rewards during training", nonfinite);
    eval::EvalReport report;
    if (out.error.empty())
      out.error = EvaluatePolicy(task, training.policy, options, make_env, &report);
    if (out.error.empty()) {
      out.ok = true;
      out.success_rate = report.success_rate;
      out.robustness = MeanRobustness(report);
    }
    if (log) {
      std::string v;
      for (size_t i = 0; i < values.size(); ++i) v += fmt::format("{}{}", i ? ", " : "", values[i]);
      log(out.ok
              ? fmt::format(
                    "  [{}] seeds {}/{}: success {:.0f} %, robustness {:.3f} ({:.0f} s training)",
                    v, seeds.train_seed, seeds.eval_seed, 100 * out.success_rate, out.robustness,
                    training.summary.wall_time_seconds)
              : fmt::format("  [{}] seeds {}/{}: failed: {}", v, seeds.train_seed, seeds.eval_seed,
                            out.error));
    }
    return out;
  };
}

TuneRun TuneProgram(const tasks::TaskSpec& task, runtime::Program& program,
                    const compiler::SourceFile& source, const TuneConfig& config,
                    const AssessOptions& assess, const EnvFactory& make_env, const TuneLogFn& log) {
  TuneRun run;
  tuner::SelectOptions select;
  select.roles = config.roles;
  select.explicit_params = config.params;
  run.error = tuner::SelectParams(program.params, task, select, &run.params);
  if (!run.error.empty()) return run;
  tuner::TuneOptions options;
  if (!tuner::ParseAlgorithm(config.algorithm, &options.search.algorithm)) {
    run.error = "unknown algorithm `" + config.algorithm + "` (bobyqa, sbplx, cobyla, crs2, esch)";
    return run;
  }
  options.search.max_evaluations = config.budget;
  options.search.max_seconds = config.time_budget;
  // the assessment's seeds for the search; others, fixed, for the held-out comparison
  options.search_seeds = {assess.train_seed, assess.eval_seed};
  options.heldout_seeds = {assess.train_seed + 1000, assess.eval_seed + 500'000};
  AssessOptions a = assess;
  if (config.steps > 0) a.steps = config.steps;
  if (config.trials > 0) a.eval_trials = config.trials;
  run.error = options.Validate();
  if (!run.error.empty()) return run;

  run.summary = tuner::Tune(
      run.params, MakeTuneObjective(task, program, run.params, a, make_env, log), options);
  std::vector<runtime::Param> params = program.params;
  for (auto& p : params) p.value = p.original;
  for (size_t i = 0; i < run.params.size(); ++i)
    params[run.params[i].index].value = run.summary.tuned_values[i];
  run.tuned_text = compiler::RewriteParams(source, params);
  program.ResetParams();
  program.set_non_finite_policy(runtime::NonFinitePolicy::kReplaceWithZero);
  run.json = run.summary.ToJson();
  run.json["task"] = task.id;
  run.json["algorithm"] = config.algorithm;
  run.json["budget"] = config.budget;
  run.json["time_budget"] = config.time_budget;
  run.json["steps_per_training"] = a.steps;
  run.json["trials"] = a.eval_trials;
  run.json["search_seeds"] = {{"train", options.search_seeds.train_seed},
                              {"eval", options.search_seeds.eval_seed}};
  run.json["heldout_seeds"] = {{"train", options.heldout_seeds.train_seed},
                               {"eval", options.heldout_seeds.eval_seed}};
  run.json["objective"] =
      fmt::format("success_rate + {} * tanh(mean robustness)", options.robustness_weight);
  return run;
}

std::string WriteTuneRun(const TuneRun& run, const std::string& folder) {
  std::string error =
      base::WriteFileAtomic((fs::path(folder) / "tuned.py").string(), run.tuned_text).message();
  if (error.empty())
    error =
        base::WriteFileAtomic((fs::path(folder) / "history.csv").string(), run.summary.HistoryCsv())
            .message();
  // tune.json last: it marks the tuning as done
  if (error.empty()) error = WriteJson((fs::path(folder) / "tune.json").string(), run.json);
  return error;
}

std::string TuneFeedback(const nlohmann::json& j) {
  if (!j.is_object() || !j.contains("parameters")) return "";
  std::string changed;
  for (const nlohmann::json& p : j["parameters"]) {
    const double o = p.value("old", 0.0), n = p.value("new", 0.0);
    if (o == n) continue;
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
      "\nAn automatic tuner then retrained this reward {} times with other constant values.\n",
      j.value("evaluations", 0));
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
