// `rewardc compile FILE --task T --dump`: the lowered program.
// `rewardc compile FILE --task T --emit-cpp | --native`: its native kernel
// (runtime/native.h): the C++ source, or a build into the cache.
// `rewardc reward FILE --task T --obs OBS.json`: evaluate on given observations.
// `rewardc params FILE --task T`: the tunable constants.
#include <cmath>
#include <iostream>
#include <limits>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/io.h"
#include "compiler/compile.h"
#include "compiler/render.h"
#include "runtime/native.h"
#include "tasks/task_spec.h"

namespace rewardc::cli {
namespace {

struct Args {
  std::string file;
  std::string task;
  std::string obs;
  std::string constants;  // a constants overlay (--constants)
  std::string format = "text";
  bool dump = false;
  bool emit_cpp = false;
  bool native = false;
};

// Loads the task and compiles the file; prints diagnostics and returns false
// (with *status set) when that fails.
bool CompileOrReport(const Args& a, compiler::Compiled* out, tasks::TaskSpec* task, int* status) {
  tasks::LoadResult r = tasks::LoadTask(a.task);
  if (!r.spec) {
    for (const tasks::TaskError& e : r.errors) std::cerr << tasks::ToString(e) << "\n";
    *status = kExitUsage;
    return false;
  }
  *task = std::move(*r.spec);
  if (!ApplyConstantsOrReport(a.constants, task)) {
    *status = kExitUsage;
    return false;
  }
  base::Expected<std::string> text = ReadInput(a.file);
  if (!text) {
    std::cerr << "rewardc: " << text.error() << "\n";
    *status = kExitUsage;
    return false;
  }
  *out = compiler::Compile(a.file == "-" ? "<stdin>" : a.file, std::move(*text), *task);
  if (!out->program) {
    std::cerr << compiler::RenderText(*out->front_end.source, out->front_end.sink.diagnostics());
    *status = kExitErrors;
    return false;
  }
  return true;
}

int RunCompile(const Args& a) {
  compiler::Compiled c;
  tasks::TaskSpec task;
  int status = kExitOk;
  if (!CompileOrReport(a, &c, &task, &status)) return status;
  if (a.emit_cpp) {
    std::cout << runtime::NativeSource(*c.program);
    return kExitOk;
  }
  if (a.native) {
    const runtime::NativeResult built = runtime::AttachNative(*c.program);
    if (!built.warning.empty()) std::cerr << "rewardc: warning: " << built.warning << "\n";
    if (!built.ok) {
      std::cerr << "rewardc: no native kernel: " << built.error << "\n";
      return kExitErrors;
    }
    std::cout << fmt::format("{}: native kernel {} in {:.0f} ms: {}\n", a.file,
                             built.cached ? "found" : "built", built.build_ms,
                             built.library.string());
    return kExitOk;
  }
  if (a.dump)
    std::cout << compiler::DumpProgram(*c.program, *c.front_end.source);
  else
    std::cout << fmt::format("{}: {} varying ops, {} uniform ops, {} params, {} components\n",
                             a.file, c.program->varying_code.size(), c.program->uniform_code.size(),
                             c.program->params.size(), c.program->components.size());
  return kExitOk;
}

int RunParams(const Args& a) {
  compiler::Compiled c;
  tasks::TaskSpec task;
  int status = kExitOk;
  if (!CompileOrReport(a, &c, &task, &status)) return status;
  if (a.format == "json") {
    nlohmann::json list = nlohmann::json::array();
    for (const runtime::Param& p : c.program->params) {
      list.push_back(
          {{"name", p.name},
           {"role", p.role},
           {"value", p.value},
           {"line", p.line},
           {"column", p.column},
           {"compared_with", p.compared_with},
           {"task_constant", p.task_constant},
           // a task constant has no text in the reward: it is written in the task file
           {"text", p.task_constant ? nlohmann::json(nullptr)
                                    : nlohmann::json(std::string(c.front_end.source->Text(
                                          compiler::Span{p.begin, p.end})))}});
    }
    std::cout << nlohmann::json{{"file", a.file}, {"params", list}}.dump(2) << "\n";
    return kExitOk;
  }
  std::cout << fmt::format("{:<28} {:<10} {:>12}  {}\n", "name", "role", "value", "at");
  for (const runtime::Param& p : c.program->params) {
    std::cout << fmt::format("{:<28} {:<10} {:>12}  {}\n", p.name, p.role, p.value,
                             p.task_constant ? fmt::format("task {}:{}", p.line, p.column)
                                             : fmt::format("{}:{}", p.line, p.column));
  }
  return kExitOk;
}

// A JSON number, or "nan", "inf", "-inf" (what the output writes for them).
std::optional<double> ObsNumber(const nlohmann::json& x) {
  if (x.is_number()) return x.get<double>();
  if (x.is_string()) {
    const std::string t = x.get<std::string>();
    if (t == "nan") return std::nan("");
    if (t == "inf") return std::numeric_limits<double>::infinity();
    if (t == "-inf") return -std::numeric_limits<double>::infinity();
  }
  return std::nullopt;
}

// Observations: {"name": value-or-list, ...} for one env, or a list of those.
// Observables the reward does not read may be left out (they are 0).
base::Status ParseObs(const nlohmann::json& j, const runtime::ObsLayout& layout,
                      const std::vector<bool>& required, runtime::ObsBatch* batch) {
  const nlohmann::json envs = j.is_array() ? j : nlohmann::json::array({j});
  if (envs.empty()) {
    return base::Status::Error("no environments in the observations");
  }
  *batch = runtime::ObsBatch(&layout, static_cast<int>(envs.size()));
  for (size_t e = 0; e < envs.size(); ++e) {
    if (!envs[e].is_object()) {
      return base::Status::Error(
          fmt::format("environment {}: expected an object of observables", e));
    }
    for (size_t f = 0; f < layout.fields().size(); ++f) {
      const runtime::ObsField& field = layout.fields()[f];
      if (!envs[e].contains(field.name)) {
        if (!required[f]) continue;
        return base::Status::Error(fmt::format(
            "environment {}: observable `{}` is missing (the reward reads it)", e, field.name));
      }
      const nlohmann::json& v = envs[e][field.name];
      std::vector<double> values;
      if (v.is_array()) {
        for (const auto& x : v) {
          const std::optional<double> d = ObsNumber(x);
          if (!d) {
            return base::Status::Error(fmt::format(
                "environment {}: `{}` must hold numbers (or \"nan\", \"inf\", \"-inf\")", e,
                field.name));
          }
          values.push_back(*d);
        }
      } else if (const std::optional<double> d = ObsNumber(v)) {
        values.push_back(*d);
      }
      if (static_cast<int>(values.size()) != field.dim) {
        return base::Status::Error(fmt::format("environment {}: `{}` needs {} value{}, got {}", e,
                                               field.name, field.dim, field.dim == 1 ? "" : "s",
                                               values.size()));
      }
      batch->SetEnv(static_cast<int>(f), static_cast<int>(e), values);
    }
    for (const auto& [key, value] : envs[e].items()) {
      if (!layout.Find(key)) {
        return base::Status::Error(
            fmt::format("environment {}: `{}` is not an observable of the task", e, key));
      }
    }
  }
  return base::Status::Ok();
}

nlohmann::json Number(double x) {
  if (std::isfinite(x)) return x;
  return std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf");
}

int RunReward(const Args& a) {
  compiler::Compiled c;
  tasks::TaskSpec task;
  int status = kExitOk;
  if (a.obs.empty()) {
    std::cerr << "rewardc: --obs is required\n";
    return kExitUsage;
  }
  if (a.obs == "-" && a.file == "-") {
    std::cerr << "rewardc: the reward and the observations cannot both come from standard input\n";
    return kExitUsage;
  }
  if (!CompileOrReport(a, &c, &task, &status)) return status;
  base::Expected<std::string> text = ReadInput(a.obs);
  if (!text) {
    std::cerr << "rewardc: " << text.error() << "\n";
    return kExitUsage;
  }
  nlohmann::json j = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) {
    std::cerr << "rewardc: " << a.obs << ": not valid JSON\n";
    return kExitUsage;
  }
  runtime::ObsBatch batch;
  if (const base::Status parsed =
          ParseObs(j, c.layout, compiler::FieldsRead(*c.program, c.layout), &batch);
      !parsed) {
    std::cerr << "rewardc: " << a.obs << ": " << parsed.message() << "\n";
    return kExitUsage;
  }
  const int n = batch.size();
  std::vector<double> rewards(n), comps(c.program->components.size() * n);
  // report raw values: non-finite ones are shown, and counted
  c.program->set_non_finite_policy(runtime::NonFinitePolicy::kFail);
  c.program->Evaluate(batch, rewards, comps);
  nlohmann::json out;
  out["rewards"] = nlohmann::json::array();
  for (double r : rewards) out["rewards"].push_back(Number(r));
  out["components"] = nlohmann::json::object();
  for (size_t k = 0; k < c.program->components.size(); ++k) {
    nlohmann::json v = nlohmann::json::array();
    for (int e = 0; e < n; ++e) v.push_back(Number(comps[k * n + e]));
    out["components"][c.program->components[k].name] = v;
  }
  out["non_finite"] = c.program->non_finite().total;
  std::cout << out.dump(2) << "\n";
  return kExitOk;
}

void Common(CLI::App* cmd, Args* a) {
  cmd->add_option("file", a->file, "reward source; - for stdin")->required();
  cmd->add_option("--task,-t", a->task, "task id or path to a task .toml")->required();
  cmd->add_option("--constants", a->constants, kConstantsHelp);
}

}  // namespace

