// libFuzzer harness: raw bytes -> a task file (tasks/*.toml) read by
// LoadTaskFromString; when it loads, its success formulas and metrics are
// compiled (CompileSpec) and their programs evaluated once on a small batch,
// and, for a robot with a simulator (quadcopter, quadruped), the simulator is
// built from its [env] section (sim::MakeTaskEnv), reset and stepped. A broken task file must end
// in errors that say what is wrong, never in a crash, hang or sanitizer report.
//
// The file is named after the text's `id = "robot/name"` (when it is a
// plain id), under the tasks folder, so that a mutated shipped task still
// passes the check that its id matches its location and the rest of it is
// read: its manual reward resolves to the shipped one.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "compiler/compile.h"
#include "compiler/spec.h"
#include "fuzz/fuzz_util.h"
#include "runtime/program.h"
#include "sim/task_env.h"
#include "tasks/task_spec.h"

using namespace rewardc;

namespace {

// "quadcopter/hovering" from `id = "quadcopter/hovering"`, or "fuzz/task".
std::string FileFor(const std::string& text) {
  const size_t key = text.find("id = \"");
  if (key != std::string::npos) {
    const size_t begin = key + 6;
    const size_t end = text.find('"', begin);
    if (end != std::string::npos && end - begin <= 64) {
      const std::string id = text.substr(begin, end - begin);
      bool plain = id.find('/') != std::string::npos && id.find("..") == std::string::npos &&
                   id.front() != '/';
      for (char c : id) plain = plain && ((c >= 'a' && c <= 'z') || c == '_' || c == '/');
      if (plain) return (tasks::TasksDir() / (id + ".toml")).string();
    }
  }
  return (tasks::TasksDir() / "fuzz/task.toml").string();
}

}  // namespace

int rewardc::fuzz::TaskTarget(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const tasks::LoadResult loaded = tasks::LoadTaskFromString(text, FileFor(text));
  if (!loaded.spec) return 0;
  const tasks::TaskSpec& task = *loaded.spec;

  const runtime::ObsLayout layout = compiler::MakeLayout(task);
  const compiler::CompiledSpec spec = compiler::CompileSpec(task, layout);
  runtime::ObsBatch obs(&layout, 3);
  for (size_t i = 0; i < obs.data().size(); ++i) obs.data()[i] = static_cast<double>(i % 5) - 1.5;
  std::vector<double> v(3);
  for (const compiler::CompiledGoal& goal : spec.goals) {
    for (const auto& signal : goal.signals) {
      if (signal) signal->Evaluate(obs, v, {});
    }
  }
  for (const compiler::CompiledMetric& metric : spec.metrics) {
    if (metric.value) metric.value->Evaluate(obs, v, {});
  }

  base::Expected<std::unique_ptr<sim::VecEnv>> made = sim::MakeTaskEnv(task, 2, 1);
  if (!made) return 0;
  sim::VecEnv* env = made->get();
  env->Reset(1);
  const std::vector<float> actions(static_cast<size_t>(env->num_envs() * env->act_dim()), 0.25f);
  for (int step = 0; step < 3; ++step) {
    env->Step(actions);
    env->ResetDone();
  }
  return 0;
}

#ifndef REWARDC_FUZZ_REPLAY
extern "C" int LLVMFuzzerInitialize(int*, char*** argv) {
  rewardc::fuzz::EnsureLargeMainStack(*argv);
  return 0;
}
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return rewardc::fuzz::TaskTarget(data, size);
}
#endif
