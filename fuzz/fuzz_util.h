// Shared pieces of the libFuzzer harnesses: the task every harness checks
// against (loaded once per process), its observation layout, how a harness
// reports a finding that is not a crash, and the harnesses' entry points.
//
// Each fuzz/<name>_fuzzer.cc defines its target as a plain function (below)
// and, unless REWARDC_FUZZ_REPLAY is defined, the libFuzzer entry points
// that call it. The regression test of tests/fuzz compiles the same files
// with REWARDC_FUZZ_REPLAY to run every input of tests/fuzz_regressions/
// through the harness that found it, in the normal (gcc) test suite.
#pragma once

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>

#include <sys/resource.h>
#include <unistd.h>

#include "compiler/compile.h"
#include "runtime/obs_layout.h"
#include "tasks/task_spec.h"

namespace rewardc::fuzz {

// Called first in every harness's LLVMFuzzerInitialize: restarts the process
// once with a 1 GiB stack limit for its main thread, the thread libFuzzer
// runs inputs on. The front end then runs in place instead of on its
// large-stack worker thread (compiler/frontend.cc), which would cost two
// thread wake-ups per input, more than the front end on short inputs. The
// limit must be set before exec: the kernel places other mappings below the
// stack by the limit in force when the program starts. Nothing changes when
// the limit is already large or cannot be raised, or after the restart.
inline void EnsureLargeMainStack(char** argv) {
  constexpr rlim_t kStack = rlim_t{1} << 30;
  rlimit limit{};
  if (getrlimit(RLIMIT_STACK, &limit) != 0) return;
  if (limit.rlim_cur == RLIM_INFINITY || limit.rlim_cur >= kStack) return;
  if (limit.rlim_max != RLIM_INFINITY && limit.rlim_max < kStack) return;
  if (std::getenv("REWARDC_FUZZ_RESTARTED") != nullptr) return;
  limit.rlim_cur = kStack;
  if (setrlimit(RLIMIT_STACK, &limit) != 0) return;
  setenv("REWARDC_FUZZ_RESTARTED", "1", 1);
  execv("/proc/self/exe", argv);
  std::fprintf(stderr, "fuzz: restarting with a larger stack failed: %s\n", std::strerror(errno));
}

// quadcopter/hovering, loaded on first use; aborts (outside the fuzzed code)
// when the task files cannot be found, so a broken setup is not a "finding".
inline const tasks::TaskSpec& Task() {
  static const tasks::TaskSpec* task = [] {
    tasks::LoadResult r = tasks::LoadTask("quadcopter/hovering");
    if (!r.spec) {
      for (const tasks::TaskError& e : r.errors)
        std::fprintf(stderr, "%s\n", tasks::ToString(e).c_str());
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

// A finding that is not a crash: a compiled program disagreeing with the
// reference evaluator, a generated program that does not compile. The
// default action prints the message and aborts, so that libFuzzer keeps the
// input as a crash artifact; the replay test records it instead (and the
// target then returns).
inline std::function<void(const std::string&)>& FindingAction() {
  static std::function<void(const std::string&)> action = [](const std::string& message) {
    std::fprintf(stderr, "%s\n", message.c_str());
    std::abort();
  };
  return action;
}
inline void Finding(const std::string& message) { FindingAction()(message); }

// The targets: bytes in, 0 out (libFuzzer's convention).
int CheckTarget(const uint8_t* data, size_t size);    // check_fuzzer.cc
int StlTarget(const uint8_t* data, size_t size);      // stl_fuzzer.cc
int CompileTarget(const uint8_t* data, size_t size);  // compile_fuzzer.cc
int RandomTarget(const uint8_t* data, size_t size);   // random_fuzzer.cc
int TaskTarget(const uint8_t* data, size_t size);     // task_fuzzer.cc
int NamesTarget(const uint8_t* data, size_t size);    // names_fuzzer.cc

}  // namespace rewardc::fuzz