void AddCompile(CLI::App& app, Runner* run) {
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("compile", "lower a reward to a batched program");
  Common(cmd, a.get());
  CLI::Option* dump = cmd->add_flag("--dump", a->dump,
                                    "print the program, one op per line with its source position");
  CLI::Option* emit = cmd->add_flag("--emit-cpp", a->emit_cpp,
                                    "print the C++ source of the program's native kernel");
  cmd->add_flag(
         "--native", a->native,
         "build the native kernel with the system C++ compiler (into the cache; $REWARDC_CXX, "
         "$REWARDC_NATIVE_FLAGS, $REWARDC_CACHE_DIR) and say where it is")
      ->excludes(dump)
      ->excludes(emit);
  emit->excludes(dump);
  cmd->callback([a, run] { *run = [a] { return RunCompile(*a); }; });

  auto p = std::make_shared<Args>();
  CLI::App* params = app.add_subcommand("params", "list a reward's tunable constants");
  Common(params, p.get());
  params->add_option("--format,-f", p->format, "output format")
      ->check(CLI::IsMember({"text", "json"}));
  params->callback([p, run] { *run = [p] { return RunParams(*p); }; });

  auto r = std::make_shared<Args>();
  CLI::App* reward = app.add_subcommand("reward", "evaluate a reward on given observations (JSON)");
  Common(reward, r.get());
  reward
      ->add_option("--obs", r->obs,
                   "observations: {name: value} for one env, or a list; - for stdin")
      ->required();
  reward->callback([r, run] { *run = [r] { return RunReward(*r); }; });
}

}  // namespace rewardc::cli
