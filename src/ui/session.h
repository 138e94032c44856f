#pragma once
// The interactive session's model (issue 25): the light rig an artist edits in `relight view`,
// its selection, undo history, snapshots and saving. Plain C++: the window (GLFW, Vulkan,
// ImGui) is a view over it and drives it; every edit goes through one of the edit functions
// below, so every edit is undoable, marks the session dirty and can be replayed (replay.h).
//
// Lights are addressed by index into lights() (indices shift when lights are added or
// removed) or found by name (names are unique and non-empty: lights the scene leaves unnamed or
// names twice get a unique name when the session opens). Errors a user can cause (a bad value,
// a duplicate name, an index out of range, a file that cannot be written) throw relight::Error
// naming the light and key ("lights 'warm_spot'.coneAngle: must be in (0, 90] degrees") and
// leave the session as it was.
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "scene/scene.h"
#include "scene/shot.h"

namespace relight::ui {

// One light of the session's rig.
struct SessionLight {
  Light light;
  // Monitoring switches (a frame's effective_lights; never saved into a scene or shot):
  // a soloed light is lit alone (with the other soloed ones); a muted light is off. Mute wins.
  bool solo = false, mute = false;
  // How the artist last gave the aim and colour, so a save writes them back that way: the point
  // of the last aim (or "target"), the kelvin of the last "temperature". Only used while they
  // still give the light's direction and colour exactly.
  std::optional<Vec3> target;
  std::optional<float> temperature;
  // A rect's width and height as given (its edges are unit vectors times these), so aiming
  // and saving do not walk its size by float round-off.
  Vec2 size;
  // Identity across edits, undo and saves (duplicates get new ones); ties the light to the
  // scene or shot entry it came from.
  uint64_t id = 0;
};

// The environment's look in a session over a scene with an environment: what the window's
// Environment panel edits, in the scene format's and shots' own names and units
// (scenes/README.md): saved into the scene's "environment", keyed in a shot's. The map itself is
// the scene's (or the shot's "file"): not part of the look.
struct SessionEnvironment {
  bool enabled = true;
  float intensity = 1;  // >= 0
  float exposure = 0;   // stops, on top of intensity
  Vec3 tint{1, 1, 1};   // linear RGB multiplier, each >= 0
  // The rotation as the formats give it: the map is read at the direction turned by `angle`
  // degrees about `axis` (right-handed), i.e. the environment turns by -angle. Axis +Y is the
  // formats' plain "rotation": DEG.
  Vec3 axis{0, 1, 0};   // unit
  float angle = 0;      // degrees
  // Map to world, as Environment::rotation_matrix() (rot(axis, -angle)).
  Mat3 rotation() const;
  // As Shot::environment_at gives a frame's look (what a frame engine takes).
  EnvironmentLook look() const;
};
// Every value equal (==: -0 equals 0).
bool operator==(const SessionEnvironment& a, const SessionEnvironment& b);
inline bool operator!=(const SessionEnvironment& a, const SessionEnvironment& b) { return !(a == b); }

class Session {
 public:
  // The scene's lights. `scene.source` is the file save_scene rewrites (.json) or stands beside
  // (.gltf/.glb). Only the lights, bounds and source are kept (not the geometry).
  explicit Session(const Scene& scene);
  // The shot's lights at `frame` (Shot::lights_at; the shot is bound to `scene` here, as
  // bind_shot does). Throws Error when `frame` is outside the shot's range.
  Session(const Shot& shot, const Scene& scene, int frame);

  // ---- The rig ------------------------------------------------------------------------------
  const std::vector<SessionLight>& lights() const { return state_.lights; }
  size_t size() const { return state_.lights.size(); }
  const Light& light(size_t i) const;  // throws Error for an index out of range
  std::optional<size_t> find(const std::string& name) const;
  size_t index_of(const std::string& name) const;  // throws Error naming the missing light
  // The lights a frame renders: every light of the rig in order, with `enabled` false for the
  // lights that are off: disabled ones, muted ones, and, when any light is soloed, the ones
  // not soloed. Mute wins over solo.
  std::vector<Light> effective_lights() const;
  bool lit(size_t i) const;  // effective_lights()[i].enabled

