// rewardc.Reward: a compiled reward evaluated on numpy arrays.
//
// Consumes: a reward's text and its task (compiled by compiler::Compile),
// then per call a mapping from observable name to an array of N envs
// ((N,) or (N, dim), float64 or float32, any strides). Produces: N totals
// and N values per component, as numpy arrays, the program's own numbers
// (non-finite values kept, as `rewardc reward` reports them).
//
// float64 arrays are read where they are, whatever their strides (the
// program takes them as runtime::ObsColumns); float32 arrays the reward
// reads are converted into the program's component-major batch
// (runtime/obs_layout.h). One mutex per reward guards the program's scratch
// registers, that batch and the column table:
// calls from several Python threads are serialised, never mixed; it is
// always taken with the GIL released, so a waiting thread never blocks
// the interpreter.
#pragma once

#include <pybind11/pybind11.h>

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "compiler/compile.h"
#include "python/check.h"
#include "python/convert.h"
#include "runtime/obs_layout.h"

namespace rewardc::python {

class PyReward {
 public:
  PyReward(TaskPtr task, std::unique_ptr<compiler::Compiled> compiled);

  const TaskPtr& task() const { return task_; }
  const compiler::Compiled& compiled() const { return *compiled_; }
  runtime::Program& program() { return *compiled_->program; }
  const runtime::Program& program() const { return *compiled_->program; }
  const runtime::ObsLayout& layout() const { return compiled_->layout; }
  // Whether the program reads field f of the layout.
  bool reads(int field) const { return reads_[field]; }
  std::mutex& mutex() { return mutex_; }

  // reward(obs) -> (rewards, components)
  py::tuple Call(py::handle obs);
  int64_t last_non_finite() const { return last_non_finite_; }
  // The components' names as str, in the program's order (made once).
  const std::vector<py::object>& component_keys() const { return component_keys_; }

  // The names (or line:col, role@line:col) of values -> new values, all or none applied.
  void SetParams(py::handle values);
  void ResetParams();
  std::string SourceWithParams();
  // The task constants' current values as a constants overlay
  // (tasks::FormatConstantOverlay); empty when the reward reads none.
  std::string ConstantsOverlay();

  bool native_requested = false;  // compile(..., native=True)
  std::string native_error;       // why the kernel was not built, when it was asked for

 private:
  // Fields up to which Call keeps its inputs on the stack.
  static constexpr size_t kInlineFields = 16;
  // Envs x (ops + 1) from which Call releases the GIL while evaluating.
  static constexpr ptrdiff_t kReleaseGilWork = 16384;
  static constexpr size_t kMaxCachedKeys = 64;
  // The field an obs key names, or a ValueError; needs the GIL (it guards key_fields_).
  int FieldOf(py::handle key);

  TaskPtr task_;
  std::unique_ptr<compiler::Compiled> compiled_;  // heap: the batch points at its layout
  std::vector<bool> reads_;                       // (fields of the layout)
  std::mutex mutex_;
  runtime::ObsBatch batch_;                 // float32 inputs; reused while N stays the same
  std::vector<const double*> columns_;      // (total_dim) where each component is read,
  std::vector<ptrdiff_t> strides_;          // (total_dim) see runtime::ObsColumns
  std::vector<py::object> component_keys_;  // the components' names as str, made once
  // obs keys met before (str objects, held) -> their fields: a dict built
  // once and passed on every call is looked up by address
  std::vector<std::pair<py::object, int>> key_fields_;
  std::atomic<int64_t> last_non_finite_ = 0;  // read without the mutex
};

}  // namespace rewardc::python
