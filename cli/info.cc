// `rewardc tasks`, `rewardc builtins`, `rewardc explain CODE`: reference
// information, printed from the same tables the compiler uses.
#include <algorithm>
#include <iostream>
#include <map>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/io.h"
#include "compiler/builtins.h"
#include "compiler/compile.h"
#include "compiler/diagnostics.h"
#include "design/assess.h"
#include "sim/task_env.h"
#include "tasks/task_spec.h"

namespace rewardc::cli {
namespace {

// An observable as a reward reads it: `name`, or `group["name"]`.
std::string ObservableLabel(const tasks::Observable& o) {
  return o.group.empty() ? o.name : fmt::format("{}[\"{}\"]", o.group, o.name);
}

// A constant's value as the task file writes it.
std::string ConstantText(const tasks::Constant& c) {
  auto number = [&](double v) {
    return c.integer ? fmt::format("{}", static_cast<long long>(v)) : fmt::format("{}", v);
  };
  switch (c.kind) {
    case tasks::Constant::Kind::kBool: return c.values[0] != 0 ? "true" : "false";
    case tasks::Constant::Kind::kNumber: return number(c.values[0]);
    case tasks::Constant::Kind::kVector: {
      std::string s;
      for (double v : c.values) s += (s.empty() ? "" : ", ") + number(v);
      return "[" + s + "]";
    }
    case tasks::Constant::Kind::kMatrix: {
      std::string s;
      for (int r = 0; r < c.rows; ++r) {
        std::string row;
        for (int k = 0; k < c.cols; ++k) row += (k ? ", " : "") + number(c.values[r * c.cols + k]);
        s += (r ? ", " : "") + ("[" + row + "]");
      }
      return "[" + s + "]";
    }
    case tasks::Constant::Kind::kDict: {
      std::string s;
      for (size_t i = 0; i < c.keys.size(); ++i)
        s += (i ? ", " : "") + fmt::format("{} = {}", c.keys[i], number(c.values[i]));
      return "{ " + s + " }";
    }
  }
  return "";
}

int RunTasks(const std::string& id, const std::string& format) {
  std::vector<std::string> ids = id.empty() ? tasks::ListTaskIds() : std::vector<std::string>{id};
  nlohmann::json out = nlohmann::json::array();
  int status = kExitOk;
  size_t id_w = 0;
  for (const std::string& t : ids) id_w = std::max(id_w, t.size());
  for (const std::string& t : ids) {
    tasks::LoadResult r = tasks::LoadTask(t);
    if (!r.spec) {
      for (const tasks::TaskError& e : r.errors) std::cerr << tasks::ToString(e) << "\n";
      status = kExitUsage;
      continue;
    }
    const tasks::TaskSpec& spec = *r.spec;
    if (const auto goals = design::CompileEvalSpec(spec, compiler::MakeLayout(spec)); !goals) {
      std::cerr << goals.error();
      status = kExitUsage;
    }
    if (format == "json") {
      nlohmann::json obs = nlohmann::json::array();
      for (const tasks::Observable& o : spec.observables) {
        nlohmann::json entry = {{"name", o.name},       {"type", tasks::ObsTypeName(o)},
                                {"dim", o.dim},         {"unit", o.unit},
                                {"meaning", o.meaning}, {"invariant", o.invariant}};
        if (o.kind == tasks::ObsKind::kMatrix) entry["shape"] = {o.rows, o.cols};
        if (!o.group.empty()) entry["group"] = o.group;
        obs.push_back(std::move(entry));
      }
      nlohmann::json constants = nlohmann::json::object();
      for (const tasks::Constant& c : spec.constants) {
        switch (c.kind) {
          case tasks::Constant::Kind::kBool: constants[c.name] = c.values[0] != 0; break;
          case tasks::Constant::Kind::kNumber: constants[c.name] = c.values[0]; break;
          case tasks::Constant::Kind::kVector: constants[c.name] = c.values; break;
          case tasks::Constant::Kind::kMatrix: {
            nlohmann::json rows = nlohmann::json::array();
            for (int r = 0; r < c.rows; ++r) {
              rows.push_back(std::vector<double>(c.values.begin() + r * c.cols,
                                                 c.values.begin() + (r + 1) * c.cols));
            }
            constants[c.name] = rows;
            break;
          }
          case tasks::Constant::Kind::kDict: {
            nlohmann::json dict = nlohmann::json::object();
            for (size_t i = 0; i < c.keys.size(); ++i) dict[c.keys[i]] = c.values[i];
            constants[c.name] = dict;
            break;
          }
        }
      }
      // whether rewardc can train it: the simulator factory is the one place that knows
      const base::Expected<std::unique_ptr<sim::VecEnv>> env = sim::MakeTaskEnv(spec, 1, 1);
      const bool simulated = env.ok();
      const std::string sim_error = simulated ? "" : env.error();
      out.push_back({{"id", spec.id},
                     {"title", spec.title},
                     {"robot", spec.robot},
                     {"observables", obs},
                     {"constants", constants},
                     {"quaternion_order", tasks::QuatOrderName(spec.quaternion_order)},
                     {"goals", spec.prompt.goals},
                     {"path", spec.path.string()},
                     {"manual_reward", spec.manual_reward.string()},
                     {"simulated", simulated},
                     {"simulator_error", sim_error}});
      continue;
    }
    if (id.empty()) {
      std::cout << fmt::format("{:<{}}  {}\n", spec.id, id_w, spec.title);
      continue;
    }
    std::cout << spec.id << ": " << spec.title << "\n\nobservables:\n";
    // columns as wide as their longest entry, so long names stay aligned
    size_t name_w = 0, type_w = 0, unit_w = 0;
    for (const tasks::Observable& o : spec.observables) {
      name_w = std::max(name_w, ObservableLabel(o).size());
      type_w = std::max(type_w, tasks::ObsTypeName(o).size());
      unit_w = std::max(unit_w, o.unit.size());
    }
    for (const tasks::Observable& o : spec.observables) {
      std::string line = fmt::format("  {:<{}}  {:<{}}  {:<{}}  {}{}", ObservableLabel(o), name_w,
                                     tasks::ObsTypeName(o), type_w, o.unit, unit_w, o.meaning,
                                     o.invariant.empty() ? "" : " (" + o.invariant + ")");
      std::cout << line << "\n";
    }
    if (!spec.constants.empty()) {
      std::cout << "\nconstants:\n";
      size_t const_w = 0;
      for (const tasks::Constant& c : spec.constants) const_w = std::max(const_w, c.name.size());
      for (const tasks::Constant& c : spec.constants) {
        std::cout << fmt::format("  {:<{}}  {}\n", c.name, const_w, ConstantText(c));
      }
    }
    if (spec.quaternion_order != tasks::QuatOrder::kWxyz) {
      std::cout << "\nquaternion order: " << tasks::QuatOrderName(spec.quaternion_order) << "\n";
    }
    std::cout << "\ngoals:\n";
    for (size_t i = 0; i < spec.prompt.goals.size(); ++i)
      std::cout << "  " << i + 1 << ". " << spec.prompt.goals[i] << "\n";
    if (!spec.goals.empty()) {
      std::cout << "\nsuccess (STL):\n";
      for (const tasks::Goal& g : spec.goals)
        std::cout << "  " << g.name << ": " << g.formula << "\n";
    }
  }
  if (format == "json") std::cout << (id.empty() ? out : out[0]).dump(2) << "\n";
  return status;
}

int RunBuiltins(const std::string& module, const std::string& format) {
  nlohmann::json out = nlohmann::json::array();
  std::map<std::string, std::vector<const compiler::Builtin*>> groups;
  for (const compiler::Builtin& b : compiler::AllBuiltins()) {
    const std::string m = compiler::ModuleName(b.library);
    if (!module.empty() && module != m) continue;
    groups[m].push_back(&b);
    out.push_back({{"module", m},
                   {"name", std::string(compiler::LibraryPrefix(b.library)) + b.name},
                   {"signature", b.signature},
                   {"keywords", b.keywords},
                   {"doc", b.doc},
                   {"min_args", b.min_args},
                   {"max_args", b.max_args}});
  }
  if (format == "json") {
    std::cout << out.dump(2) << "\n";
    return kExitOk;
  }
  for (const auto& [m, list] : groups) {
    std::cout << m << ":\n";
    for (const compiler::Builtin* b : list)
      std::cout << fmt::format("  {:<40} {}\n", b->signature, b->doc);
    std::cout << "\n";
  }
  return kExitOk;
}

int RunExplain(const std::string& code) {
  if (code.empty()) {
    for (const compiler::CodeInfo& info : compiler::AllCodes()) {
      std::cout << fmt::format("{}  {}\n", info.id, info.summary);
    }
    return kExitOk;
  }
  std::optional<compiler::Code> c = compiler::CodeFromId(code);
  if (!c) {
    std::cerr << "rewardc: unknown diagnostic code `" << code
              << "` (run `rewardc explain` for the list)\n";
    return kExitUsage;
  }
  const compiler::CodeInfo& info = compiler::Info(*c);
  std::cout << info.id << " ("
            << (info.severity == compiler::Severity::kError ? "error" : "warning")
            << "): " << info.summary << "\n\n"
            << info.explanation << "\n";
  return kExitOk;
}

}  // namespace

void AddTasks(CLI::App& app, Runner* run) {
  auto id = std::make_shared<std::string>();
  auto format = std::make_shared<std::string>("text");
  CLI::App* cmd =
      app.add_subcommand("tasks", "list the tasks, or show one task's observables and goals");
  cmd->add_option("task", *id, "a task id or path (omit to list all)");
  cmd->add_option("--format,-f", *format, "output format")->check(CLI::IsMember({"text", "json"}));
  cmd->callback([=] { *run = [=] { return RunTasks(*id, *format); }; });
}

void AddBuiltins(CLI::App& app, Runner* run) {
  auto module = std::make_shared<std::string>();
  auto format = std::make_shared<std::string>("text");
  CLI::App* cmd =
      app.add_subcommand("builtins", "list every function and constant a reward may use");
  cmd->add_option("--module,-m", *module, "only this module")
      ->check(CLI::IsMember({"numpy", "torch", "math", "builtins", "method"}));
  cmd->add_option("--format,-f", *format, "output format")->check(CLI::IsMember({"text", "json"}));
  cmd->callback([=] { *run = [=] { return RunBuiltins(*module, *format); }; });
}

void AddExplain(CLI::App& app, Runner* run) {
  auto code = std::make_shared<std::string>();
  CLI::App* cmd =
      app.add_subcommand("explain", "explain a diagnostic code (omit the code to list all)");
  cmd->add_option("code", *code, "a code such as E0101");
  cmd->callback([=] { *run = [=] { return RunExplain(*code); }; });
}

}  // namespace rewardc::cli
