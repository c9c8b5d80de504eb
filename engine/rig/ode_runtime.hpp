// ODE (Open Dynamics Engine 0.16) process and thread set-up, and an owning world handle.
//
// docs/architecture.md "Data flow" fixes the ODE rules: dInitODE2 once per process,
// dAllocateODEDataForThread on every thread before it touches ODE, one dWorldID per case,
// never shared between cases or threads. One more rule is needed and is enforced here: each
// world gets its own stepping threading implementation. A world without one steps through
// ODE's single process-wide self-threaded implementation (DefaultThreadingHolder in ODE's
// default_threading.cpp), which has no locking: two threads calling dWorldStep on different
// worlds at once corrupt its job list ("ODE INTERNAL ERROR 1: assertion
// current_job->m_dependencies_count != 0 ... ReleaseAJob", seen in tests/engine/rig), as the
// documentation of dWorldSetStepThreadingImplementation and
// dThreadingAllocateSelfThreadedImplementation warns.
// This header includes no ODE header (ODE is a private dependency of roverlab_rig); the handle
// names ODE's opaque structs directly.
#pragma once

#include <stdexcept>

struct dxWorld;                   // ODE's opaque world: dWorldID is `dxWorld*` (ode/common.h)
struct dxThreadingImplementation;  // dThreadingImplementationID (ode/threading.h)

namespace roverlab::rig {

/// An error ODE reported through dError or dDebug (an internal assertion such as
/// "!bSafeNormalize4Fault" on a degenerate state, or a usage error such as a non-positive mass).
/// ODE's own handlers print and call abort(); the handlers ensure_ode_initialised() installs
/// throw this instead, so the error unwinds out of the ODE call (libode is C++ built with unwind
/// tables; tests/engine/rig/ode_runtime_test.cpp checks it) and fails the case that made it.
/// Catch it outside the scope of the OdeWorld it came from (see ~OdeWorld).
class OdeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Initialises ODE for the process: dInitODE2(0) exactly once, however many threads call it
/// and however often, and installs the error and debug handlers that throw OdeError.
/// Thread-safe.
///
/// The std::once_flag behind it is the one piece of process-wide state in roverlab_rig. ODE
/// requires it: dInitODE2 sets up library-global tables and must run once, before any thread
/// uses ODE. dCloseODE is deliberately never called (the process ends ODE's lifetime; closing
/// it while another thread still steps a world would be undefined).
///
/// Also checks that the linked libode is the double-precision build (its configuration
/// string must contain "ODE_double_precision"), since the headers alone cannot tell.
/// @throws std::runtime_error if dInitODE2 fails or the library is not double precision
///         (a later call then retries: call_once does not latch on an exception).
void ensure_ode_initialised();

/// Allocates ODE's thread-local data for the calling thread
/// (dAllocateODEDataForThread(dAllocateMaskAll)). Safe to call repeatedly on the same thread:
/// ODE ignores flags that are already allocated. Calls ensure_ode_initialised() first.
/// The data is released automatically when the thread exits (ODE's automatic resource
/// tracking, the default of dInitODE2(0)).
/// @throws std::runtime_error if ODE cannot allocate the data (out of memory).
void ensure_ode_thread_data();

/// Owning, move-only handle of one ODE world and of the world's own self-threaded stepping
/// implementation (see the banner: required for worlds stepped in parallel). Destroying it
/// destroys every body and every joint created in the world outside a joint group
/// (dWorldDestroy), then the threading implementation — unless an exception is unwinding
/// through the destructor (an OdeError thrown inside dWorldStep): the step's job list is then
/// left unfinished, and freeing the implementation would fail ODE's assertion
/// "m_job_list == NULL" inside a destructor (std::terminate). In that case the world is
/// destroyed and the implementation (about 66 kB) is deliberately not freed.
/// Create it on a thread that has called ensure_ode_thread_data(); use it on one thread at a
/// time.
class OdeWorld {
 public:
  /// Creates an empty world (dWorldCreate): zero gravity, ODE's default ERP and CFM, stepping
  /// on its own dThreadingAllocateSelfThreadedImplementation.
  /// @throws std::runtime_error if ODE cannot allocate the threading implementation.
  OdeWorld();
  ~OdeWorld();
  OdeWorld(OdeWorld&& other) noexcept;
  OdeWorld& operator=(OdeWorld&& other) noexcept;
  OdeWorld(const OdeWorld&) = delete;
  OdeWorld& operator=(const OdeWorld&) = delete;

  /// The dWorldID (nullptr after a move).
  [[nodiscard]] dxWorld* get() const { return world_; }

 private:
  void reset() noexcept;

  dxWorld* world_ = nullptr;
  dxThreadingImplementation* threading_ = nullptr;
  /// std::uncaught_exceptions() when the world was created: more at destruction means the
  /// destructor runs during unwinding.
  int uncaught_at_creation_ = 0;
};

}  // namespace roverlab::rig
