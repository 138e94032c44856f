add_executable(relight main.cpp)
target_link_libraries(relight PRIVATE relight_reference relight_transfer relight_gpu CLI11::CLI11 TBB::tbb)