  // ---- The environment's look (a scene with an environment; none otherwise) ------------------
  const std::optional<SessionEnvironment>& environment() const { return state_.env; }
  bool has_environment() const { return state_.env.has_value(); }

  // ---- Selection (not an undo step of its own; undo and redo restore it with the rig) --------
  void select(size_t i, bool extend = false);  // extend: add to the selection; i becomes primary
  void select(const std::string& name, bool extend = false);
  void deselect(size_t i);
  void select_all();
  void clear_selection();
  const std::set<size_t>& selection() const { return state_.selection; }
  std::optional<size_t> primary() const { return state_.primary; }

  // ---- Edits: each one is an undo step (or part of the open gesture) and marks dirty ---------
  // A new light named "<type>_N" at the centre of the scene's bounds, shining down (a
  // directional light's position is only where its gizmo is drawn), with an intensity that
  // gives about 1 W/m^2 half the scene's size away; selected. Returns its index.
  size_t add(Light::Type type);
  // Copies named "<name>_copy" ("<name>_copy2", ...), inserted after the last of `lights`;
  // the copies become the selection. Returns their indices.
  std::vector<size_t> duplicate(std::set<size_t> lights);
  void remove(std::set<size_t> lights);
  // Refuses an empty name or one another light has (Error naming the light).
  void rename(size_t i, const std::string& name);
  // One parameter in the scene format's keys and units: "intensity", "exposure", "color" or
  // "temperature" (K), "position", "direction" or "target" (a point to aim at), "coneAngle"
  // (degrees), "softness", "size" ([w, h], rect), "up" (rect), "enabled", "shadows", "name".
  // Validated as the scene loader validates a light (a key the light's type does not take, a
  // wrong type, a value out of range: Error naming the light and key). Only the parameter set
  // changes (the others stay bit for bit); a rect keeps its size when aimed and its
  // orientation when resized. A directional light's "position" and "target" move and aim its
  // gizmo point (the format gives it no position).
  void set(size_t i, const std::string& key, const nlohmann::json& value);
  // Several at once ({KEY: VALUE, ...}), as one undo step; all or nothing. "position" is
  // applied before "target".
  void set(size_t i, const nlohmann::json& values);
  void set_enabled(size_t i, bool on);
  void set_solo(size_t i, bool on);
  void set_mute(size_t i, bool on);
  // Solo (mute) all of `lights`, or, when all of them are already soloed (muted), none.
  void toggle_solo(const std::set<size_t>& lights);
  void toggle_mute(const std::set<size_t>& lights);
  // Master dimmer: multiplies the intensity of each of `lights` by `factor` (>= 0).
  void dim(const std::set<size_t>& lights, float factor);
  // Moves the light (its direction is kept; a directional light's gizmo point).
  void move(size_t i, const Vec3& position);
  // Aims the light at `target` from its position (spot, rect, directional).
  void aim(size_t i, const Vec3& target);
  // Places the light `distance` off a surface point along the surface's normal, aimed back at
  // the point (spot, rect, directional).
  void place(size_t i, const Vec3& point, const Vec3& normal, float distance);
  // The environment's look, any of {"enabled": B, "intensity": X (>= 0), "exposure": STOPS,
  // "tint": [r, g, b] (each >= 0), "rotation": DEG (about +Y) or {"axis": [x, y, z], "angle":
  // DEG}} (the scene format's keys and units), as one undo step; all or nothing. Only what is
  // given changes. An axis within 1e-6 of the current one keeps it bit for bit (the panel turns
  // about the axis it shows). Error naming "environment.KEY" for a bad value (not finite, out of
  // range, intensity x 2^exposure x tint over the largest supported radiance) or when the scene
  // has no environment.
  void set_environment(const nlohmann::json& values);
  // Restores the rig stored by snapshot(name) (its frame and environment too).
  void restore_snapshot(const std::string& name);
  // A shot session: moves to another frame of the shot, the rig and the environment's look
  // re-evaluated there (edits not
  // saved as keyframes are dropped: ask before; undo brings them back). Solo, mute and the
  // selection are kept by name. Throws Error outside the shot's range or in a scene session.
  void set_frame(int frame);

