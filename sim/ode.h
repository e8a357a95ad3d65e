// What every ODE robot of sim/ shares: the process-wide initialisation of ODE
// and its per-thread data.
//
// Each robot env keeps one ODE world per env (envs never interact) and steps
// its worlds from a ThreadPool; every thread that touches ODE calls
// EnsureOdeThreadData first.
#pragma once

#include <ode/ode.h>

#include <string>

namespace rewardc::sim {

// Initialises ODE once per process and allocates its data for the calling
// thread (idempotent per thread). Every thread that steps ODE calls it.
void EnsureOdeThreadData();

// Warnings ODE raised so far in this process (solver trouble it recovered
// from); the first is printed to stderr, the others only counted.
long OdeMessageCount();

// One ODE world with its own self-threaded threading object. ODE's default
// threading object is shared by all worlds and breaks when two of them step
// at once, so a batch stepped from several threads gives each world its own.
class OdeWorld {
 public:
  OdeWorld();
  ~OdeWorld();
  OdeWorld(const OdeWorld&) = delete;
  OdeWorld& operator=(const OdeWorld&) = delete;

  dWorldID id() const { return world_; }

 private:
  dWorldID world_ = nullptr;
  dThreadingImplementationID threading_ = nullptr;
};

// A rotation (3 x 3, row-major) as ODE's matrix (3 x 4, row-major, the
// fourth column 0), for dBodySetRotation and dGeomSetRotation.
void ToOdeRotation(const double* rotation, dMatrix3 out);

// The ODE version rewardc was built against (from pkg-config) and its precision.
std::string OdeVersion();

}  // namespace rewardc::sim
