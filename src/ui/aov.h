#pragma once
// The viewport's AOVs by name (the View panel's list, replayed "look" events).
#include <string>

namespace relight::ui {

enum class Aov { Beauty, Direct, Indirect, Albedo, Normals, Error, Env };  // (Env: frames with an environment)
const char* aov_name(Aov aov);
// "beauty", "direct", "indirect", "albedo", "normals", "error", "env"; throws Error otherwise.
Aov parse_aov(const std::string& name);

}  // namespace relight::ui
