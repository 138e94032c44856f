# The frame engine: the one relighting object the CLI (render, shots, bench) and the window drive.
add_library(relight_engine STATIC frame_engine.cpp levels.cpp)
target_link_libraries(relight_engine PUBLIC relight_gpu relight_transfer relight_env relight_scene relight_warnings
  PRIVATE TBB::tbb)

