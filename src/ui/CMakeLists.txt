# The interactive session (issue 25). relight_ui_model: the plain-C++ model the window drives
# (the rig, selection, undo, snapshots, saving; replayed events), no GLFW, Vulkan or ImGui.
add_library(relight_ui_model STATIC session.cpp replay.cpp aov.cpp)
target_link_libraries(relight_ui_model PUBLIC relight_scene nlohmann_json::nlohmann_json)

# relight_ui: the window (GLFW, a Vulkan swapchain on the relighting device, Dear ImGui 1.86 with
# its GLFW and Vulkan backends from Debian's libimgui-dev) and the viewer that drives the model.
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
add_library(relight_ui STATIC window.cpp viewport.cpp view.cpp)
target_include_directories(relight_ui PRIVATE ${IMGUI_INCLUDEDIR}/backends)
target_link_libraries(relight_ui PUBLIC relight_ui_model relight_engine relight_gpu PRIVATE PkgConfig::GLFW
  PkgConfig::IMGUI relight_warnings)
