# Environment lighting per frame (issue 27): the map's SH coefficients, rotated, scaled and
# tinted, against the transfer's per-pixel environment vectors; their CPCA compression (cpca.h).
add_library(relight_env STATIC env_lighting.cpp cpca.cpp)
target_link_libraries(relight_env PUBLIC relight_sh relight_transfer PRIVATE TBB::tbb)
