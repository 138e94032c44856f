add_library(relight_reference STATIC pathtracer.cpp bidir.cpp)
target_link_libraries(relight_reference PUBLIC relight_scene PRIVATE TBB::tbb)
