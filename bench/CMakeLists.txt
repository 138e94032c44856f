# Benchmark helpers used by bench/env.sh (not part of relight itself).
# relight_make_env: the known-answer environment maps, cleaned real maps and block means.
add_executable(relight_make_env tools/make_env.cpp)
target_link_libraries(relight_make_env PRIVATE relight_sh relight_core)
# relight_env_frames: environment frame times (PRT or the irradiance preview) through FrameEngine.
add_executable(relight_env_frames tools/env_frames.cpp)
target_link_libraries(relight_env_frames PRIVATE relight_engine relight_scene relight_transfer)
# relight_make_gltf_room: writes bench/scenes/gltf_room.gltf, gltf_room_metal.gltf, gltf_room_textured.gltf and
# gltf_room_lambert.json (the accuracy harness's furnished glTF room; bench/accuracy.sh).
add_executable(relight_make_gltf_room tools/make_gltf_room.cpp)
target_link_libraries(relight_make_gltf_room PRIVATE nlohmann_json::nlohmann_json relight_core relight_warnings)
