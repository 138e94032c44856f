add_library(relight_transfer STATIC f_tiles.cpp haar.cpp kernel.cpp transfer.cpp precompute.cpp env_precompute.cpp relight_cpu.cpp direct_lanes.cpp coarse_grid.cpp probes.cpp rows_cpu.cpp)
target_link_libraries(relight_transfer PUBLIC relight_gather PRIVATE TBB::tbb relight_sh)
