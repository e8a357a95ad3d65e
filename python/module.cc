// The _rewardc extension: the C++ half of the `rewardc` package
// (python/rewardc/__init__.py re-exports it and adds VecEnv).
#include <pybind11/pybind11.h>

#include "python/bindings.h"
#include "python/convert.h"

PYBIND11_MODULE(_rewardc, m) {
  m.doc() = "rewardc's compiler, reward programs and simulators (use the rewardc package)";
  rewardc::python::RegisterExceptions(m);
  rewardc::python::RegisterTasks(m);
  rewardc::python::RegisterCheck(m);
  rewardc::python::RegisterReward(m);
  rewardc::python::RegisterEnv(m);
  m.attr("__version__") = REWARDC_VERSION;
}
