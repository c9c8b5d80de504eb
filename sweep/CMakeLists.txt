# sweep: sweep files (expansion, the SweepStudy wrapper), case scheduling on oneTBB with
# resume and sharding, and the ordered parallel map of the writer (a header template: TBB public).
add_library(roverlab_sweep case_runner.cpp expansion.cpp sweep_study.cpp)
target_include_directories(roverlab_sweep PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(roverlab_sweep PUBLIC roverlab_studies TBB::tbb PRIVATE roverlab_rig)
