# diagnose: measured-data reader, plots, setup, the diagnosis and its self-test.
find_package(PNG REQUIRED)
roverlab_add_test(diagnose_test SOURCES measured_data_test.cpp plot_test.cpp LIBS roverlab_diagnose PNG::PNG)
roverlab_add_test(diagnosis_test SOURCES diagnosis_test.cpp selftest_test.cpp
  LIBS roverlab_diagnose roverlab_app_lib LABELS validation)
# Setup rules on small synthetic data (fast: not in the validation label).
roverlab_add_test(diagnosis_setup_test SOURCES setup_rules_test.cpp
  LIBS roverlab_diagnose roverlab_app_lib)
