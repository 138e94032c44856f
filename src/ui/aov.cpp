#include "ui/aov.h"

#include "core/error.h"

namespace relight::ui {

namespace {
const char* const kAovNames[] = {"beauty", "direct", "indirect", "albedo", "normals", "error", "env"};
}  // namespace

const char* aov_name(Aov aov) { return kAovNames[static_cast<int>(aov)]; }

Aov parse_aov(const std::string& name) {
  for (int i = 0; i < 7; ++i)
    if (name == kAovNames[i]) return static_cast<Aov>(i);
  throw Error("'" + name + "' is not an AOV (beauty, direct, indirect, albedo, normals, error, env)");
}

}  // namespace relight::ui
