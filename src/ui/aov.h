#pragma once
// The viewport's AOVs by name (the View panel's list, replayed "look" events).
#include <string>

namespace relight::ui {

enum class Aov { Beauty, Direct, Indirect, Albedo, Normals, Error };
const char* aov_name(Aov aov);
// "beauty", "direct", "indirect", "albedo", "normals", "error"; throws Error otherwise.
Aov parse_aov(const std::string& name);

}  // namespace relight::ui
