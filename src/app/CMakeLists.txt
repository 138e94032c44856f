# The relight binary: main.cpp runs the subcommand given; each registers itself (*_cmd.cpp).
add_executable(relight main.cpp common.cpp reference_cmd.cpp samples_cmd.cpp precompute_cmd.cpp info_cmd.cpp
  render_cmd.cpp compare_cli_cmd.cpp compare_cmd.cpp bench.cpp view_cmd.cpp)
target_include_directories(relight PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(relight PRIVATE relight_ui relight_engine relight_reference relight_transfer relight_gpu CLI11::CLI11 TBB::tbb nlohmann_json::nlohmann_json)
