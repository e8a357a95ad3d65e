// The parts of the _rewardc extension, each registered by its own file.
#pragma once

#include <pybind11/pybind11.h>

namespace rewardc::python {

namespace py = pybind11;

void RegisterTasks(py::module_& m);   // tasks.cc: tasks(), Task, Observable, SuccessGoal, Metric
void RegisterCheck(py::module_& m);   // check.cc: check(), explain(), Diagnostic
void RegisterReward(py::module_& m);  // reward.cc: compile(), Reward, Param
void RegisterEnv(py::module_& m);     // env.cc: the simulator core under rewardc.VecEnv

}  // namespace rewardc::python
