add_executable(relight main.cpp bench.cpp common.cpp render_cmd.cpp compare_cmd.cpp)
target_include_directories(relight PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(relight PRIVATE relight_engine relight_reference relight_transfer relight_gpu CLI11::CLI11 TBB::tbb nlohmann_json::nlohmann_json)
