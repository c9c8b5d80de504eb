// ODE process/thread set-up and the world handle (see ode_runtime.hpp; docs/architecture.md
// "Threads, ODE and HDF5").
#include "engine/rig/ode_runtime.hpp"

#include <ode/ode.h>
#include <ode/threading_impl.h>

#include <mutex>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

// The soil forces are computed in double and the determinism tests compare bit patterns:
// the single-precision ODE build is not supported (the CMake check says the same earlier).
static_assert(std::is_same_v<dReal, double>, "roverlab_rig needs ODE built with dDOUBLE");

namespace roverlab::rig {
namespace {

// The one process-wide state of the module (see ensure_ode_initialised): ODE's dInitODE2 must
// run exactly once per process.
std::once_flag ode_init_once;  // NOLINT(cppcoreguidelines-avoid-non-const-global-variables)

}  // namespace

void ensure_ode_initialised() {
  std::call_once(ode_init_once, [] {
    if (dInitODE2(0) == 0) throw std::runtime_error("ODE: dInitODE2(0) failed");
    if (dCheckConfiguration("ODE_double_precision") == 0) {
      throw std::runtime_error(
          "ODE: the linked libode is not the double-precision build (configuration: " +
          std::string(dGetConfiguration()) + ")");
    }
  });
}

void ensure_ode_thread_data() {
  ensure_ode_initialised();
  if (dAllocateODEDataForThread(dAllocateMaskAll) == 0) {
    throw std::runtime_error("ODE: dAllocateODEDataForThread failed for this thread");
  }
}

OdeWorld::OdeWorld() {
  threading_ = dThreadingAllocateSelfThreadedImplementation();
  if (threading_ == nullptr) {
    throw std::runtime_error("ODE: dThreadingAllocateSelfThreadedImplementation failed");
  }
  world_ = dWorldCreate();
  dWorldSetStepThreadingImplementation(world_, dThreadingImplementationGetFunctions(threading_),
                                       threading_);
}

OdeWorld::~OdeWorld() { reset(); }

// The world first (it may free step resources through its threading implementation), then
// the implementation, which no object uses any more (dThreadingFreeImplementation's rule).
void OdeWorld::reset() noexcept {
  if (world_ != nullptr) dWorldDestroy(std::exchange(world_, nullptr));
  if (threading_ != nullptr) dThreadingFreeImplementation(std::exchange(threading_, nullptr));
}

OdeWorld::OdeWorld(OdeWorld&& other) noexcept
    : world_(std::exchange(other.world_, nullptr)),
      threading_(std::exchange(other.threading_, nullptr)) {}

OdeWorld& OdeWorld::operator=(OdeWorld&& other) noexcept {
  if (this != &other) {
    reset();
    world_ = std::exchange(other.world_, nullptr);
    threading_ = std::exchange(other.threading_, nullptr);
  }
  return *this;
}

}  // namespace roverlab::rig
