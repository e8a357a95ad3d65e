// The C++ side of bench/module_bench.py: the calls the Python module makes,
// made straight from C++, timed the same way.
//
// Consumes: N (envs) and an output path. Produces: JSON with, per task's
// manual reward, the CPU time of one runtime::Program::Evaluate on an
// ObsBatch of N random envs (standard normal values, quaternions scaled to unit
// norm as the Python side does), interpreted and with the native kernel (when
// the system compiler can build it), each also on the same values row-major
// (one C-contiguous (N x dim) array per observable, read in place through
// runtime::ObsColumns, as the module reads them), and, for the quadcopter hovering
// task, the CPU time of one control step of N envs (Step + ResetDone, as
// bench/sim_bench steps, with zero actions) without and with that reward.
// Times are the calling thread's CPU time per call, the best of 7 runs of
// about 20 ms each; wall-clock times are recorded beside them.
//
//   module_bench_ref N OUT.json
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "base/rng.h"
#include "bench/bench_json.h"
#include "compiler/compile.h"
#include "runtime/native.h"
#include "sim/task_env.h"
#include "tasks/task_spec.h"

namespace {

using nlohmann::json;

constexpr int kRepeats = 7;
constexpr double kRunSeconds = 0.02;

double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double WallSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct Timing {
  double cpu_us = 0;   // best per-call CPU time
  double wall_us = 0;  // best per-call wall time
};

// Best of kRepeats runs of enough calls for about kRunSeconds each.
template <typename F>
Timing Time(F&& call) {
  call();  // warm-up
  const double t0 = ThreadCpuSeconds();
  call();
  const double one = std::max(1e-7, ThreadCpuSeconds() - t0);
  const int calls = std::max(1, static_cast<int>(kRunSeconds / one));
  Timing best{1e300, 1e300};
  for (int r = 0; r < kRepeats; ++r) {
    const double c0 = ThreadCpuSeconds(), w0 = WallSeconds();
    for (int i = 0; i < calls; ++i) call();
    best.cpu_us = std::min(best.cpu_us, 1e6 * (ThreadCpuSeconds() - c0) / calls);
    best.wall_us = std::min(best.wall_us, 1e6 * (WallSeconds() - w0) / calls);
  }
  return best;
}

rewardc::compiler::Compiled CompileManual(const rewardc::tasks::TaskSpec& task) {
  std::ifstream in(task.manual_reward, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return rewardc::compiler::Compile(task.manual_reward.string(), text, task);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace rewardc;
  if (argc != 3) {
    std::fprintf(stderr, "usage: module_bench_ref N OUT.json\n");
    return 2;
  }
  const int n = std::stoi(argv[1]);
  json rewards = json::object();
  for (const std::string& id : tasks::ListTaskIds()) {
    tasks::LoadResult loaded = tasks::LoadTask(id);
    if (!loaded.spec) return 2;
    compiler::Compiled c = CompileManual(*loaded.spec);
    if (!c.program) return 2;
    runtime::ObsBatch batch(&c.layout, n);
    base::Rng rng(7);
    for (double& x : batch.data()) x = rng.Normal();
    // unit quaternions, as bench/module_bench.py gives the module (so both
    // run the same branches: no NaN from an arccos of more than 1)
    for (const tasks::Observable& o : loaded.spec->observables) {
      const std::optional<int> field = c.layout.Find(o.name);
      if (o.kind != tasks::ObsKind::kQuaternion || !field) continue;
      std::vector<double> q(o.dim);
      for (int e = 0; e < n; ++e) {
        batch.GetEnv(*field, e, q);
        double norm = 0;
        for (double x : q) norm += x * x;
        for (double& x : q) x /= std::sqrt(norm);
        batch.SetEnv(*field, e, q);
      }
    }
    std::vector<double> out(n), comps(c.program->components.size() * n);
    // the same values row-major, one (n x dim) array per field, read in
    // place as the module reads a C-contiguous float64 array: what the
    // layout costs without the module
    const int total_dim = c.layout.total_dim();
    std::vector<double> rows(static_cast<size_t>(total_dim) * n);
    std::vector<const double*> columns(total_dim);
    std::vector<ptrdiff_t> strides(total_dim);
    for (const runtime::ObsField& f : c.layout.fields()) {
      double* block = rows.data() + static_cast<size_t>(f.offset) * n;
      for (int k = 0; k < f.dim; ++k) {
        for (int e = 0; e < n; ++e) {
          block[static_cast<size_t>(e) * f.dim + k] =
              batch.data()[static_cast<size_t>(f.offset + k) * n + e];
        }
        columns[f.offset + k] = block + k;
        strides[f.offset + k] = f.dim;
      }
    }
    const runtime::ObsColumns row_major{n, columns, strides};
    const Timing t = Time([&] { c.program->Evaluate(batch, out, comps); });
    const Timing rt = Time([&] { c.program->Evaluate(row_major, out, comps); });
    rewards[id] = {{"cpu_us", t.cpu_us}, {"wall_us", t.wall_us}, {"row_major_cpu_us", rt.cpu_us}};
    const runtime::NativeResult built = runtime::AttachNative(*c.program);
    if (built.ok) {
      const Timing nt = Time([&] { c.program->Evaluate(batch, out, comps); });
      const Timing nrt = Time([&] { c.program->Evaluate(row_major, out, comps); });
      rewards[id]["native_cpu_us"] = nt.cpu_us;
      rewards[id]["native_wall_us"] = nt.wall_us;
      rewards[id]["native_row_major_cpu_us"] = nrt.cpu_us;
    }
  }

  tasks::LoadResult hovering = tasks::LoadTask("quadcopter/hovering");
  base::Expected<std::unique_ptr<sim::VecEnv>> made = sim::MakeTaskEnv(*hovering.spec, n, 1);
  if (!made) {
    std::fprintf(stderr, "module_bench_ref: %s\n", made.error().c_str());
    return 2;
  }
  sim::VecEnv* env = made->get();
  compiler::Compiled manual = CompileManual(*hovering.spec);
  std::vector<float> actions(static_cast<size_t>(n) * env->act_dim(), 0.0f);
  std::vector<double> r(n), comps(manual.program->components.size() * n);
  env->Reset(1);
  const Timing bare = Time([&] {
    env->Step(actions);
    env->ResetDone();
  });
  const Timing with_reward = Time([&] {
    env->Step(actions);
    manual.program->Evaluate(env->observables(), r, comps);
    env->ResetDone();
  });
  const json doc = {
      {"num_envs", n},
      {"rewards", rewards},
      {"step", {{"cpu_us", bare.cpu_us}, {"wall_us", bare.wall_us}}},
      {"step_with_reward", {{"cpu_us", with_reward.cpu_us}, {"wall_us", with_reward.wall_us}}}};
  if (!rewardc::bench::WriteJson("module_bench_ref", argv[2], doc)) return 1;
  return 0;
}
