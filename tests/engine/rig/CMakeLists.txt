# Tests of engine/rig: the dynamic single-wheel testbed (quasi-static vs dynamic cross-check,
# determinism on one and two threads, rejected input, recorded failures) and the ODE runtime's
# error handling.
roverlab_add_test(rig_test SOURCES single_wheel_rig_test.cpp ode_runtime_test.cpp
  LIBS roverlab_rig PkgConfig::ODE)