  // ---- Gestures: the edits between begin_gesture and end_gesture are one undo step -----------
  void begin_gesture(const std::string& label);  // nested calls count; the outermost label wins
  void end_gesture();                             // an unchanged rig leaves no undo step
  void cancel_gesture();                          // back to the rig as the gesture found it
  bool in_gesture() const { return gesture_depth_ > 0; }

  // ---- Undo -----------------------------------------------------------------------------------
  // Undo restores the rig, the environment's look, selection and frame exactly (bit-identical
  // lights and look). Undo or redo during a gesture ends the gesture first.
  bool undo();
  bool redo();
  bool can_undo() const { return !undo_.empty(); }
  bool can_redo() const { return !redo_.empty(); }
  std::string undo_label() const;  // "Move warm_spot"; empty when there is nothing to undo
  std::string redo_label() const;

  // ---- Snapshots: named rigs, for the window's compare (it keeps the frames) ------------------
  void snapshot(const std::string& name);  // stores (or replaces) the rig and frame under `name`
  bool has_snapshot(const std::string& name) const { return snapshots_.count(name) > 0; }
  std::vector<std::string> snapshot_names() const;  // in the order they were first taken
  std::vector<Light> snapshot_lights(const std::string& name) const;  // its effective lights
  void remove_snapshot(const std::string& name);

  // ---- State and files ------------------------------------------------------------------------
  // Edits since the last save (or since the session opened). Undoing back to a rig that is
  // what the file holds (the saved one; a shot's rig as a frame change left it) is clean again.
  bool dirty() const { return clean_.count(state_.revision) == 0; }
  // Changes whenever the rig, selection or frame changes (edits, undo, redo): a view redraws
  // when it moves.
  uint64_t revision() const { return changes_; }
  bool from_shot() const { return shot_.has_value(); }
  const Shot* shot() const { return shot_ ? &*shot_ : nullptr; }
  int frame() const { return state_.frame; }  // the shot frame (0 in a scene session)
  const std::filesystem::path& scene_path() const { return scene_path_; }

  // Writes the rig as the scene's lights. A JSON scene: the scene file (the one the session
  // opened, or last saved to) is read back and only its "lights" array is replaced; an entry
  // of a light that did not change is kept as written, one that changed keeps its other keys
  // (only the changed parameters are rewritten); every other key of the file is kept as it was
  // (relative paths are rebased when `path` is in another folder). A glTF scene has no JSON to
  // rewrite: `path` gets a rig file instead, a one-frame shot over the glTF (sceneLights false,
  // every light of the rig with all its parameters) that `relight render` and `relight view`
  // open. Solo and mute are not saved. The environment's look goes into the JSON scene's
  // "environment" object: only the keys that changed ("intensity", "exposure", "tint", "enabled",
  // "rotation" as degrees about +Y or {"axis", "angle"}), its other keys ("file") as written; a
  // scene without one gets none (a glTF has none). Atomic (temporary file and rename); the
  // written lights and look are read back and checked against the session before the rename.
  // Clears dirty. In a shot session it writes the rig and look at the current frame, and `path`
  // must not be the shot's scene.
  void save_scene(const std::filesystem::path& path);
  // A shot session: writes the shot file with a key at `frame` for every parameter in which the
  // shot at `frame` differs from the session's rig, so that the shot, rendered on the farm,
  // gives the session's lights at `frame` (usually frame()). An animated parameter gets a key
  // (added, or replacing the one at that frame: its other keys stay); a constant, or a
  // parameter the entry does not give, becomes a curve of that one key (as in a DCC, one key
  // holds at every frame; a second key elsewhere makes an animation); a scene light the shot
  // does not name gets an override entry; a light added in the session a new entry with all
  // its parameters; a light removed in the session is keyed off. The aim and colour are keyed
  // the way the entry gives them (a target curve gets a target, a temperature curve a
  // temperature; one becomes a colour curve when the session's colour is no temperature).
  // Static parameters (shadows, a rect's size and up) are written as such: they change every
  // frame. The environment's look is keyed the same way in the shot's "environment" (made
  // when the shot has none): "intensity", "exposure", "tint", "enabled" and the rotation's angle
  // ("rotation", or "rotation"."angle" in the axis form; a shot that does not key the rotation
  // gets one about the session's axis). Every other key of the shot is kept (relative paths
  // rebased when `path` is in another folder). The written shot is loaded, bound (every frame
  // checked) and compared with the rig and look before the rename; the session goes on with it.
  // Solo and mute are not saved.
  // Clears dirty. Throws Error in a scene session, for a frame outside the shot, for a scene
  // light renamed in the session (a shot cannot rename it), for shadows turned on for a scene
  // light that has them off (a shot can only turn them off), for a changed scene light whose
  // name is not its own (unnamed, or named twice in the scene), and with bind_shot's message
  // when a key makes another frame invalid (a smooth curve undershooting to a negative value),
  // and for a rotation axis other than the one the shot keys its environment's angle about (a
  // shot's axis is fixed for the whole shot).
  void save_shot_keyframe(const std::filesystem::path& path, int frame);

