add_library(relight_gather STATIC view_samples.cpp gather_samples.cpp)
target_link_libraries(relight_gather PUBLIC relight_scene PRIVATE TBB::tbb)
