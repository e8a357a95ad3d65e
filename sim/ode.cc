#include "sim/ode.h"

#include <mutex>

namespace rewardc::sim {

void EnsureOdeThreadData() {
  // dInitODE2 may be called only once until dCloseODE; ODE stays open for the
  // life of the process.
  static std::once_flag init_once;
  std::call_once(init_once, [] { dInitODE2(0); });
  thread_local bool allocated = false;
  if (!allocated) {
    dAllocateODEDataForThread(dAllocateMaskAll);
    allocated = true;
  }
}

OdeWorld::OdeWorld() {
  EnsureOdeThreadData();
  world_ = dWorldCreate();
  threading_ = dThreadingAllocateSelfThreadedImplementation();
  dWorldSetStepThreadingImplementation(world_, dThreadingImplementationGetFunctions(threading_),
                                       threading_);
}

OdeWorld::~OdeWorld() {
  dWorldSetStepThreadingImplementation(world_, nullptr, nullptr);
  dWorldDestroy(world_);  // also destroys its bodies and joints
  dThreadingFreeImplementation(threading_);
}

std::string OdeVersion() {
  std::string text = std::string("ODE ") + REWARDC_ODE_VERSION;
  text += dCheckConfiguration("ODE_double_precision") ? " (double precision)" : " (single precision)";
  return text;
}

}  // namespace rewardc::sim
