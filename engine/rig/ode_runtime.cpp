// ODE process/thread set-up and the world handle (see ode_runtime.hpp; docs/architecture.md
// "Threads, ODE and HDF5").
#include "engine/rig/ode_runtime.hpp"

#include <ode/ode.h>
#include <ode/threading_impl.h>

#include <cstdarg>
#include <cstdio>
#include <exception>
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

// Longest ODE message kept in an OdeError [characters] (ODE's own are below 200).
constexpr std::size_t kOdeMessageCapacity = 512;

// The handlers of dError and dDebug: ODE calls abort() when they return, so they never do.
[[noreturn]] void throw_ode_error(const char* kind, int number, const char* format,
                                  va_list arguments) {
  char text[kOdeMessageCapacity];
  std::vsnprintf(text, sizeof text, format, arguments);
  throw OdeError(std::string("ODE ") + kind + " " + std::to_string(number) + ": " + text);
}
void on_ode_error(int number, const char* format, va_list arguments) {
  throw_ode_error("error", number, format, arguments);
}
void on_ode_debug(int number, const char* format, va_list arguments) {
  throw_ode_error("internal error", number, format, arguments);
}

}  // namespace

void ensure_ode_initialised() {
  std::call_once(ode_init_once, [] {
    if (dInitODE2(0) == 0) throw std::runtime_error("ODE: dInitODE2(0) failed");
    if (dCheckConfiguration("ODE_double_precision") == 0) {
      throw std::runtime_error(
          "ODE: the linked libode is not the double-precision build (configuration: " +
          std::string(dGetConfiguration()) + ")");
    }
    // dMessage (warnings such as an LCP that ended early) returns to ODE and does not abort:
    // its default handler, a line on stderr, stays.
    dSetErrorHandler(on_ode_error);
    dSetDebugHandler(on_ode_debug);
  });
}

void ensure_ode_thread_data() {
  ensure_ode_initialised();
  if (dAllocateODEDataForThread(dAllocateMaskAll) == 0) {
    throw std::runtime_error("ODE: dAllocateODEDataForThread failed for this thread");
  }
}

OdeWorld::OdeWorld() : uncaught_at_creation_(std::uncaught_exceptions()) {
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
// the implementation, which no object uses any more (dThreadingFreeImplementation's rule). While
// an exception unwinds (an OdeError from inside dWorldStep), the implementation is left
// allocated: see ~OdeWorld in ode_runtime.hpp.
void OdeWorld::reset() noexcept {
  if (world_ != nullptr) dWorldDestroy(std::exchange(world_, nullptr));
  if (threading_ == nullptr) return;
  if (std::uncaught_exceptions() > uncaught_at_creation_) {
    threading_ = nullptr;
    return;
  }
  dThreadingFreeImplementation(std::exchange(threading_, nullptr));
}

OdeWorld::OdeWorld(OdeWorld&& other) noexcept
    : world_(std::exchange(other.world_, nullptr)),
      threading_(std::exchange(other.threading_, nullptr)),
      uncaught_at_creation_(other.uncaught_at_creation_) {}

OdeWorld& OdeWorld::operator=(OdeWorld&& other) noexcept {
  if (this != &other) {
    reset();
    world_ = std::exchange(other.world_, nullptr);
    threading_ = std::exchange(other.threading_, nullptr);
    uncaught_at_creation_ = other.uncaught_at_creation_;
  }
  return *this;
}

}  // namespace roverlab::rig
