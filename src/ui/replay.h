#pragma once
// `relight view --replay EVENTS.json`: a scripted session for tests (issue 25). The file is an
// object whose "events" is a list, each event an object of one key:
//
//   {"select": NAME}                     select the light (replacing the selection)
//   {"set": {KEY: VALUE, ...}}           set parameters of the primary selected light (scene format
//                                        keys and units; one undo step)
//   {"click": [x, y]}                    a click in the frame (window: pick, place or aim by mode)
//   {"drag": {"from": [x, y], "to": [x, y], "frames": N}}   a drag over N frames (window)
//   {"wheel": DY}                        mouse wheel (window: depth of the selected light)
//   {"key": NAME}                        a key: "ctrl+z", "ctrl+shift+z", "delete", "m", "s", "escape", ...
//   {"snapshot": NAME}                   snapshot the rig (model) and the frame (window)
//   {"screenshot": "out.png"}            the window's pixels (window)
//   {"save": "rig.json"}                 save: a scene session's scene (Session::save_scene), a
//                                        shot session's keyframe at its frame (save_shot_keyframe)
//   {"wait": N}                          N frames (window)
//   {"mode": "place" | "aim" | "move"}   what clicks and drags do (window)
//   {"add": TYPE}                        add a point, spot, directional or rect light
//   {"solo": NAME}, {"mute": NAME}       toggle the light's solo or mute
//   {"undo": true}, {"redo": true}
//   {"frame": N}                         go to a frame of the shot
//   {"look": {"aov": NAME, "exposure": STOPS, "raw": BOOL}}   the View panel (window)
//   {"environment": {"enabled": B, "intensity": X, "exposure": STOPS, "tint": [r, g, b],
//                    "rotation": DEG | {"axis": [x, y, z], "angle": DEG}, "mode": "prt" | "irradiance",
//                    "file": "map.exr"}}
//                                        the Environment panel (any of them): the look is one undo
//                                        step of the session (Session::set_environment, saved); the
//                                        mode and another map are the window's (not saved)
//
// Coordinates are in the frame's own pixels (x right, y down, from the top-left corner).
// Relative paths (screenshot, save) are relative to the events file's folder. Strict: an
// unknown event or key, a wrong type or a missing field is one Error naming the file, the
// event's index and the key ("events.json: events[3].drag.frames: must be an integer >= 1").
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/math.h"
#include "scene/scene.h"
#include "ui/session.h"

namespace relight::ui {

struct Event {
  enum class Kind {
    Select, Set, Click, Drag, Wheel, Key, Snapshot, Screenshot, Save, Wait, Mode, Add, Solo, Mute, Undo, Redo, Frame,
    Look, Environment
  };
  enum class Mode { Place, Aim, Move };
  Kind kind = Kind::Wait;
  std::string file;   // the events file, for messages
  size_t index = 0;   // in its "events"
  std::string name;   // select, solo, mute: the light; snapshot: its name; key: the key, normalised
                      // (lower case, modifiers as "ctrl+shift+alt+"); screenshot, save: the path, resolved
  nlohmann::json values;  // set: {KEY: VALUE, ...}; look: {"aov": NAME, "exposure": STOPS, "raw": BOOL};
                          // environment: {"enabled", "mode", "intensity", "exposure", "tint", "rotation", "file"}
                          // (any of them; "rotation" a number or {"axis", "angle"}; "file" resolved
                          // against the events file's folder)
  Vec2 at;            // click: the point; drag: from
  Vec2 to;            // drag: to
  int count = 0;      // drag: frames (>= 1); wait: frames (>= 0); frame: the shot frame
  float delta = 0;    // wheel: DY
  Mode mode = Mode::Place;            // mode
  Light::Type light_type = Light::Type::Point;  // add
  // "events.json: events[3]" (and ".KEY" after it in messages).
  std::string where() const;
};

const char* event_kind_name(Event::Kind k);  // "select", "set", ...

// Parses an events file. Throws Error naming the file, event index and key.
std::vector<Event> load_events(const std::filesystem::path& path);
// The same from JSON already read (`file` names it in errors and resolves relative paths).
std::vector<Event> parse_events(const nlohmann::json& root, const std::string& file);

// Normalises a key name ("Ctrl+Shift+Z" -> "ctrl+shift+z"); Error (naming `where`) for a key
// the window does not know. Keys: a-z, 0-9, f1-f12, escape, delete, backspace, enter, tab,
// space, left, right, up, down, home, end, pageup, pagedown, plus, minus, with any of ctrl,
// shift, alt.
std::string normalize_key(const std::string& key, const std::string& where);

// The model's shortcuts: ctrl+z undo; ctrl+shift+z and ctrl+y redo; delete and backspace remove
// the selection; ctrl+d duplicates it; m and s toggle its mute and solo; ctrl+a selects all;
// escape cancels the open gesture, else clears the selection. Returns false (nothing done) for
// any other key: the window's.
bool apply_shortcut(Session& session, const std::string& key);

// Applies an event that is an edit of the model (select, set, add, solo, mute, undo, redo,
// frame, save, the keys of apply_shortcut, a snapshot's name, an environment event's look) and
// returns true when the window has nothing more to do for it. Returns false for the events the
// window handles (click, drag, wheel, screenshot, wait, mode, look, other keys), for snapshot,
// whose name it has registered (the window stores the frame), and for an environment event with
// a "mode" or "file" (the window's). Errors are prefixed with the event's where().
bool apply_model_event(Session& session, const Event& event);

}  // namespace relight::ui
