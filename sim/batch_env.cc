#include "sim/batch_env.h"

#include <algorithm>
#include <cassert>

#include "sim/ode.h"

namespace rewardc::sim {

BatchEnv::BatchEnv(const BatchEnvShape& shape)
    : n_(std::max(1, shape.num_envs)),
      obs_dim_(shape.obs_dim),
      act_dim_(shape.act_dim),
      control_dt_(shape.control_dt),
      max_episode_steps_(shape.max_episode_steps) {
  // every thread that may touch a robot's ODE world allocates ODE's data
  EnsureOdeThreadData();
  pool_ = std::make_unique<base::ThreadPool>(shape.num_threads, [] { EnsureOdeThreadData(); });
  rngs_.resize(n_);
  policy_obs_.assign(static_cast<size_t>(n_) * obs_dim_, 0.0f);
  terminated_.assign(n_, 0);
  truncated_.assign(n_, 0);
  episode_step_.assign(n_, 0);
  obs_ = runtime::ObsBatch(&layout_, n_);
}

BatchEnv::~BatchEnv() = default;

int BatchEnv::AddObservable(const std::string& name, int dim) {
  const int field = layout_.Add(name, dim);
  return layout_.fields()[field].offset;
}

void BatchEnv::AllocateObservables() { obs_ = runtime::ObsBatch(&layout_, n_); }

void BatchEnv::ResetOne(int i) {
  terminated_[i] = 0;
  truncated_[i] = 0;
  episode_step_[i] = 0;
  ResetEnv(i);
}

void BatchEnv::Reset(uint64_t seed) {
  EnsureOdeThreadData();
  for (int i = 0; i < n_; ++i) rngs_[i] = base::Rng::ForStream(seed, static_cast<uint64_t>(i));
  pool_->ParallelFor(n_, [this](int begin, int end) {
    for (int i = begin; i < end; ++i) ResetOne(i);
  });
}

void BatchEnv::ResetDone() {
  EnsureOdeThreadData();
  pool_->ParallelFor(n_, [this](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      if (terminated_[i] || truncated_[i]) ResetOne(i);
    }
  });
}

void BatchEnv::Step(std::span<const float> actions) {
  assert(actions.size() == static_cast<size_t>(n_) * act_dim_ && "one row of actions per env");
  EnsureOdeThreadData();
  pool_->ParallelFor(n_, [this, actions](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      const bool failed = StepEnv(i, actions.data() + static_cast<size_t>(i) * act_dim_);
      ++episode_step_[i];
      terminated_[i] = failed ? 1 : 0;
      truncated_[i] = (!failed && episode_step_[i] >= max_episode_steps_) ? 1 : 0;
    }
  });
}

}  // namespace rewardc::sim
