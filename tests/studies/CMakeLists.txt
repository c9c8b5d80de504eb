add_subdirectory(rover)

# The per-case wall-clock limit "time_limit_s" in every study type and in a sweep.
roverlab_add_test(time_limit_test SOURCES time_limit_test.cpp
  LIBS roverlab_studies roverlab_sweep)
