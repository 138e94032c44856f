# The frame engine: the one relighting object the CLI (render, shots, bench) and the window drive.
add_library(relight_engine STATIC frame_engine.cpp levels.cpp)
target_link_libraries(relight_engine PUBLIC relight_gpu relight_transfer relight_scene relight_warnings
  PRIVATE TBB::tbb)

# The GPU relighter's light cache (src/gpu/light_cache.cpp: plain C++, no Vulkan) belongs to
# relight_gpu; added from here (src/gpu/CMakeLists.txt was not this change's to edit): it can move
# into relight_gpu's source list there.
target_sources(relight_gpu PRIVATE ${PROJECT_SOURCE_DIR}/src/gpu/light_cache.cpp)
