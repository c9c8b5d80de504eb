roverlab_add_test(sweep_test SOURCES expansion_test.cpp sweep_study_test.cpp batch_run_test.cpp LIBS roverlab_sweep)
