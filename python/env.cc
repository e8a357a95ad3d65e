// rewardc._rewardc.SimEnv: the simulator core under rewardc.VecEnv
// (python/rewardc/_vec_env.py adds gymnasium's conventions).
//
// Consumes: a task (its robot's simulator comes from sim::MakeTaskEnv, the
// factory the CLI uses), a batch size, a thread count; per step the actions
// (N x act_dim) and optionally a compiled reward. Produces, per step, new
// numpy arrays: the policy observations after the step, the rewards, the
// terminated / truncated flags, the observations the finished envs ended
// with, the named observables of the state each env reached (before any
// reset: what the reward was computed on) and the reward's components.
// Finished envs are reset within the step (same-step autoreset, as
// rewardc's own trainer does). The GIL is released while stepping.
#include <pybind11/stl.h>

#include <algorithm>
#include <memory>
#include <mutex>

#include <fmt/format.h>

#include "python/bindings.h"
#include "python/convert.h"
#include "python/reward.h"
#include "sim/task_env.h"
#include "sim/vec_env.h"

namespace rewardc::python {
namespace {

// The named observables of a batch as {name: (N,) or (N, dim) float64}.
struct ObservableArrays {
  std::vector<py::array_t<double>> arrays;  // one per field
  std::vector<double*> data;

  ObservableArrays(const runtime::ObsLayout& layout, ptrdiff_t n) {
    for (const runtime::ObsField& f : layout.fields()) {
      arrays.push_back(f.dim == 1 ? NewArray<double>({n}) : NewArray<double>({n, f.dim}));
      data.push_back(arrays.back().mutable_data());
    }
  }
  // Row-major copies of the component-major batch (no GIL needed).
  void Fill(const runtime::ObsBatch& batch) {
    const int n = batch.size();
    const auto& fields = batch.layout().fields();
    for (size_t f = 0; f < fields.size(); ++f) {
      const int dim = fields[f].dim;
      const std::span<const double> block = batch.Field(static_cast<int>(f));
      double* out = data[f];
      for (int c = 0; c < dim; ++c) {
        const double* in = block.data() + static_cast<size_t>(c) * n;
        for (int e = 0; e < n; ++e) out[static_cast<size_t>(e) * dim + c] = in[e];
      }
    }
  }
  py::dict ToDict(const runtime::ObsLayout& layout) {
    py::dict d;
    for (size_t f = 0; f < arrays.size(); ++f) d[py::str(layout.fields()[f].name)] = arrays[f];
    return d;
  }
};

bool SameLayout(const runtime::ObsLayout& a, const runtime::ObsLayout& b) {
  if (a.fields().size() != b.fields().size()) return false;
  for (size_t f = 0; f < a.fields().size(); ++f) {
    if (a.fields()[f].name != b.fields()[f].name || a.fields()[f].dim != b.fields()[f].dim)
      return false;
  }
  return true;
}

class PyEnv {
 public:
  PyEnv(TaskPtr task, int num_envs, int threads) : task_(std::move(task)) {
    if (num_envs < 1) throw py::value_error(fmt::format("num_envs must be >= 1, got {}", num_envs));
    if (threads < 1) throw py::value_error(fmt::format("threads must be >= 1, got {}", threads));
    base::Expected<std::unique_ptr<sim::VecEnv>> made = base::Unexpected("not made");
    {
      py::gil_scoped_release release;
      made = sim::MakeTaskEnv(*task_, num_envs, threads);
    }
    if (!made) throw py::value_error(fmt::format("task {}: {}", task_->id, made.error()));
    env_ = std::move(made).value();
    actions_.assign(static_cast<size_t>(env_->num_envs()) * env_->act_dim(), 0.0f);
  }

  const sim::VecEnv& env() const { return *env_; }
  const TaskPtr& task() const { return task_; }

  // Raises unless the reward reads this env's observables.
  void CheckReward(const PyReward& reward) const {
    if (!SameLayout(reward.layout(), env_->layout())) {
      throw py::value_error(fmt::format(
          "the reward was compiled for task {}, whose observables are not those of this env's "
          "task {}",
          reward.task()->id, task_->id));
    }
  }

