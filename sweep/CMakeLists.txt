# sweep: sweep files (expansion, the SweepStudy wrapper) and case scheduling on oneTBB
# (case_runner: shards and the skipping of cases already done, for --resume).
add_library(roverlab_sweep case_runner.cpp expansion.cpp sweep_study.cpp)
target_include_directories(roverlab_sweep PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(roverlab_sweep PUBLIC roverlab_studies PRIVATE TBB::tbb roverlab_rig)
