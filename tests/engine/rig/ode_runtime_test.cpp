// The ODE runtime's error handling: an ODE internal assertion (a degenerate state inside
// dWorldStep) becomes an OdeError that unwinds through libode's frames instead of abort(), the
// world is destroyed cleanly while it unwinds, and ODE stays usable afterwards.
#include <gtest/gtest.h>

#include <ode/ode.h>

#include <limits>

#include "engine/rig/ode_runtime.hpp"

namespace roverlab::rig {
namespace {

// Times the failing world is built, stepped and destroyed: enough that leaked or corrupted
// ODE state (the threading implementation left mid-step) would show in the later steps.
constexpr int kRepetitions = 20;

// Two bodies on a hinge; an infinite torque on one makes its angular velocity non-finite, and
// ODE's quaternion normalisation inside dWorldStep fails its assertion ("!bSafeNormalize4Fault").
void step_with_infinite_torque() {
  OdeWorld world;
  dWorldID w = world.get();
  dBodyID a = dBodyCreate(w);
  dBodyID b = dBodyCreate(w);
  dMass mass;
  dMassSetSphereTotal(&mass, 1.0, 0.1);
  dBodySetMass(a, &mass);
  dBodySetMass(b, &mass);
  dJointID hinge = dJointCreateHinge(w, nullptr);
  dJointAttach(hinge, a, b);
  dJointSetHingeAnchor(hinge, 0.0, 0.0, 0.0);
  dJointSetHingeAxis(hinge, 0.0, 1.0, 0.0);
  const double infinite = std::numeric_limits<double>::infinity();
  dBodyAddTorque(b, infinite, infinite, 0.0);
  dWorldStep(w, 1e-3);
}

// A healthy world: one body falling freely for 100 steps; returns its height [m].
double fall_for_100_steps() {
  OdeWorld world;
  dWorldSetGravity(world.get(), 0.0, 0.0, -9.80665);
  dBodyID body = dBodyCreate(world.get());
  dMass mass;
  dMassSetSphereTotal(&mass, 1.0, 0.1);
  dBodySetMass(body, &mass);
  for (int i = 0; i < 100; ++i) EXPECT_NE(dWorldStep(world.get(), 1e-3), 0);
  return dBodyGetPosition(body)[2];
}

TEST(OdeRuntime, AnOdeAssertionInsideTheStepThrowsInsteadOfAborting) {
  ensure_ode_thread_data();
  for (int i = 0; i < kRepetitions; ++i) {
    try {
      step_with_infinite_torque();
      ADD_FAILURE() << "dWorldStep with an infinite torque did not report an ODE error";
    } catch (const OdeError& error) {
      EXPECT_NE(std::string(error.what()).find("ODE"), std::string::npos) << error.what();
    }
  }
  // ODE still works, and a healthy world's result is unchanged: z = -g t (t + dt) / 2 for ODE's
  // semi-implicit Euler over 100 steps of 1 ms (velocity first, then position).
  const double expected_m = -9.80665 * 0.1 * 0.101 / 2.0;
  constexpr double kRoundOffTolerance_m = 1e-12;  // 100 additions of ~1e-5 m
  EXPECT_NEAR(fall_for_100_steps(), expected_m, kRoundOffTolerance_m);
}

}  // namespace
}  // namespace roverlab::rig
