#include "design/loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>

#include <fmt/format.h>

#include "base/clock.h"
#include "base/files.h"
#include "base/lock_step.h"
#include "compiler/compile.h"
#include "compiler/render.h"
#include "design/prompt.h"
#include "design/tune_round.h"
#include "design/work.h"
#include "dist/dist.h"
#include "eval/report.h"
#include "report/report.h"
#include "rl/policy_file.h"
#include "runtime/native.h"

namespace rewardc::design {

namespace fs = std::filesystem;

namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();

nlohmann::json NumberOrNull(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

// The overall success rate and the mean goal robustness of an eval.json
// (a robustness written as null was -infinity).
void ScoresFromEvalJson(const nlohmann::json& j, double* success_rate, double* robustness) {
  *success_rate = j.value("success_rate", 0.0);
  double sum = 0.0;
  int n = 0;
  if (j.contains("goals") && j["goals"].is_array()) {
    for (const nlohmann::json& g : j["goals"]) {
      const nlohmann::json& r =
          g.contains("robustness_mean") ? g["robustness_mean"] : nlohmann::json(nullptr);
      sum += r.is_number() ? r.get<double>() : kNegInf;
      ++n;
    }
  }
  *robustness = n > 0 ? sum / n : 0.0;
}

// Whether a scores better than b: success rate first, then mean robustness.
bool Better(const RoundRecord& a, const RoundRecord& b) {
  if (a.success_rate != b.success_rate) return a.success_rate > b.success_rate;
  return a.robustness > b.robustness;
}

nlohmann::json ParamsJson(const runtime::Program& program) {
  nlohmann::json list = nlohmann::json::array();
  for (const runtime::Param& p : program.params) {
    list.push_back({{"name", p.name},
                    {"role", p.role},
                    {"value", p.value},
                    {"line", p.line},
                    {"column", p.column}});
  }
  return {{"params", list}, {"components", program.component_names()}};
}

// What became of a candidate's work item: its error ("" when it trained or
// its training was on disk already), and the seconds its evaluation took.
struct ItemOutcome {
  std::string error;
  double eval_seconds = 0.0;
  // with --train-seeds: the first seed's feedback (its evaluation's files
  // but feedback.txt are written; Assess adds what the seeds did), and the
  // errors of the other seeds (by seed index) whose items failed
  std::string feedback;
  std::map<int, std::string> seed_errors;
};

// A candidate's training seed k (0-based) and the folder it writes (the
// round folder for the first).
uint64_t TrainingSeed(const DesignConfig& config, int k) {
  return config.assess.train_seed + static_cast<uint64_t>(k);
}
fs::path SeedFolder(const fs::path& round_folder, const DesignConfig& config, int k) {
  return k == 0 ? round_folder : round_folder / fmt::format("seed-{}", TrainingSeed(config, k));
}

// A candidate's figures over its training seeds (seeds.json): each seed's
// success and robustness (a seed without an evaluation counts as 0 % and
// carries its error), the mean and worst success, the mean robustness over
// the seeds that evaluated, and whether every seed is `good`.
struct SeedStats {
  nlohmann::json json;
  double mean = 0.0, worst = 0.0, robustness = 0.0;
  std::vector<double> rates;
  bool all_good = true;
};

SeedStats StatsOverSeeds(const DesignConfig& config, const fs::path& folder,
                         const nlohmann::json& first_eval,
                         const std::map<int, std::string>& errors) {
  SeedStats st;
  nlohmann::json seeds = nlohmann::json::array();
  double robustness_sum = 0.0;
  int evaluated = 0;
  for (int k = 0; k < config.train_seeds; ++k) {
    const nlohmann::json eval_json =
        k == 0 ? first_eval : ReadJson((SeedFolder(folder, config, k) / "eval.json").string());
    nlohmann::json one = {{"seed", TrainingSeed(config, k)}};
    if (k > 0) one["folder"] = SeedFolder(folder, config, k).filename().string();
    double rate = 0.0;
    if (eval_json.is_object()) {
      double robustness = 0.0;
      ScoresFromEvalJson(eval_json, &rate, &robustness);
      one["success_rate"] = rate;
      one["robustness"] = NumberOrNull(robustness);
      one["verdict"] = eval_json.value("verdict", "bad");
      st.all_good = st.all_good && one["verdict"] == "good";
      robustness_sum += robustness;
      ++evaluated;
    } else {
      const auto it = errors.find(k);
      one["success_rate"] = 0.0;
      one["error"] = it != errors.end() ? it->second : std::string("no evaluation");
      st.all_good = false;
    }
    st.rates.push_back(rate);
    seeds.push_back(std::move(one));
  }
  for (double r : st.rates) st.mean += r / static_cast<double>(st.rates.size());
  st.worst = st.rates.empty() ? 0.0 : *std::min_element(st.rates.begin(), st.rates.end());
  st.robustness = evaluated > 0 ? robustness_sum / evaluated : kNegInf;
  st.json = {{"ranked_by", "mean_success_rate"},
             {"seeds", seeds},
             {"mean_success_rate", st.mean},
             {"worst_success_rate", st.worst},
             {"mean_robustness", NumberOrNull(st.robustness)},
             {"all_good", st.all_good}};
  return st;
}

// What the model is told about the seeds, after the first seed's feedback.
std::string SeedsFeedback(const SeedStats& st) {
  std::string each;
  for (const nlohmann::json& s : st.json["seeds"]) {
    each += fmt::format("{}{} (seed {})", each.empty() ? "" : ", ",
                        s.contains("error")
                            ? std::string("failed")
                            : fmt::format("{:.0f}%", 100 * s.value("success_rate", 0.0)),
                        s.value("seed", uint64_t{0}));
  }
  return fmt::format(
      "\nThe report above is the first of {} trainings of this reward with different seeds. "
      "Success rate per seed: {}; mean {:.0f}%, worst {:.0f}%. Rewards are ranked by the mean "
      "over seeds; a failed training counts as 0%.\n",
      st.rates.size(), each, 100 * st.mean, 100 * st.worst);
}

// Everything one round needs besides its request.
struct Loop {
  const tasks::TaskSpec& task;
  llm::ChatClient& client;
  const DesignConfig& config;
  const EnvFactory& make_env;
  std::string dir;
  LogFn log;
  DesignResult result;

  void Log(const std::string& line) const {
    if (log) log(line);
  }

  // Records why the loop stops; returns false for the caller to return.
  bool Fail(std::string error) {
    result.error = std::move(error);
    return false;
  }

  // result.json, then report.html (a report that cannot be written is only
  // a warning: the session itself is intact)
  base::Status WriteResult() {
    base::Status written =
        WriteJson((fs::path(dir) / "result.json").string(), result.ToJson(task.id));
    if (!written) return written;
    if (base::Status report = report::WriteReport(dir); !report) {
      Log("warning: no report.html: " + report.message());
    }
    return base::Status::Ok();
  }

  // Gets the answer to request: from answer.txt, or by asking the model.
  // Returns false (with result.error set) when the model fails.
  bool Answer(const llm::ChatRequest& request, const fs::path& folder, RoundRecord* r,
              std::string* answer) {
    const std::string answer_path = (folder / "answer.txt").string();
    if (base::Expected<std::string> cached = base::ReadFile(answer_path)) {
      *answer = std::move(*cached);
      const llm::ChatResponse recorded =
          ResponseFromJson(ReadJson((folder / "usage.json").string()), "");
      r->usage = recorded.usage;
      r->llm_seconds = recorded.seconds;
      r->reused_answer = true;
      return true;
    }
    base::Status written = WriteJson((folder / "prompt.json").string(), ToJson(request));
    if (!written) return Fail(written.message());
    const auto start = std::chrono::steady_clock::now();
    llm::ChatResult reply = client.Complete(request);
    ++result.llm_calls;
    if (!reply) {
      return Fail("the language model did not answer round " + std::to_string(r->round) + ": " +
                  reply.error().message);
    }
    llm::ChatResponse response = std::move(reply).value();
    if (response.seconds <= 0) response.seconds = base::SecondsSince(start);
    r->usage = response.usage;
    r->llm_seconds = response.seconds;
    // usage first: answer.txt is what marks the request as answered
    written = WriteJson((folder / "usage.json").string(), ToJson(response));
    if (written) written = base::WriteFileAtomic(answer_path, response.content);
    if (!written) return Fail(written.message());
    *answer = std::move(response.content);
    return true;
  }

  // A training's files; summary.json last: with policy.bin it marks the
  // training as done.
  base::Status WriteTraining(const fs::path& folder, const rl::TrainSummary& summary,
                             int64_t planned_steps, double seconds,
                             const std::vector<uint8_t>& policy, const std::string& curve_csv) {
    return WriteTraining(folder, summary.ToJson(), summary, planned_steps, seconds, policy,
                         curve_csv, config.assess.train_seed);
  }
  // the same, with the summary's JSON as a work item sent it
  base::Status WriteTraining(const fs::path& folder, nlohmann::json j,
                             const rl::TrainSummary& summary, int64_t planned_steps, double seconds,
                             const std::vector<uint8_t>& policy, const std::string& curve_csv,
                             uint64_t seed) {
    j["task"] = task.id;
    j["seed"] = seed;
    j["planned_steps"] = planned_steps;
    j["design_train_seconds"] = seconds;
    j["reward_notes"] = eval::RewardNotes(summary);
    base::Status written = base::WriteFileAtomic((folder / "policy.bin").string(),
                                                 std::string(policy.begin(), policy.end()));
    if (written) written = base::WriteFileAtomic((folder / "curve.csv").string(), curve_csv);
    if (written) written = WriteJson((folder / "summary.json").string(), j);
    return written;
  }

  // An evaluation's files; feedback.txt last: with eval.json it marks the
  // evaluation as done; the traces are for the report only, one line of
  // JSON.
  static base::Status WriteEvaluation(const fs::path& folder, const nlohmann::json& eval_json,
                                      const nlohmann::json& trials, const std::string& feedback) {
    base::Status written = WriteEvaluationData(folder, eval_json, trials);
    if (written) written = base::WriteFileAtomic((folder / "feedback.txt").string(), feedback);
    return written;
  }
  // the same without feedback.txt
  static base::Status WriteEvaluationData(const fs::path& folder, const nlohmann::json& eval_json,
                                          const nlohmann::json& trials) {
    base::Status written = base::WriteFileAtomic(
        (folder / "trials.json").string(),
        trials.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
    if (written) written = WriteJson((folder / "eval.json").string(), eval_json);
    return written;
  }

  // Trains (or reloads) and evaluates (or reloads) a compiled reward.
  // Returns false (with result.error set) on failures that stop the loop.
  // With --train-seeds, item (the first seed's work item, when it ran in
  // this run) holds that seed's feedback and the other seeds' errors.
  // map: how the tuning's work items run (Tune).
  bool Assess(runtime::Program& program, const compiler::SourceFile& source, const fs::path& folder,
              RoundRecord* r, const ItemOutcome* item = nullptr, const TuneItemMap& map = {}) {
    const std::string policy_path = (folder / "policy.bin").string();
    const std::string summary_path = (folder / "summary.json").string();
    rl::Policy policy;
    rl::TrainSummary summary;
    bool have_training = false;
    if (base::FileExists(policy_path) && base::FileExists(summary_path)) {
      const nlohmann::json j = ReadJson(summary_path);
      base::Expected<rl::TrainSummary> recorded =
          j.is_discarded() ? base::Unexpected("unreadable") : rl::TrainSummary::FromJson(j);
      base::Expected<rl::Policy> loaded =
          recorded ? rl::LoadPolicy(policy_path) : base::Unexpected("not read");
      have_training = recorded && loaded;
      if (have_training) {
        summary = std::move(recorded).value();
        policy = std::move(loaded).value();
      }
      r->reused_training = have_training;
      if (have_training) r->train_seconds = j.value("design_train_seconds", 0.0);
    }
    if (!have_training) {
      Log(fmt::format("round {} ({}): training ...", r->round, r->kind));
      const auto start = std::chrono::steady_clock::now();
      base::Expected<Training> trained = TrainReward(task, program, config.assess, make_env);
      if (!trained) return Fail("round " + std::to_string(r->round) + ": " + trained.error());
      Training& t = *trained;
      ++result.trainings;
      r->train_seconds = base::SecondsSince(start);
      if (const base::Status written =
              WriteTraining(folder, t.summary, t.planned_steps, r->train_seconds,
                            rl::SerializePolicy(t.policy), t.curve_csv);
          !written)
        return Fail(written.message());
      policy = std::move(t.policy);
      summary = std::move(t.summary);
    }
    const std::string eval_path = (folder / "eval.json").string();
    const std::string feedback_path = (folder / "feedback.txt").string();
    nlohmann::json eval_json = ReadJson(eval_path);
    base::Expected<std::string> feedback = base::ReadFile(feedback_path);
    const bool seeds = config.train_seeds > 1;
    static const std::map<int, std::string> kNoErrors;
    const std::map<int, std::string>& seed_errors = item != nullptr ? item->seed_errors : kNoErrors;
    // with --train-seeds: seeds.json, then what the seeds did after the feedback
    const auto add_seeds = [&](std::string* text) {
      if (!seeds) return base::Status::Ok();
      const SeedStats st = StatsOverSeeds(config, folder, eval_json, seed_errors);
      *text += SeedsFeedback(st);
      return WriteJson((folder / "seeds.json").string(), st.json);
    };
    if (!eval_json.is_discarded() && !feedback && item != nullptr && !item->feedback.empty()) {
      // the first seed's item evaluated the policy; its feedback waited for the other seeds
      std::string text = item->feedback;
      base::Status written = add_seeds(&text);
      if (written) written = base::WriteFileAtomic(feedback_path, text);
      if (!written) return Fail(written.message());
      feedback = std::move(text);
    }
    if (eval_json.is_discarded() || !feedback) {
      const auto start = std::chrono::steady_clock::now();
      base::Expected<eval::EvalReport> evaluated =
          EvaluatePolicy(task, policy, config.assess, make_env);
      if (!evaluated) return Fail("round " + std::to_string(r->round) + ": " + evaluated.error());
      const eval::EvalReport& report = *evaluated;
      r->eval_seconds = base::SecondsSince(start);
      eval_json = eval::ToJson(report);
      feedback = eval::RenderFeedback(report, task, &summary);
      if (config.tune.enabled && !Tune(program, source, folder, r, &*feedback, map)) return false;
      base::Status written = add_seeds(&*feedback);
      if (written)
        written = WriteEvaluation(folder, eval_json, eval::TrialsToJson(report), *feedback);
      if (!written) return Fail(written.message());
    }
    r->evaluated = true;
    ScoresFromEvalJson(eval_json, &r->success_rate, &r->robustness);
    r->verdict = eval_json.value("verdict", "bad");
    if (seeds) {
      // ranked by the mean over seeds, good only when every seed is
      const SeedStats st = StatsOverSeeds(config, folder, eval_json, seed_errors);
      r->train_seeds = config.train_seeds;
      r->success_rate = st.mean;
      r->robustness = st.robustness;
      r->worst_success_rate = st.worst;
      r->seed_success_rates = st.rates;
      r->verdict = st.all_good ? "good" : "bad";
    }
    return true;
  }

  // `--tune`: tunes the round's reward (or reads tune.json when it is there)
  // and adds what the tuner changed to the feedback. Returns false (with
  // result.error set) on a failure to write; a reward the tuner cannot work
  // on (no weights, say) only gets a note. map: how its work items run
  // (default: dist::Map).
  bool Tune(runtime::Program& program, const compiler::SourceFile& source, const fs::path& folder,
            RoundRecord* r, std::string* feedback, const TuneItemMap& map) {
    const std::string tune_path = (folder / "tune.json").string();
    nlohmann::json tune_json = ReadJson(tune_path);
    if (tune_json.is_discarded()) {
      Log(fmt::format("round {} ({}): tuning ...", r->round, r->kind));
      TuneConfig tune = config.tune;
      tune.train_seeds = config.train_seeds;  // the points scored as the candidates are
      tune.task_ref = config.task.empty() ? task.id : config.task;
      const TuneRun run =
          TuneProgram(task, program, source, tune, config.assess, make_env, log, {}, map);
      if (!run.error.empty()) {
        Log(fmt::format("round {} ({}): not tuned: {}", r->round, r->kind, run.error));
        return true;
      }
      result.trainings += run.summary.evaluations() + (run.summary.incumbent > 0 ? 2 : 1);
      if (base::Status written = WriteTuneRun(run, folder.string()); !written) {
        return Fail(written.message());
      }
      tune_json = run.json;
    }
    *feedback += TuneFeedback(tune_json);
    return true;
  }

  // One request, its answer and its compilation. Returns false when the
  // loop must stop. On return, *diagnostics holds the rendered compiler
  // output (when it failed to compile), *answer the raw answer and
  // *compiled the compiled reward (r->compiled says whether there is one).
  bool Front(RoundRecord* r, const llm::ChatRequest& request, std::string* answer,
             std::string* diagnostics, compiler::Compiled* compiled) {
    const fs::path folder = fs::path(dir) / RoundFolderName(r->round, r->kind);
    r->folder = folder.filename().string();
    std::error_code ec;
    fs::create_directories(folder, ec);
    if (ec) return Fail("cannot create `" + folder.string() + "`: " + ec.message());
    if (!Answer(request, folder, r, answer)) return false;

    // compile: the answer is only ever parsed and checked, never run
    const auto compile_start = std::chrono::steady_clock::now();
    *compiled = compiler::Compile("answer", *answer, task);
    const compiler::FrontEnd& fe = compiled->front_end;
    r->compile_seconds = base::SecondsSince(compile_start);
    r->errors = fe.sink.error_count();
    r->warnings = fe.sink.warning_count();
    r->reward = ExtractedCode(fe.source->code(), &r->reward_first_line);
    base::Status written = base::WriteFileAtomic((folder / "reward.py").string(), r->reward);
    if (written) {
      written = WriteJson((folder / "diagnostics.json").string(),
                          compiler::RenderJson(*fe.source, fe.sink.diagnostics()));
    }
    if (written && compiled->program)
      written = WriteJson((folder / "params.json").string(), ParamsJson(*compiled->program));
    if (!written) return Fail(written.message());
    if (compiled->program) {
      r->compiled = true;
      return true;
    }
    bool no_code = false;
    for (const compiler::Diagnostic& d : fe.sink.diagnostics()) {
      no_code = no_code || std::string_view(compiler::Info(d.code).id) == "E0016";
    }
    r->message =
        no_code ? "the answer holds no reward code; counted as a failed attempt"
                : fmt::format("does not compile: {}", compiler::Summary(r->errors, r->warnings));
    *diagnostics = compiler::RenderText(*fe.source, fe.sink.diagnostics());
    if (r->errors == 0) *diagnostics += "error: the reward could not be compiled\n";
    if (no_code) r->reward.clear();
    return true;
  }

  // What follows a compiled round's training: its evaluation (read from the
  // folder when a work item wrote it), tuning with --tune, the message. A
  // work item that failed (item.error) leaves the round compiled but not
  // evaluated, with the error as its message. Returns false when the loop
  // must stop. map: how a tuning's work items run (Tune).
  bool Back(RoundRecord* r, compiler::Compiled& compiled, const ItemOutcome& item,
            const TuneItemMap& map = {}) {
    const fs::path folder = fs::path(dir) / r->folder;
    if (!item.error.empty()) {
      r->message = "training failed: " + item.error;
      return true;
    }
    r->eval_seconds = item.eval_seconds;
    if (config.assess.native) {
      const runtime::NativeResult built = runtime::AttachNative(*compiled.program);
      if (!built.warning.empty()) Log("warning: " + built.warning);
      if (!built.ok) Log("warning: no native kernel, the reward stays interpreted: " + built.error);
    }
    if (!Assess(*compiled.program, *compiled.front_end.source, folder, r, &item, map)) return false;
    const std::string success =
        r->train_seeds > 1
            ? fmt::format("success mean {:.0f}%, worst {:.0f}% over {} seeds",
                          100 * r->success_rate, 100 * r->worst_success_rate, r->train_seeds)
            : fmt::format("success {:.0f}%", 100 * r->success_rate);
    r->message = fmt::format("compiled{}; {} ({})",
                             r->warnings > 0 ? " with " + compiler::Summary(0, r->warnings) : "",
                             success, r->verdict);
    return true;
  }

  // Back for every compiled candidate of an iteration with --tune, their
  // tunings' batches merged: each candidate's Back runs on a task of a
  // base::LockStep (one at a time, in candidate order), and each round of
  // the lock-step runs the work items every tuning asked for as one
  // dist::Map, so the ranks train points of several candidates at once.
  // Each tuning sees the outcomes of its own items only, so its tune.json
  // is the one the candidate-by-candidate loop writes. (*backs)[k] is
  // candidate k's record after Back, (*went_on)[k] what Back returned.
  void BackTogether(const std::vector<int>& indices, std::vector<compiler::Compiled>& compiled,
                    const std::vector<ItemOutcome>& outcomes, std::vector<RoundRecord>* backs,
                    std::vector<char>* went_on) {
    struct Batch {
      const std::vector<nlohmann::json>* items = nullptr;
      const dist::Runner* run_here = nullptr;
    };
    using Results = std::vector<base::Expected<nlohmann::json>>;
    const size_t n = indices.size();
    backs->assign(n, RoundRecord{});
    went_on->assign(n, 0);
    base::LockStep<Batch, Results> lock_step(n);
    lock_step.Run(
        [&](size_t k) {
          RoundRecord r = result.rounds[indices[k]];
          const TuneItemMap map = [&lock_step, k](const std::vector<nlohmann::json>& items,
                                                  const dist::Runner& run_here) {
            return lock_step.Ask(k, Batch{&items, &run_here});
          };
          (*went_on)[k] = Back(&r, compiled[k], outcomes[k], map) ? 1 : 0;
          (*backs)[k] = std::move(r);
        },
        [&](const std::vector<size_t>& tasks, std::vector<Batch>& batches) {
          // one list of every tuning's items, in candidate order; item i is batch owner[i]'s
          std::vector<nlohmann::json> items;
          std::vector<size_t> owner;
          for (size_t b = 0; b < batches.size(); ++b) {
            for (const nlohmann::json& item : *batches[b].items) {
              items.push_back(item);
              owner.push_back(b);
            }
          }
          if (tasks.size() > 1)
            Log(fmt::format("tuning {} candidates together: {} trainings", tasks.size(),
                            items.size()));
          const Results merged = dist::MapIndexed(items, [&](size_t i, const nlohmann::json& item) {
            return (*batches[owner[i]].run_here)(item);
          });
          std::vector<Results> answers(batches.size());
          for (size_t i = 0; i < merged.size(); ++i) answers[owner[i]].push_back(merged[i]);
          return answers;
        });
  }

  // A round's last files: timings.json, then round.json. Returns false when
  // the loop must stop.
  bool Finish(RoundRecord* r) {
    const fs::path folder = fs::path(dir) / r->folder;
    nlohmann::json timings = {{"llm_seconds", r->llm_seconds},
                              {"compile_seconds", r->compile_seconds},
                              {"train_seconds", r->train_seconds},
                              {"eval_seconds", r->eval_seconds}};
    base::Status written = WriteJson((folder / "timings.json").string(), timings);
    if (written) written = WriteJson((folder / "round.json").string(), r->ToJson());
    if (!written) return Fail(written.message());
    Log(fmt::format("round {} ({}){}: {}", r->round, r->kind,
                    r->reused_answer ? " [recorded answer]" : "", r->message));
    return true;
  }

  // The trainings (and, without --tune, evaluations) of an iteration's
  // compiled candidates whose training is not in their folder yet, as work
  // items (dist/dist.h): on the MPI ranks under mpirun, one after another
  // here otherwise. Each result's files are written (atomically) as it
  // arrives, so a resumed session reruns only the items in flight. Returns
  // each candidate's outcome.
  std::vector<ItemOutcome> TrainCandidates(const std::vector<const RoundRecord*>& rounds,
                                           const std::vector<const std::string*>& answers) {
    std::vector<ItemOutcome> outcomes(rounds.size());
    std::vector<nlohmann::json> items;
    std::vector<std::pair<size_t, int>> which;  // items[i] trains rounds[first] with seed second
    for (size_t k = 0; k < rounds.size(); ++k) {
      const fs::path round_folder = fs::path(dir) / rounds[k]->folder;
      for (int seed = 0; seed < config.train_seeds; ++seed) {
        const fs::path folder = SeedFolder(round_folder, config, seed);
        const bool trained = base::FileExists((folder / "policy.bin").string()) &&
                             base::FileExists((folder / "summary.json").string());
        // the other seeds are done once evaluated too (the first seed's
        // evaluation is Assess's)
        if (trained && (seed == 0 || base::FileExists((folder / "feedback.txt").string())))
          continue;
        AssessItem item;
        item.task = config.task.empty() ? task.id : config.task;
        item.reward_name = "answer";
        item.reward = *answers[k];
        item.options = config.assess;
        item.options.train_seed = TrainingSeed(config, seed);
        // the tuner needs the program: with --tune the first seed's
        // evaluation runs here
        item.evaluate = seed > 0 || !config.tune.enabled;
        items.push_back(ToJson(item));
        which.emplace_back(k, seed);
      }
    }
    if (items.empty()) return outcomes;
    const dist::World* world = dist::CurrentWorld();
    size_t candidates = 0;  // with a training to run (a resumed round may have some done)
    for (size_t i = 0; i < which.size(); ++i)
      candidates += i == 0 || which[i].first != which[i - 1].first ? 1 : 0;
    Log(fmt::format(
        "training {} candidate{}{}{} ...", candidates, candidates == 1 ? "" : "s",
        config.train_seeds > 1
            ? fmt::format(" of {} training seeds ({} training{} to run)", config.train_seeds,
                          items.size(), items.size() == 1 ? "" : "s")
            : "",
        world != nullptr && world->size() > 1 ? fmt::format(" on {} ranks", world->size()) : ""));
    const auto on_result = [&](size_t i, const base::Expected<nlohmann::json>& item_result) {
      const auto [k, seed] = which[i];
      const RoundRecord& r = *rounds[k];
      base::Expected<AssessOutput> out =
          item_result ? AssessOutputFromJson(*item_result)
                      : base::Expected<AssessOutput>(base::Unexpected(item_result.error()));
      base::Expected<rl::TrainSummary> parsed =
          out ? rl::TrainSummary::FromJson(out->summary)
              : base::Expected<rl::TrainSummary>(base::Unexpected(out.error()));
      if (!parsed) {
        if (seed == 0) {
          outcomes[k].error = parsed.error();
        } else {
          outcomes[k].seed_errors[seed] = parsed.error();
        }
        Log(fmt::format("round {} ({}){}: training failed: {}", r.round, r.kind,
                        seed > 0 ? fmt::format(", seed {}", TrainingSeed(config, seed)) : "",
                        parsed.error()));
        return;
      }
      const rl::TrainSummary& summary = *parsed;
      ++result.trainings;
      const fs::path folder = SeedFolder(fs::path(dir) / r.folder, config, seed);
      std::error_code ec;
      fs::create_directories(folder, ec);
      base::Status written =
          WriteTraining(folder, out->summary, summary, out->planned_steps, out->train_seconds,
                        out->policy, out->curve_csv, TrainingSeed(config, seed));
      if (written.ok() && out->evaluated) {
        if (seed == 0 && config.train_seeds > 1) {
          // feedback.txt waits for the other seeds (Assess)
          written = WriteEvaluationData(folder, out->eval, out->trials);
          outcomes[k].feedback = out->feedback;
        } else {
          written = WriteEvaluation(folder, out->eval, out->trials, out->feedback);
        }
      }
      if (!written.ok() && result.ok()) result.error = written.message();
      if (seed == 0) outcomes[k].eval_seconds = out->eval_seconds;
    };
    dist::Map(
        items, [&](const nlohmann::json& item) { return RunWorkItem(item, &task, make_env); },
        on_result);
    return outcomes;
  }
};

}  // namespace

std::string ExtractedCode(const std::string& code_mask, int* first_line) {
  std::vector<std::string> lines;
  std::istringstream in(code_mask);
  for (std::string line; std::getline(in, line);) {
    while (!line.empty() && (line.back() == ' ' || line.back() == '\t' || line.back() == '\r'))
      line.pop_back();
    lines.push_back(std::move(line));
  }
  size_t first = 0, last = lines.size();
  while (first < last && lines[first].empty()) ++first;
  while (last > first && lines[last - 1].empty()) --last;
  if (first_line != nullptr) *first_line = static_cast<int>(first) + 1;
  std::string out;
  for (size_t i = first; i < last; ++i) out += lines[i] + "\n";
  return out;
}

nlohmann::json RoundRecord::ToJson() const {
  nlohmann::json j = {
      {"round", round},
      {"iteration", iteration},
      {"candidate", candidate},
      {"kind", kind},
      {"folder", folder},
      {"errors", errors},
      {"warnings", warnings},
      {"message", message},
      {"reward_first_line", reward_first_line},
      {"compiled", compiled},
      {"evaluated", evaluated},
      {"tokens", {{"prompt", usage.prompt_tokens}, {"completion", usage.completion_tokens}}}};
  j["success_rate"] = evaluated ? nlohmann::json(success_rate) : nlohmann::json(nullptr);
  j["robustness"] = evaluated ? NumberOrNull(robustness) : nlohmann::json(nullptr);
  j["verdict"] = evaluated ? nlohmann::json(verdict) : nlohmann::json(nullptr);
  if (train_seeds > 1) {
    // success_rate above is the mean over these seeds
    j["train_seeds"] = train_seeds;
    j["worst_success_rate"] = evaluated ? nlohmann::json(worst_success_rate) : nlohmann::json();
    j["seed_success_rates"] = evaluated ? nlohmann::json(seed_success_rates) : nlohmann::json();
  }
  return j;
}

nlohmann::json DesignResult::ToJson(const std::string& task) const {
  nlohmann::json rounds_json = nlohmann::json::array();
  for (const RoundRecord& r : rounds) rounds_json.push_back(r.ToJson());
  const RoundRecord* b = best_round();
  nlohmann::json j = {{"task", task},
                      {"stop_reason", stop_reason},
                      {"error", error},
                      {"rounds", rounds_json},
                      {"tokens",
                       {{"prompt", tokens.prompt_tokens},
                        {"completion", tokens.completion_tokens},
                        {"total", tokens.total()}}},
                      {"llm_calls_this_run", llm_calls},
                      {"trainings_this_run", trainings}};
  j["best_round"] = b ? nlohmann::json(b->round) : nlohmann::json(nullptr);
  j["best_folder"] = b ? nlohmann::json(b->folder) : nlohmann::json(nullptr);
  j["best_success_rate"] = b ? nlohmann::json(b->success_rate) : nlohmann::json(nullptr);
  j["best_robustness"] = b ? NumberOrNull(b->robustness) : nlohmann::json(nullptr);
  j["best_reward"] = b ? nlohmann::json(b->reward) : nlohmann::json(nullptr);
  j["best_eval"] = best_eval;
  j["ranked_by"] = ranked_by;
  if (b != nullptr && b->train_seeds > 1) j["best_worst_success_rate"] = b->worst_success_rate;
  return j;
}

std::string DesignResult::Table() const {
  std::string s = fmt::format("{:>5}  {:<8} {:>4} {:>4}  {:>6}  {:>8}  {:>10}  {}\n", "round",
                              "kind", "iter", "cand", "errors", "success", "robustness", "note");
  for (size_t i = 0; i < rounds.size(); ++i) {
    const RoundRecord& r = rounds[i];
    const std::string robust = r.evaluated ? fmt::format("{:.3g}", r.robustness) : "-";
    const std::string success =
        !r.evaluated ? "-"
        : r.train_seeds > 1
            ? fmt::format("{:.0f}%/{:.0f}%", 100 * r.success_rate, 100 * r.worst_success_rate)
            : fmt::format("{:.0f}%", 100 * r.success_rate);
    s += fmt::format("{:>5}  {:<8} {:>4} {:>4}  {:>6}  {:>8}  {:>10}  {}{}\n", r.round, r.kind,
                     r.iteration, r.candidate, r.errors, success, robust, r.message,
                     static_cast<int>(i) == best ? "  <- best" : "");
  }
  return s;
}

DesignResult RunDesign(const tasks::TaskSpec& task, llm::ChatClient& client,
                       const DesignConfig& config, const EnvFactory& make_env,
                       const std::string& session_dir, const LogFn& log) {
  Loop loop{task, client, config, make_env, session_dir, log, {}};
  DesignResult& result = loop.result;
  result.ranked_by =
      config.train_seeds > 1
          ? fmt::format(
                "mean success rate over {} training seeds, then mean robustness (the "
                "worst seed is shown beside it)",
                config.train_seeds)
          : "success rate, then mean robustness";
  // a killed run may have left temporary files of the step in flight: that
  // step is redone, so they go
  std::error_code ec;
  for (const auto& entry : fs::recursive_directory_iterator(session_dir, ec)) {
    if (entry.is_regular_file() && base::IsTemporaryName(entry.path().filename().string())) {
      fs::remove(entry.path(), ec);
    }
  }
  // the configuration, once: a resumed session keeps the one it started with
  const std::string session_path = (fs::path(session_dir) / "session.json").string();
  if (!base::FileExists(session_path)) {
    nlohmann::json j = ToJson(config);
    j["task_id"] = task.id;
    result.error = WriteJson(session_path, j).message();
    if (!result.error.empty()) {
      result.stop_reason = "error";
      return result;
    }
  }

  std::vector<HistoryEntry> history;  // the best evaluated candidate of each iteration
  int round = 0;
  result.stop_reason = "max_iterations";
  for (int iteration = 0; iteration <= config.iterations && result.ok(); ++iteration) {
    // the request of this iteration: zero-shot, or the feedback so far
    const bool refine = !history.empty();
    const std::vector<llm::Message> base =
        refine ? RefineMessages(task, history, config.history_window) : InitialMessages(task);
    int best_here = -1;
    // first every candidate's request (and repairs) until it compiles, then
    // their trainings together (TrainCandidates), then each one's rest in order
    std::vector<int> compiled_rounds;  // indices into result.rounds
    std::vector<std::string> compiled_answers;
    std::vector<compiler::Compiled> compiled_rewards;
    for (int candidate = 0; candidate < config.samples && result.ok(); ++candidate) {
      std::vector<llm::Message> messages = base;
      std::string kind = refine ? "refine" : "initial";
      for (int attempt = 0; attempt <= config.repairs; ++attempt) {
        RoundRecord r;
        r.round = ++round;
        r.iteration = iteration;
        r.candidate = candidate;
        r.kind = kind;
        llm::ChatRequest request;
        request.messages = messages;
        request.temperature = config.temperature;
        request.max_tokens = config.max_tokens;
        request.seed = static_cast<int64_t>(config.llm_seed) + round;
        std::string answer, diagnostics;
        compiler::Compiled compiled;
        bool went_on = loop.Front(&r, request, &answer, &diagnostics, &compiled);
        if (went_on && !r.compiled) went_on = loop.Finish(&r);
        if (r.folder.empty()) break;
        if (!went_on && !r.reused_answer && answer.empty()) break;  // no answer: nothing to record
        result.tokens.prompt_tokens += r.usage.prompt_tokens;
        result.tokens.completion_tokens += r.usage.completion_tokens;
        result.rounds.push_back(r);
        const int index = static_cast<int>(result.rounds.size()) - 1;
        if (const base::Status written = loop.WriteResult(); !written && result.ok()) {
          result.error = written.message();  // result.json and report.html after every round
        }
        if (!went_on) break;
        if (r.compiled) {
          compiled_rounds.push_back(index);
          compiled_answers.push_back(std::move(answer));
          compiled_rewards.push_back(std::move(compiled));
          break;
        }
        if (attempt == config.repairs) {
          loop.Log(
              fmt::format("candidate {} of iteration {}: no compiling reward after {} repair{}",
                          candidate, iteration, config.repairs, config.repairs == 1 ? "" : "s"));
          break;
        }
        messages = RepairMessages(messages, answer, diagnostics);
        kind = "repair";
      }
      const base::Status written = loop.WriteResult();
      if (!written && result.ok()) result.error = written.message();
    }
    if (!result.ok()) break;
    std::vector<const RoundRecord*> to_train;
    std::vector<const std::string*> answers;
    for (size_t k = 0; k < compiled_rounds.size(); ++k) {
      to_train.push_back(&result.rounds[compiled_rounds[k]]);
      answers.push_back(&compiled_answers[k]);
    }
    const std::vector<ItemOutcome> outcomes = loop.TrainCandidates(to_train, answers);
    std::vector<RoundRecord> backs;
    std::vector<char> back_went_on;
    if (config.tune.enabled && compiled_rounds.size() > 1)
      loop.BackTogether(compiled_rounds, compiled_rewards, outcomes, &backs, &back_went_on);
    for (size_t k = 0; k < compiled_rounds.size() && result.ok(); ++k) {
      const int index = compiled_rounds[k];
      RoundRecord r = result.rounds[index];
      bool went_on = true;
      if (!backs.empty()) {
        r = backs[k];  // evaluated and tuned together with the others (BackTogether)
        went_on = back_went_on[k] != 0;
      } else {
        went_on = loop.Back(&r, compiled_rewards[k], outcomes[k]);
      }
      if (went_on) went_on = loop.Finish(&r);
      result.rounds[index] = r;
      if (const base::Status written = loop.WriteResult(); !written && result.ok()) {
        result.error = written.message();
      }
      if (!went_on) break;
      if (r.evaluated) {
        if (best_here < 0 || Better(r, result.rounds[best_here])) best_here = index;
        if (result.best < 0 || Better(r, result.rounds[result.best])) {
          result.best = index;
          result.best_eval = ReadJson((fs::path(session_dir) / r.folder / "eval.json").string());
        }
      }
    }
    if (!result.ok()) break;
    if (best_here >= 0) {
      const RoundRecord& b = result.rounds[best_here];
      const base::Expected<std::string> feedback =
          base::ReadFile((fs::path(session_dir) / b.folder / "feedback.txt").string());
      history.push_back({iteration, b.reward, feedback.ok() ? *feedback : std::string()});
    }
    if (result.best >= 0 && result.rounds[result.best].verdict == "good") {
      result.stop_reason = "good";
      break;
    }
  }
  if (!result.ok()) result.stop_reason = "error";
  const base::Status written = loop.WriteResult();
  if (!written && result.ok()) {
    result.error = written.message();
    result.stop_reason = "error";
  }
  return result;
}

}  // namespace rewardc::design