 private:
  struct State {
    std::vector<SessionLight> lights;
    std::optional<SessionEnvironment> env;
    std::set<size_t> selection;
    std::optional<size_t> primary;
    int frame = 0;
    uint64_t revision = 0;  // of this exact state
  };
  struct Step {
    std::string label;
    State before, after;
  };
  // Where a light of the rig came from (by SessionLight::id).
  struct Origin {
    int scene_index = -1;  // into scene_lights_ (the scene file's lights), -1: none
    int base_index = -1;   // shot sessions: into base_ (the shot's lights at the frame)
    std::string name;      // its name when the session opened or last saved
  };

  void take_scene(const std::filesystem::path& path, const Scene& scene);
  void open(const std::vector<Light>& lights, const std::vector<int>& scene_indices);
  const SessionLight& at(size_t i) const;
  std::string who(size_t i) const;  // "lights 'NAME'"
  std::string unique_name(const std::string& base, const std::set<std::string>& taken) const;
  // Runs `edit` on a copy of the state and commits it as one step (or into the gesture).
  template <class F>
  void edit(const std::string& label, F&& edit);
  void commit(const std::string& label, State next);
  void toggle(const std::set<size_t>& which, bool SessionLight::*flag, const char* on, const char* off);
  // Undo (before) or redo: the last step of `from` moves to `to`.
  bool step(std::vector<Step>& from, std::vector<Step>& to, bool before);
  void apply_set(State& s, size_t i, const nlohmann::json& values) const;
  void rebuild_shot_base();  // base_, base_ids_, base_scene_index_ and origins_ from shot_
  // The environment's look the shot gives at `frame` (none without an environment).
  std::optional<SessionEnvironment> shot_environment_at(const Shot& shot, int frame) const;
  const Origin* origin(uint64_t id) const;

  State state_;
  std::vector<Step> undo_, redo_;
  int gesture_depth_ = 0;
  std::string gesture_label_;
  State gesture_before_;
  std::set<uint64_t> clean_;   // the revisions of states the saved file holds
  uint64_t next_revision_ = 1;
  uint64_t changes_ = 0;
  uint64_t next_id_ = 1;
  std::map<std::string, State> snapshots_;
  std::vector<std::string> snapshot_order_;

  // The scene.
  std::filesystem::path scene_path_;  // the scene file (JSON or glTF)
  std::filesystem::path scene_json_;  // the JSON save_scene reads (the scene, or last saved); empty: glTF
  std::vector<Light> scene_lights_;   // the lights of scene_json_ (or of the glTF), as loaded
  std::optional<SessionEnvironment> scene_env_;  // the environment of scene_json_, as loaded
  Vec3 bounds_min_, bounds_max_;
  // The shot, bound to scene_lights_.
  std::optional<Shot> shot_;
  Scene shot_scene_;                  // lights only, for Shot::lights_at
  std::vector<Light> base_;           // shot_->lights_at(frame)
  std::vector<uint64_t> base_ids_;    // the id of each of base_ (stable across frames)
  std::vector<int> base_scene_index_; // the scene light each of base_ overrides, -1: the shot's
  std::map<uint64_t, Origin> origins_;
};

// True when `a` and `b` are the same light up to float round-off (`tolerance`, relative to
// each value's size and the scene's unit): the parameters their type uses (a point light's
// direction, a directional light's position and a spot's rect edges do not count).
bool same_light(const Light& a, const Light& b, float tolerance = 2e-6f);

}  // namespace relight::ui