  // -> (obs, observables)
  py::tuple Reset(uint64_t seed) {
    const ptrdiff_t n = env_->num_envs();
    py::array_t<float> obs = NewArray<float>({n, env_->obs_dim()});
    float* obs_data = obs.mutable_data();
    ObservableArrays observables(env_->layout(), n);
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      env_->Reset(seed);
      const std::span<const float> p = env_->policy_obs();
      std::copy(p.begin(), p.end(), obs_data);
      observables.Fill(env_->observables());
    }
    return py::make_tuple(std::move(obs), observables.ToDict(env_->layout()));
  }

  // -> (obs, rewards, terminated, truncated, final_obs, done, observables, components, non_finite)
  py::tuple Step(py::handle actions_arg, py::object reward_arg) {
    const ptrdiff_t n = env_->num_envs();
    const int act_dim = env_->act_dim();
    const int obs_dim = env_->obs_dim();
    py::array actions = AsArray(actions_arg, "actions");
    RequireFloat(actions, "actions");
    const bool shape_ok =
        (actions.ndim() == 2 && actions.shape(0) == n && actions.shape(1) == act_dim) ||
        (act_dim == 1 && actions.ndim() == 1 && actions.shape(0) == n);
    if (!shape_ok) {
      throw py::value_error(
          fmt::format("actions must have shape ({}, {}) (num_envs, act_dim), got {}", n, act_dim,
                      ShapeText(actions)));
    }
    const ArrayView view = ViewOf(&actions);
    PyReward* reward = nullptr;
    if (!reward_arg.is_none()) {
      reward = &reward_arg.cast<PyReward&>();
      CheckReward(*reward);
    }
    const ptrdiff_t num_components =
        reward != nullptr ? static_cast<ptrdiff_t>(reward->program().components.size()) : 0;

    py::array_t<float> obs = NewArray<float>({n, obs_dim});
    py::array_t<float> final_obs = NewArray<float>({n, obs_dim});
    py::array_t<double> rewards = NewArray<double>({n});
    py::array_t<double> components = NewArray<double>({num_components, n});
    py::array_t<bool> terminated = NewArray<bool>({n});
    py::array_t<bool> truncated = NewArray<bool>({n});
    py::array_t<bool> done = NewArray<bool>({n});
    ObservableArrays observables(env_->layout(), n);
    float* obs_data = obs.mutable_data();
    float* final_data = final_obs.mutable_data();
    double* rewards_data = rewards.mutable_data();
    double* components_data = components.mutable_data();
    bool* term_data = terminated.mutable_data();
    bool* trunc_data = truncated.mutable_data();
    bool* done_data = done.mutable_data();
    int64_t non_finite = 0;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      for (ptrdiff_t e = 0; e < n; ++e) {
        for (int j = 0; j < act_dim; ++j) {
          const ptrdiff_t at = e * view.stride0 + j * view.stride1;
          actions_[e * act_dim + j] =
              view.f32 ? static_cast<const float*>(view.data)[at]
                       : static_cast<float>(static_cast<const double*>(view.data)[at]);
        }
      }
      env_->Step(actions_);
      if (reward != nullptr) {
        std::lock_guard<std::mutex> reward_lock(reward->mutex());
        runtime::Program& program = reward->program();
        // as rewardc's trainer: a non-finite reward counts, and is 0
        program.set_non_finite_policy(runtime::NonFinitePolicy::kReplaceWithZero);
        program.Evaluate(env_->observables(), {rewards_data, static_cast<size_t>(n)},
                         {components_data, static_cast<size_t>(num_components * n)});
        non_finite = program.non_finite().total;
      } else {
        std::fill_n(rewards_data, n, 0.0);
      }
      observables.Fill(env_->observables());
      const std::span<const uint8_t> term = env_->terminated();
      const std::span<const uint8_t> trunc = env_->truncated();
      const std::span<const float> before = env_->policy_obs();
      std::fill_n(final_data, n * obs_dim, 0.0f);
      for (ptrdiff_t e = 0; e < n; ++e) {
        term_data[e] = term[e] != 0;
        trunc_data[e] = trunc[e] != 0;
        done_data[e] = term_data[e] || trunc_data[e];
        if (done_data[e]) {
          std::copy_n(before.data() + e * obs_dim, obs_dim, final_data + e * obs_dim);
        }
      }
      env_->ResetDone();
      const std::span<const float> after = env_->policy_obs();
      std::copy(after.begin(), after.end(), obs_data);
    }
    const py::dict parts =
        reward != nullptr ? RowsAsDict(components, reward->component_keys()) : py::dict();
    return py::make_tuple(std::move(obs), std::move(rewards), std::move(terminated),
                          std::move(truncated), std::move(final_obs), std::move(done),
                          observables.ToDict(env_->layout()), parts, non_finite);
  }

