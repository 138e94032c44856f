# The interactive session (issue 25). relight_ui_model: the plain-C++ model the window drives
# (the rig, selection, undo, snapshots, saving; replayed events), no GLFW, Vulkan or ImGui.
add_library(relight_ui_model STATIC session.cpp replay.cpp)
target_link_libraries(relight_ui_model PUBLIC relight_scene nlohmann_json::nlohmann_json)
