// Shared pieces of the libFuzzer harnesses: the task every harness checks
// against (loaded once per process) and its observation layout.
#pragma once

#include <cstdio>
#include <cstdlib>

#include "compiler/lower.h"
#include "runtime/obs_layout.h"
#include "tasks/task_spec.h"

namespace rewardc::fuzz {

// quadcopter/hovering, loaded on first use; aborts (outside the fuzzed code)
// when the task files cannot be found, so a broken setup is not a "finding".
inline const tasks::TaskSpec& Task() {
  static const tasks::TaskSpec* task = [] {
    tasks::LoadResult r = tasks::LoadTask("quadcopter/hovering");
    if (!r.spec) {
      for (const tasks::TaskError& e : r.errors) std::fprintf(stderr, "%s\n", tasks::ToString(e).c_str());
      std::fprintf(stderr, "fuzz: cannot load quadcopter/hovering (set REWARDC_TASKS_DIR)\n");
      std::abort();
    }
    return new tasks::TaskSpec(std::move(*r.spec));
  }();
  return *task;
}

inline const runtime::ObsLayout& Layout() {
  static const runtime::ObsLayout* layout = new runtime::ObsLayout(compiler::MakeLayout(Task()));
  return *layout;
}

}  // namespace rewardc::fuzz