  py::array_t<float> ScriptedActions(const std::string& name) {
    const std::vector<std::string> names = env_->ScriptedPolicyNames();
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      std::string known;
      for (const std::string& s : names) known += (known.empty() ? "" : ", ") + s;
      throw py::value_error(fmt::format("no scripted policy `{}` for the {} (it has: {})", name,
                                        task_->robot, known.empty() ? "none" : known));
    }
    const ptrdiff_t n = env_->num_envs();
    py::array_t<float> out = NewArray<float>({n, env_->act_dim()});
    float* data = out.mutable_data();
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(mutex_);
    env_->ScriptedActions(name, {data, static_cast<size_t>(n * env_->act_dim())});
    return out;
  }

  py::array_t<int> EpisodeStep() {
    const ptrdiff_t n = env_->num_envs();
    py::array_t<int> out = NewArray<int>({n});
    int* data = out.mutable_data();
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(mutex_);
    const std::span<const int> s = env_->episode_step();
    std::copy(s.begin(), s.end(), data);
    return out;
  }

 private:
  TaskPtr task_;
  std::unique_ptr<sim::VecEnv> env_;
  std::mutex mutex_;            // one step, reset or query at a time
  std::vector<float> actions_;  // (num_envs x act_dim)
};

}  // namespace

void RegisterEnv(py::module_& m) {
  py::class_<PyEnv>(m, "SimEnv",
                    "The batched simulator of a task (use rewardc.VecEnv, which wraps it).")
      .def(py::init([](py::handle task, int num_envs, int threads) {
             return std::make_unique<PyEnv>(TaskArg(task), num_envs, threads);
           }),
           py::arg("task"), py::arg("num_envs"), py::arg("threads") = 1)
      .def_property_readonly("task", [](const PyEnv& e) { return PyTask{e.task()}; })
      .def_property_readonly("num_envs", [](const PyEnv& e) { return e.env().num_envs(); })
      .def_property_readonly("obs_dim", [](const PyEnv& e) { return e.env().obs_dim(); })
      .def_property_readonly("act_dim", [](const PyEnv& e) { return e.env().act_dim(); })
      .def_property_readonly("control_dt", [](const PyEnv& e) { return e.env().control_dt(); })
      .def_property_readonly("max_episode_steps",
                             [](const PyEnv& e) { return e.env().max_episode_steps(); })
      .def_property_readonly("observables",
                             [](const PyEnv& e) {
                               std::vector<std::pair<std::string, int>> fields;
                               for (const runtime::ObsField& f : e.env().layout().fields())
                                 fields.emplace_back(f.name, f.dim);
                               return fields;
                             })
      .def_property_readonly("scripted_policies",
                             [](const PyEnv& e) { return e.env().ScriptedPolicyNames(); })
      .def("check_reward", &PyEnv::CheckReward, py::arg("reward"))
      .def("reset", &PyEnv::Reset, py::arg("seed"))
      .def("step", &PyEnv::Step, py::arg("actions"), py::arg("reward") = py::none())
      .def("scripted_actions", &PyEnv::ScriptedActions, py::arg("name"))
      .def("episode_step", &PyEnv::EpisodeStep);
}

}  // namespace rewardc::python
