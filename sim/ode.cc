#include "sim/ode.h"

#include <atomic>
#include <cstdarg>
#include <cstdio>
#include <mutex>

namespace rewardc::sim {
namespace {

std::atomic<long> g_ode_messages{0};

// ODE reports solver trouble it recovers from (e.g. the exact solver's "LCP
// internal error" when contacts over-constrain a body) with dMessage, which
// by default prints a line per event: the first is printed, the rest counted.
void CountOdeMessage(int num, const char* msg, va_list ap) {
  if (g_ode_messages.fetch_add(1) == 0) {
    std::fprintf(stderr, "ODE message %d: ", num);
    std::vfprintf(stderr, msg, ap);
    std::fprintf(stderr, " (ODE recovered; further messages are not printed)\n");
  }
}

}  // namespace

long OdeMessageCount() { return g_ode_messages.load(); }

void EnsureOdeThreadData() {
  // dInitODE2 may be called only once until dCloseODE; ODE stays open for the
  // life of the process.
  static std::once_flag init_once;
  std::call_once(init_once, [] {
    dInitODE2(0);
    dSetMessageHandler(&CountOdeMessage);
  });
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

void ToOdeRotation(const double* rotation, dMatrix3 out) {
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) out[row * 4 + col] = rotation[row * 3 + col];
    out[row * 4 + 3] = 0.0;
  }
}

std::string OdeVersion() {
  std::string text = std::string("ODE ") + REWARDC_ODE_VERSION;
  text +=
      dCheckConfiguration("ODE_double_precision") ? " (double precision)" : " (single precision)";
  return text;
}

}  // namespace rewardc::sim
