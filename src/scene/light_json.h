#pragma once
// One light in the JSON scene format (scenes/README.md, "lights"): read with the scene loader's
// keys, validation and messages, and written back in the same format. The scene loader, the
// interactive session (src/ui) and its saved files share these.
#include <nlohmann/json.hpp>
#include <string>

#include "scene/scene.h"

namespace relight {

// Parses and checks one light entry. `file` and `key` name it in errors
// ("scene.json: lights[1].coneAngle: must be in (0, 90] degrees"); `key` may be any prefix
// ("lights 'warm_spot'"). Strict: an unknown key, a wrong type, a key the light's type does not
// take, or an out-of-range value throws Error.
Light light_from_json(const nlohmann::json& j, const std::string& file, const std::string& key);

// The entry that reads back (light_from_json) as `l` up to float round-off: type, name,
// position (not for directional lights, which have none in the format), direction, color,
// intensity, exposure, coneAngle (degrees) and softness (spot), size and up (rect: up is the
// direction of the rect's v edge), enabled, shadows. Numbers are the shortest decimals that
// read back as the same floats (0.3, not 0.30000001192092896).
nlohmann::json light_to_json(const Light& l);

// The shortest decimal that reads back as `f` (as a double, for nlohmann::json).
double json_float(float f);
// The type's name in the format ("point", "spot", "directional", "rect").
const char* light_type_name(Light::Type t);

namespace detail {
class JsonObject;
// "direction" or "target" of `o` (exclusive; a target is aimed at from `from`), normalised;
// `dflt` when neither is given and not `required`. Shared with the camera.
Vec3 parse_aim(JsonObject& o, const Vec3& from, bool required, Vec3 dflt);
}  // namespace detail

}  // namespace relight
