// The reference rollout for tests/python/test_env.py: the simulator the CLI
// uses (sim::MakeTaskEnv) driven straight from C++, with the task's manual
// reward compiled as `rewardc train --reward manual` compiles it.
//
// Usage: rollout_helper TASK NUM_ENVS SEED STEPS THREADS ACTIONS OUT
// ACTIONS: STEPS x NUM_ENVS x act_dim float32, raw, in step order.
// OUT (raw, little-endian, written in this order):
//   the reset's policy observation   NUM_ENVS x obs_dim float32
//   then per step:
//     policy observation before the resets   NUM_ENVS x obs_dim float32
//     policy observation after them          NUM_ENVS x obs_dim float32
//     rewards                                NUM_ENVS float64
//     terminated, truncated                  NUM_ENVS uint8 each
//     observables before the resets          total_dim x NUM_ENVS float64, component-major
// Exits 2 with a message on bad arguments or files.
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "compiler/compile.h"
#include "sim/task_env.h"
#include "tasks/task_spec.h"

namespace {

int Fail(const std::string& message) {
  std::fprintf(stderr, "rollout_helper: %s\n", message.c_str());
  return 2;
}

template <typename T>
void Write(std::ofstream& out, const T* data, size_t count) {
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(count * sizeof(T)));
}

}  // namespace

int main(int argc, char** argv) {
  using namespace rewardc;
  if (argc != 8) return Fail("usage: TASK NUM_ENVS SEED STEPS THREADS ACTIONS OUT");
  tasks::LoadResult loaded = tasks::LoadTask(argv[1]);
  if (!loaded.spec) return Fail(std::string("cannot load task ") + argv[1]);
  const tasks::TaskSpec& task = *loaded.spec;
  const int n = std::stoi(argv[2]);
  const uint64_t seed = std::stoull(argv[3]);
  const int steps = std::stoi(argv[4]);
  const int threads = std::stoi(argv[5]);

  base::Expected<std::unique_ptr<sim::VecEnv>> made = sim::MakeTaskEnv(task, n, threads);
  if (!made) return Fail(made.error());
  std::unique_ptr<sim::VecEnv> env = std::move(made).value();
  std::ifstream manual(task.manual_reward, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(manual)),
                         std::istreambuf_iterator<char>());
  compiler::Compiled reward = compiler::Compile(task.manual_reward.string(), text, task);
  if (!reward.program) return Fail("the manual reward does not compile");
  reward.program->set_non_finite_policy(runtime::NonFinitePolicy::kReplaceWithZero);

  const size_t act_size = static_cast<size_t>(n) * env->act_dim();
  std::vector<float> actions(static_cast<size_t>(steps) * act_size);
  std::ifstream in(argv[6], std::ios::binary);
  in.read(reinterpret_cast<char*>(actions.data()),
          static_cast<std::streamsize>(actions.size() * sizeof(float)));
  if (!in) return Fail(std::string("cannot read the actions from ") + argv[6]);

  std::ofstream out(argv[7], std::ios::binary);
  env->Reset(seed);
  Write(out, env->policy_obs().data(), env->policy_obs().size());
  std::vector<double> rewards(n), components(reward.program->components.size() * n);
  std::vector<float> before;
  for (int s = 0; s < steps; ++s) {
    env->Step({actions.data() + s * act_size, act_size});
    reward.program->Evaluate(env->observables(), rewards, components);
    before.assign(env->policy_obs().begin(), env->policy_obs().end());
    const std::vector<double> observables = env->observables().data();
    const std::vector<uint8_t> terminated(env->terminated().begin(), env->terminated().end());
    const std::vector<uint8_t> truncated(env->truncated().begin(), env->truncated().end());
    env->ResetDone();
    Write(out, before.data(), before.size());
    Write(out, env->policy_obs().data(), env->policy_obs().size());
    Write(out, rewards.data(), rewards.size());
    Write(out, terminated.data(), terminated.size());
    Write(out, truncated.data(), truncated.size());
    Write(out, observables.data(), observables.size());
  }
  if (!out) return Fail(std::string("cannot write ") + argv[7]);
  return 0;
}
