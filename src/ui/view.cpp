#include "ui/view.h"

#include <GLFW/glfw3.h>
#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "core/error.h"
#include "gpu/display_gpu.h"
#include "env/env_lighting.h"
#include "scene/builder.h"
#include "ui/replay.h"
#include "ui/viewport.h"
#include "ui/window.h"

namespace relight::ui {

namespace {

constexpr float kPanelW = float(kPanelWidth), kStatusH = float(kStatusHeight);
constexpr float kGizmoRadius = 9;  // window pixels: a click this close to a light's marker picks it

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

const char* type_name(Light::Type t) {
  switch (t) {
    case Light::Type::Point: return "point";
    case Light::Type::Spot: return "spot";
    case Light::Type::Directional: return "directional";
    case Light::Type::Rect: return "rect";
  }
  return "?";
}

ImU32 gizmo_colour(const Light& l, bool selected, bool lit) {
  if (selected) return IM_COL32(255, 200, 40, 255);
  if (!lit) return IM_COL32(120, 120, 120, 200);
  const Vec3 c = l.color;
  const float m = std::max({c.x, c.y, c.z, 1e-6f});
  return IM_COL32(int(255 * (0.4f + 0.6f * c.x / m)), int(255 * (0.4f + 0.6f * c.y / m)),
                  int(255 * (0.4f + 0.6f * c.z / m)), 230);
}

// relRMSE of a's beauty against b's (the compare wipe's figure).
double beauty_rel_rmse(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height) return -1;
  const int ca = a.channel("R"), cb = b.channel("R");
  if (ca < 0 || cb < 0) return -1;
  double num = 0, den = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x)
      for (int k = 0; k < 3; ++k) {
        const double d = double(a.at(x, y, ca + k)) - b.at(x, y, cb + k);
        num += d * d;
        den += double(b.at(x, y, cb + k)) * b.at(x, y, cb + k);
      }
  return den > 0 ? std::sqrt(num / den) : (num > 0 ? INFINITY : 0.0);
}

void write_screenshot(const std::string& path, const Window::Screenshot& shot) {
  std::vector<float> rgb(shot.rgb.size());
  for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = shot.rgb[i] / 255.0f;
  write_png(path, shot.width, shot.height, rgb);
}

class Viewer {
 public:
  Viewer(const Scene& scene, const Transfer& transfer, Session& session, const ViewOptions& o)
      : scene_(scene), t_(transfer), s_(session), o_(o), display_options_(o.display) {
    fw_ = transfer.view.width, fh_ = transfer.view.height;
    place_distance_ = std::max(1e-6f, 0.15f * scene.extent());
    if (!o.replay.empty()) events_ = load_events(o.replay);
    display_ = std::make_unique<Display>(display_options_);
    error_ = truncation_error(transfer);
    const int ww = o.window_width > 0 ? o.window_width : int(kPanelW) + std::max(fw_, 320) + 16;
    const int wh = o.window_height > 0 ? o.window_height : std::max(int(kStatusH) + fh_ + 16, 560);
    win_ = std::make_unique<Window>(ww, wh, title(), o.validation);
    const bool gpu = choose_device(o.device, gpu::GpuRelighter::lit_lights(s_.effective_lights()), scene.source);
    std::vector<QualityLevel> cheaper;
    if (o.progressive && level_cuts(transfer, o.drag_level, o.engine, nullptr))
      cheaper.push_back(o.drag_level);
    else if (o.progressive)
      std::fprintf(stderr, "note: the dragging level (%s) is full quality for this transfer: every frame at full quality\n",
                   o.drag_level.name().c_str());
    engine_ = std::make_unique<LeveledEngine>(scene, transfer, gpu, o.engine, &win_->context(), cheaper);
    settings_ = o.frame;
    if (scene.environment) {
      // The look is the session's (a shot's at its frame); a shot may light with a map of its own.
      if (s_.environment()) settings_.env = env_look(s_.environment()->look());
      last_env_ = s_.environment();
      // No environment part in the transfer: the irradiance preview is what can light it.
      if (!engine_->engine(0).has_environment()) env_mode_ = EnvMode::Irradiance;
      settings_.env_mode = env_mode_;
      std::snprintf(env_file_, sizeof env_file_, "%s", scene.environment->source.c_str());
      if (const Shot* shot = s_.shot(); shot && shot->environment && !shot->environment->file.empty()) {
        for (size_t i = 0; i < engine_->levels(); ++i) engine_->engine(i).set_environment_map(shot->environment->map);
        std::snprintf(env_file_, sizeof env_file_, "%s", shot->environment->file.string().c_str());
      }
    }
    reset_view();
  }

  int run() {
    while (true) {
      win_->poll();
      if (win_->should_close()) {
        if (events_.empty() && s_.dirty() && !discard_) {
          win_->set_should_close(false);
          confirm_close_ = true;
        } else {
          break;
        }
      }
      replay_step();
      if (events_done()) break;
      real_input();
      if (!update_frame() && !dragging_) warm_variants();
      win_->begin_frame();
      draw_panels();
      draw_overlay();
      Window::Screenshot shot;
      const bool want_shot = !pending_screenshot_.empty();
      Window::FramePixels pixels{&bgra_, nullptr, fw_, fh_};
      if (device_pixels_ && gpu_display_) pixels = {nullptr, &gpu_display_->bgra(), fw_, fh_};
      win_->present(pixels, image_changed_, place_, want_shot ? &shot : nullptr);
      if (dragging_ && last_present_) stats_present_ms_.push_back(ms_since(*last_present_));
      if (!last_present_) std::fprintf(stderr, "view: first frame presented\n");  // (scripts wait for it)
      last_present_ = Clock::now();
      image_changed_ = false;
      if (want_shot) {
        write_screenshot(pending_screenshot_, shot);
        std::fprintf(stderr, "view: screenshot %s (%dx%d)\n", pending_screenshot_.c_str(), shot.width, shot.height);
        pending_screenshot_.clear();
      }
      if (settle_from_) {  // (the first frame presented after a drag: the full-quality one)
        stats_settle_ms_.push_back(ms_since(*settle_from_));
        settle_from_.reset();
      }
      if (refined_from_ && !dragging_ && level_ == 0 && !refining_) {  // (a progressive refine's last)
        if (refine_frames_ > 0) {  // (a press and release without a move renders nothing)
          stats_refined_ms_.push_back(ms_since(*refined_from_));
          stats_refined_frames_.push_back(double(refine_frames_));
        }
        refined_from_.reset();
      }
    }
    finish_stats();
    int status = failures_ ? 1 : 0;
    for (const auto& m : win_->context().validation_messages()) {
      std::fprintf(stderr, "view: validation: %s\n", m.c_str());
      status = 1;
    }
    return status;
  }

 private:
  // ---- Frame -----------------------------------------------------------------------------------
  bool same_rig(const std::vector<Light>& a, const std::vector<Light>& b) const {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i)
      if (a[i].enabled != b[i].enabled || a[i].shadows != b[i].shadows || !same_light(a[i], b[i], 0)) return false;
    return true;
  }

  // While idle: compiles one of the shader variants the next drag and its refined frame will
  // need (FrameEngine::warm; on lavapipe each costs 100-200 ms, which the first frame of a drag
  // or after it would otherwise wait for), the selected lights' first, the refined level's first.
  void warm_variants() {
    if (warm_done_ || !have_frame_) return;
    std::vector<Light> lights = s_.effective_lights(), order;
    for (size_t i : s_.selection())
      if (i < lights.size()) order.push_back(lights[i]);
    for (size_t i = 0; i < lights.size(); ++i)
      if (!s_.selection().count(i)) order.push_back(lights[i]);
    for (size_t level = 0; level < engine_->levels(); ++level)
      if (engine_->engine(level).warm(order, settings_, 0) > 0) {
        engine_->engine(level).warm(order, settings_, 1);
        return;
      }
    warm_done_ = true;  // (until the rig changes: update_frame re-arms it)
    if (!said_warm_) std::fprintf(stderr, "view: idle, the shader variants a drag needs compiled\n");  // (scripts wait for it)
    said_warm_ = true;
  }

  // Relights when the rig changed; returns whether it did.
  bool update_frame() {
    std::vector<Light> lights = s_.effective_lights();
    bool rendered = false;
    // While dragging, the cheaper level; once the drag ends, full quality again.
    // (Pressing on a light changes nothing yet: the level drops with the first move.)
    // The environment's look is the session's (edits, undo, a frame of the shot).
    if (s_.environment() != last_env_) {
      last_env_ = s_.environment();
      if (last_env_) settings_.env = env_look(last_env_->look());
      env_changed_ = true;
    }
    const bool changed = !have_frame_ || !same_rig(lights, last_lights_) || env_changed_;
    env_changed_ = false;
    size_t level = 0;
    if (dragging_ && engine_->levels() > 1) level = changed ? 1 : level_;
    // A progressive refine left passes to shade (rect lights' strata, FrameSettings::relight.
    // rect_pass_samples): the same rig again adds the next, one a loop, so that the window stays
    // responsive and a new drag cuts it short.
    const bool more = !changed && level == 0 && level_ == 0 && engine_->engine(0).refining();
    if (changed || level != level_ || more) {
      const bool refine = level == 0 && level_ > 0 && !changed;
      if (changed) level_error_pending_ = false;
      // (The same rig at the drag's level, to measure its error against the refined frame.)
      if (refine && o_.stats) drag_last_ = host(), level_error_pending_ = true;
      const auto t0 = Clock::now();
      // On the device the frame stays there (the viewport's pixels are made from it on the
      // device); the host copy is read back only when something asks for it (host()).
      // (The progressive refine of rect lights is full quality's: a cheaper level shades its
      // rect samples at once, as its name says.)
      if (device_display()) {
        engine_->engine(level).render_on_device(lights, LeveledEngine::level_settings(level, settings_));
        host_valid_ = false;
      } else {
        frame_ = &engine_->render(level, lights, settings_, nullptr);
        host_valid_ = true;
      }
      last_ms_ = ms_since(t0);
      (dragging_ ? stats_drag_ms_ : stats_idle_ms_).push_back(last_ms_);
      level_ = level;
      refining_ = level_ == 0 && engine_->engine(0).refining();
      if (!dragging_ && level_ == 0) ++refine_frames_;
      if (level_error_pending_ && !refining_) {
        stats_level_error_.push_back(beauty_rel_rmse(drag_last_, host()));
        level_error_pending_ = false;
      }
      if (!same_rig(lights, last_lights_)) warm_done_ = false;
      last_lights_ = std::move(lights);
      have_frame_ = true;
      rendered = true;
      look_changed_ = true;
      if (!compare_.empty()) compare_rel_ = beauty_rel_rmse(host(), compare_image());
    }
    if (look_changed_) {
      device_pixels_ = device_display();
      if (device_pixels_) {
        const gpu::GpuRelighter& r = *engine_->engine(level_).gpu_relighter();
        const auto channel = aov_ == Aov::Direct     ? gpu::GpuViewportDisplay::Channel::Direct
                             : aov_ == Aov::Indirect ? gpu::GpuViewportDisplay::Channel::Indirect
                             : aov_ == Aov::Env      ? gpu::GpuViewportDisplay::Channel::Env
                                                     : gpu::GpuViewportDisplay::Channel::Beauty;
        if (gpu_display_->apply(r.composite(), r.pixels(), channel, exposure_, raw_,
                                engine_->engine(level_).env_buffer()) > 0)
          throw Error("relit frame has non-finite values (a bug: please report)");
        look_changed_ = false;
        image_changed_ = true;
        return rendered;
      }
      frame_to_bgra(host(), aov_, exposure_, raw_ ? nullptr : display_.get(), error_, bgra_);
      if (!compare_.empty()) {
        std::vector<uint8_t> other;
        frame_to_bgra(compare_image(), aov_, exposure_, raw_ ? nullptr : display_.get(), error_, other);
        const int split = std::clamp(int(std::lround(wipe_ * fw_)), 0, fw_);
        for (int y = 0; y < fh_; ++y)
          std::copy(other.begin() + 4 * (size_t(y) * fw_ + split), other.begin() + 4 * (size_t(y) * fw_ + fw_),
                    bgra_.begin() + 4 * (size_t(y) * fw_ + split));
      }
      look_changed_ = false;
      image_changed_ = true;
    }
    return rendered;
  }

  const Image& compare_image() const {
    auto it = compare_images_.find(compare_);
    return it == compare_images_.end() ? host() : it->second;
  }

  // The frame on the host (read back from the device when it was left there).
  const Image& host() const {
    if (!host_valid_) {
      frame_ = &engine_->engine(level_).host_frame();
      host_valid_ = true;
    }
    return *frame_;
  }
  // Whether the viewport's pixels are made on the device: the GPU path, a per-frame AOV (the
  // static ones are made once on the host), no compare wipe (its other side is a host image),
  // and a display transform OCIO can write as a shader without LUT textures.
  bool device_display() {
    // (The irradiance preview is made on the host.)
    if (!o_.device_display || !engine_->engine(0).on_gpu() || !compare_.empty()) return false;
    if (scene_.environment && settings_.env_mode == EnvMode::Irradiance) return false;
    if (aov_ != Aov::Beauty && aov_ != Aov::Direct && aov_ != Aov::Indirect && aov_ != Aov::Env) return false;
    if (gpu_display_for_ != display_.get()) {
      gpu_display_.reset();
      gpu_display_for_ = display_.get();
      try {
        gpu_display_ = std::make_unique<gpu::GpuViewportDisplay>(win_->context(), *display_);
      } catch (const Error& e) {
        std::fprintf(stderr, "note: the viewport's display transform runs on the host: %s\n", e.what());
      }
    }
    return gpu_display_ != nullptr;
  }

  // ---- Coordinates -------------------------------------------------------------------------------
  Vec2 to_window(Vec2 f) const { return {place_.x + f.x * place_.zoom, place_.y + f.y * place_.zoom}; }
  Vec2 to_frame(Vec2 w) const { return {(w.x - place_.x) / place_.zoom, (w.y - place_.y) / place_.zoom}; }
  bool over_frame(Vec2 w) const {
    const Vec2 f = to_frame(w);
    return f.x >= 0 && f.y >= 0 && f.x < fw_ && f.y < fh_ && w.x >= kPanelW;
  }
  void reset_view() {
    place_.zoom = 1;
    place_.x = kFrameLeft;
    place_.y = kFrameTop;
  }
  void fit_view() {
    const float aw = std::max(1.0f, win_->width() - kPanelW - 16), ah = std::max(1.0f, win_->height() - kStatusH - 16);
    place_.zoom = std::max(0.05f, std::min(aw / fw_, ah / fh_));
    place_.x = int(kPanelW + 8 + (aw - fw_ * place_.zoom) * 0.5f);
    place_.y = int(8 + (ah - fh_ * place_.zoom) * 0.5f);
  }

  // Where a light's marker is in the frame (a directional light: its gizmo point).
  std::optional<Vec2> marker(const Light& l) const { return project(scene_.camera, fw_, fh_, l.position); }

  // The light whose marker is nearest frame pixel `f` (within the gizmo radius).
  std::optional<size_t> light_at(Vec2 f) const {
    std::optional<size_t> best;
    float best_d = kGizmoRadius / place_.zoom;
    for (size_t i = 0; i < s_.size(); ++i) {
      const auto m = marker(s_.light(i));
      if (!m) continue;
      const float d = std::hypot(m->x - f.x, m->y - f.y);
      if (d <= best_d) best_d = d, best = i;
    }
    return best;
  }

  // ---- Gestures (shared by the mouse and the replay) ---------------------------------------------
  void click(Vec2 f, bool alt, bool extend) {
    if (const auto hit = light_at(f)) {
      s_.select(*hit, extend);
      return;
    }
    const auto p = pick(t_.view, int(std::floor(f.x)), int(std::floor(f.y)));
    if (!p || !s_.primary()) return;
    const size_t i = *s_.primary();
    if (alt || mode_ == Mode::Aim) {
      if (s_.light(i).type != Light::Type::Point) s_.aim(i, p->position);
    } else if (mode_ == Mode::Place) {
      s_.place(i, p->position, p->normal, place_distance_);
    }
  }

  void press(Vec2 f) {
    if (const auto hit = light_at(f)) s_.select(*hit);
    if (!s_.primary()) return;
    const Light& l = s_.light(*s_.primary());
    dragging_ = true;
    drag_depth_ = std::max(camera_depth(scene_.camera, l.position), 1e-6f);
    const auto m = marker(l);
    drag_offset_ = m ? Vec2{m->x - f.x, m->y - f.y} : Vec2{0, 0};
    s_.begin_gesture("Drag " + l.name);
  }

  void drag_to(Vec2 f) {
    if (!dragging_ || !s_.primary()) return;
    const size_t i = *s_.primary();
    const Light& l = s_.light(i);
    if (l.type == Light::Type::Directional) {
      // The sun aims at the surface under the cursor (its gizmo point stays).
      if (const auto p = pick(t_.view, int(std::floor(f.x)), int(std::floor(f.y)))) s_.aim(i, p->position);
      return;
    }
    s_.move(i, unproject(scene_.camera, fw_, fh_, f.x + drag_offset_.x, f.y + drag_offset_.y, drag_depth_));
  }

  void release() {
    if (!dragging_) return;
    dragging_ = false;
    s_.end_gesture();
    settle_from_ = refined_from_ = Clock::now();
    refine_frames_ = 0;
  }

  void wheel(float dy) {
    if (!s_.primary()) return;
    const size_t i = *s_.primary();
    const Light& l = s_.light(i);
    // Along the line of sight through the light: 10% nearer (dy > 0) or farther per notch.
    const Vec3 from = scene_.camera.position;
    const float k = std::clamp(1.0f - 0.1f * dy, 0.05f, 20.0f);
    s_.move(i, from + (l.position - from) * k);
  }

  // ---- Replay ------------------------------------------------------------------------------------
  bool events_done() const { return !events_.empty() && next_ >= events_.size() && drag_step_ < 0 && wait_ == 0 &&
                                     pending_screenshot_.empty() && !first_frame_pending(); }
  bool first_frame_pending() const { return !have_frame_; }

  void replay_step() {
    if (events_.empty() || !have_frame_) return;
    if (wait_ > 0) {
      --wait_;
      return;
    }
    if (drag_step_ >= 0) {
      const Event& e = events_[next_ - 1];
      const int n = std::max(1, e.count);
      // Frames 1..N move the light (each rendered while dragging), then the button goes up.
      if (++drag_step_ > n) {
        release();
        drag_step_ = -1;
        return;
      }
      const float k = float(drag_step_) / float(n);
      drag_to({e.at.x + (e.to.x - e.at.x) * k, e.at.y + (e.to.y - e.at.y) * k});
      return;
    }
    if (next_ >= events_.size()) return;
    const Event& e = events_[next_++];
    try {
      run_event(e);
    } catch (const Error& err) {
      std::fprintf(stderr, "relight: error: %s\n", err.what());
      ++failures_;
    }
  }

  void run_event(const Event& e) {
    switch (e.kind) {
      case Event::Kind::Click: click(e.at, false, false); return;
      case Event::Kind::Drag:
        press(e.at);
        drag_step_ = 0;
        return;
      case Event::Kind::Wheel: wheel(e.delta); return;
      case Event::Kind::Environment:
        apply_environment_event(e);
        return;
      case Event::Kind::Look:
        if (e.values.contains("aov")) {
          const Aov aov = parse_aov(e.values["aov"].get<std::string>());
          if (aov == Aov::Env && !engine_->engine(0).has_environment())
            throw Error(e.where() + ".look.aov: env: this frame has no environment (a scene environment and a transfer "
                        "with its environment part)");
          aov_ = aov;
        }
        if (e.values.contains("exposure")) exposure_ = e.values["exposure"].get<float>();
        if (e.values.contains("raw")) raw_ = e.values["raw"].get<bool>();
        look_changed_ = true;
        return;
      case Event::Kind::Screenshot: pending_screenshot_ = e.name; return;
      case Event::Kind::Wait: wait_ = std::max(0, e.count); return;
      case Event::Kind::Mode:
        mode_ = e.mode == Event::Mode::Place ? Mode::Place : e.mode == Event::Mode::Aim ? Mode::Aim : Mode::Move;
        return;
      case Event::Kind::Key:
        if (apply_shortcut(s_, e.name)) return;
        if (!window_key(e.name)) throw Error(e.where() + ".key: '" + e.name + "' does nothing in the window");
        return;
      default: break;
    }
    if (apply_model_event(s_, e)) {
      if (e.kind == Event::Kind::Save) win_->set_title(title());
      return;
    }
    if (e.kind == Event::Kind::Snapshot) {
      compare_images_[e.name] = host();  // (the session registered the rig under the name)
      return;
    }
    throw Error(e.where() + ": not handled by the window");
  }

  // Keys the window owns (the others are the session's: apply_model_event).
  bool window_key(const std::string& k) {
    if (k == "f") return fit_view(), image_changed_ = true, true;
    if (k == "1") return reset_view(), image_changed_ = true, true;
    if (k == "g") return gizmos_ = !gizmos_, true;
    if (k == "ctrl+q") return win_->set_should_close(true), true;
    if (k == "ctrl+s") return save(""), true;
    if (k == "escape") return dragging_ ? (s_.cancel_gesture(), dragging_ = false, true) : (s_.clear_selection(), true);
    return false;
  }

  // ---- Snapshots, compare and saving --------------------------------------------------------------
  void take_snapshot(const std::string& name) {
    if (name.empty()) throw Error("a snapshot needs a name");
    // The snapshot keeps the refined frame of the rig: a progressive refine's passes first
    // (and a frame of an edit not rendered yet).
    while (!dragging_ && update_frame()) {
    }
    s_.snapshot(name);
    compare_images_[name] = host();
  }
  void set_compare(const std::string& name) {
    if (!name.empty() && !compare_images_.count(name)) {
      // An EXR on disk (e.g. the path-traced reference).
      Image img = read_exr(name);
      if (img.width != fw_ || img.height != fh_)
        throw Error(name + ": " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                    ", the frame is " + std::to_string(fw_) + "x" + std::to_string(fh_));
      if (img.channel("A") < 0) {  // (a reference written elsewhere: coverage from the frame)
        std::vector<std::string> ch = img.channels;
        Image full(fw_, fh_, host().channels);
        for (int y = 0; y < fh_; ++y)
          for (int x = 0; x < fw_; ++x)
            for (int c = 0; c < full.nc(); ++c) {
              const int src = img.channel(full.channels[c]);
              full.at(x, y, c) = src >= 0 ? img.at(x, y, src) : host().at(x, y, c);
            }
        img = std::move(full);
      }
      compare_images_[name] = std::move(img);
    }
    compare_ = name;
    compare_rel_ = compare_.empty() ? -1 : beauty_rel_rmse(host(), compare_image());
    look_changed_ = true;
  }
  void save(const std::string& path_in) {
    std::string path = path_in.empty() ? o_.save_path : path_in;
    if (path.empty()) throw Error("no file to save to");
    if (s_.from_shot())
      s_.save_shot_keyframe(path, s_.frame());
    else
      s_.save_scene(path);
    std::fprintf(stderr, "view: saved %s\n", path.c_str());
    win_->set_title(title());
  }

  std::string title() const {
    return "relight view - " + scene_.source + (s_.dirty() ? " *" : "");
  }

  // ---- Real input ----------------------------------------------------------------------------------
  void real_input() {
    if (!have_frame_) return;
    ImGuiIO& io = ImGui::GetIO();
    const Vec2 m{io.MousePos.x, io.MousePos.y};
    const bool free = !io.WantCaptureMouse;
    // The left button from the window's queue (a quick click between two frames still counts),
    // the drag following the cursor while it is down.
    for (const Window::Button& b : win_->take_buttons()) {
      const Vec2 at{b.x, b.y};
      if (b.down) {
        if (free && over_frame(at)) mouse_down_ = true, mouse_from_ = at, mouse_moved_ = false;
      } else if (mouse_down_) {
        mouse_down_ = false;
        if (mouse_moved_) {
          drag_to(to_frame(at));
          release();
        } else {
          guarded([&] { click(to_frame(at), b.alt, b.extend); });
        }
      }
    }
    if (mouse_down_) {
      if (!mouse_moved_ && std::hypot(m.x - mouse_from_.x, m.y - mouse_from_.y) > 3) {
        mouse_moved_ = true;
        press(to_frame(mouse_from_));
      }
      if (mouse_moved_) drag_to(to_frame(m));
    }
    if (free && over_frame(m) && io.MouseWheel != 0 && !io.KeyCtrl) wheel(io.MouseWheel);
    if (free && io.KeyCtrl && io.MouseWheel != 0) {
      place_.zoom = std::clamp(place_.zoom * (io.MouseWheel > 0 ? 1.25f : 0.8f), 0.05f, 32.0f);
      image_changed_ = true;
    }
    if (free && ImGui::IsMouseDragging(ImGuiMouseButton_Middle)) {
      place_.x += int(io.MouseDelta.x), place_.y += int(io.MouseDelta.y);
    }
    // Keys: the same names and the same handling as replayed {"key": ...} events.
    const std::vector<std::string> keys = win_->take_keys();
    if (!io.WantCaptureKeyboard)
      for (const std::string& k : keys) guarded([&] {
          if (!apply_shortcut(s_, k)) window_key(k);
        });
  }

  template <class F>
  void guarded(F&& f) {
    try {
      f();
      status_error_.clear();
    } catch (const Error& e) {
      status_error_ = e.what();
    }
  }

  // ---- Panels --------------------------------------------------------------------------------------
  void draw_panels() {
    const float H = float(win_->height());
    ImGui::SetNextWindowPos({0, 0});
    ImGui::SetNextWindowSize({kPanelW, H - kStatusH});
    ImGui::Begin("relight", nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse);
    view_section();
    lights_section();
    light_section();
    environment_section();
    compare_section();
    if (s_.from_shot()) shot_section();
    ImGui::End();
    status_bar();
    close_dialog();
  }

  void view_section() {
    if (!ImGui::CollapsingHeader("View", ImGuiTreeNodeFlags_DefaultOpen)) return;
    const char* aovs[] = {"beauty", "direct", "indirect", "albedo", "normals", "error", "env"};
    int a = static_cast<int>(aov_);
    if (ImGui::Combo("AOV", &a, aovs, engine_->engine(0).has_environment() ? 7 : 6))
      aov_ = static_cast<Aov>(a), look_changed_ = true;
    if (ImGui::DragFloat("exposure", &exposure_, 0.05f, -20, 20, "%.2f stops")) look_changed_ = true;
    if (ImGui::Checkbox("Raw (no display transform)", &raw_)) look_changed_ = true;
    const std::vector<std::string> displays = display_->displays();
    if (ImGui::BeginCombo("display", display_->display_name().c_str())) {
      for (const auto& d : displays)
        if (ImGui::Selectable(d.c_str(), d == display_->display_name())) {
          display_options_.display = d;
          display_options_.view.clear();
          guarded([&] { display_ = std::make_unique<Display>(display_options_); });
          look_changed_ = true;
        }
      ImGui::EndCombo();
    }
    if (ImGui::BeginCombo("view", display_->view_name().c_str())) {
      for (const auto& v : display_->views(display_->display_name()))
        if (ImGui::Selectable(v.c_str(), v == display_->view_name())) {
          display_options_.display = display_->display_name();
          display_options_.view = v;
          guarded([&] { display_ = std::make_unique<Display>(display_options_); });
          look_changed_ = true;
        }
      ImGui::EndCombo();
    }
    if (ImGui::Button("1:1")) reset_view();
    ImGui::SameLine();
    if (ImGui::Button("fit")) fit_view();
    ImGui::SameLine();
    ImGui::Text("zoom %.2f", place_.zoom);
    int m = static_cast<int>(mode_);
    ImGui::RadioButton("move", &m, 0);
    ImGui::SameLine();
    ImGui::RadioButton("place", &m, 1);
    ImGui::SameLine();
    ImGui::RadioButton("aim", &m, 2);
    mode_ = static_cast<Mode>(m);
    ImGui::DragFloat("place distance", &place_distance_, 0.01f * scene_.extent(), 1e-6f, 10 * scene_.extent());
  }

  void lights_section() {
    if (!ImGui::CollapsingHeader("Lights", ImGuiTreeNodeFlags_DefaultOpen)) return;
    if (ImGui::Button("add")) ImGui::OpenPopup("add light");
    if (ImGui::BeginPopup("add light")) {
      for (Light::Type t : {Light::Type::Point, Light::Type::Spot, Light::Type::Directional, Light::Type::Rect})
        if (ImGui::Selectable(type_name(t))) guarded([&] { s_.add(t); });
      ImGui::EndPopup();
    }
    ImGui::SameLine();
    if (ImGui::Button("duplicate") && !s_.selection().empty()) guarded([&] { s_.duplicate(s_.selection()); });
    ImGui::SameLine();
    if (ImGui::Button("delete") && !s_.selection().empty()) guarded([&] { s_.remove(s_.selection()); });
    ImGui::SameLine();
    ImGui::BeginDisabled(!s_.can_undo());
    if (ImGui::Button("undo")) s_.undo();
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::BeginDisabled(!s_.can_redo());
    if (ImGui::Button("redo")) s_.redo();
    ImGui::EndDisabled();
    ImGui::SameLine();
    if (ImGui::Button("save")) guarded([&] { save(""); });
    if (ImGui::BeginTable("lights", 4, ImGuiTableFlags_RowBg | ImGuiTableFlags_SizingFixedFit)) {
      ImGui::TableSetupColumn("on");
      ImGui::TableSetupColumn("S");
      ImGui::TableSetupColumn("M");
      ImGui::TableSetupColumn("light", ImGuiTableColumnFlags_WidthStretch);
      ImGui::TableHeadersRow();
      listed_.clear();
      for (size_t i = 0; i < s_.size(); ++i) {
        const SessionLight& sl = s_.lights()[i];
        listed_.push_back(sl.light.name);
        ImGui::PushID(int(i));
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        bool on = sl.light.enabled, solo = sl.solo, mute = sl.mute;
        if (ImGui::Checkbox("##on", &on)) s_.set_enabled(i, on);
        ImGui::TableNextColumn();
        if (ImGui::Checkbox("##solo", &solo)) s_.set_solo(i, solo);
        ImGui::TableNextColumn();
        if (ImGui::Checkbox("##mute", &mute)) s_.set_mute(i, mute);
        ImGui::TableNextColumn();
        const std::string label = sl.light.name + "  (" + type_name(sl.light.type) + ")" + (s_.lit(i) ? "" : "  off");
        if (ImGui::Selectable(label.c_str(), s_.selection().count(i) > 0))
          s_.select(i, ImGui::GetIO().KeyCtrl || ImGui::GetIO().KeyShift);
        ImGui::PopID();
      }
      ImGui::EndTable();
    }
    if (s_.selection().size() > 0) {
      ImGui::SetNextItemWidth(120);
      ImGui::DragFloat("##dim", &dim_stops_, 0.05f, -10, 10, "%.2f stops");
      ImGui::SameLine();
      if (ImGui::Button("dim selection")) guarded([&] { s_.dim(s_.selection(), std::exp2(dim_stops_)); });
    }
  }

  // An edit from a widget: a drag of a value is one undo step.
  template <class F>
  void widget_edit(bool changed, const char* label, F&& apply) {
    if (ImGui::IsItemActivated()) s_.begin_gesture(label);
    if (changed) guarded(apply);
    if (ImGui::IsItemDeactivated()) s_.end_gesture();
  }

  void light_section() {
    if (!s_.primary() || !ImGui::CollapsingHeader("Light", ImGuiTreeNodeFlags_DefaultOpen)) return;
    const size_t i = *s_.primary();
    const SessionLight& sl = s_.lights()[i];
    Light l = sl.light;
    char name[128];
    std::snprintf(name, sizeof name, "%s", l.name.c_str());
    if (ImGui::InputText("name", name, sizeof name, ImGuiInputTextFlags_EnterReturnsTrue))
      guarded([&] { s_.rename(i, name); });
    ImGui::Text("type: %s", type_name(l.type));
    float v = l.intensity;
    widget_edit(ImGui::DragFloat("intensity", &v, std::max(1e-4f, 0.01f * l.intensity), 0, 1e12f, "%.4g"), "Intensity",
                [&] { s_.set(i, "intensity", v); });
    v = l.exposure;
    widget_edit(ImGui::DragFloat("exposure##light", &v, 0.05f, -30, 30, "%.2f stops"), "Exposure",
                [&] { s_.set(i, "exposure", v); });
    bool use_k = sl.temperature.has_value();
    if (ImGui::Checkbox("temperature", &use_k))
      guarded([&] { use_k ? s_.set(i, "temperature", 6500) : s_.set(i, "color", {l.color.x, l.color.y, l.color.z}); });
    if (use_k) {
      float k = sl.temperature ? *sl.temperature : 6500;
      widget_edit(ImGui::DragFloat("kelvin", &k, 20, 1000, 40000, "%.0f K"), "Temperature",
                  [&] { s_.set(i, "temperature", k); });
    } else {
      float c[3] = {l.color.x, l.color.y, l.color.z};
      widget_edit(ImGui::ColorEdit3("color", c, ImGuiColorEditFlags_Float), "Colour",
                  [&] { s_.set(i, "color", {c[0], c[1], c[2]}); });
    }
    float p[3] = {l.position.x, l.position.y, l.position.z};
    widget_edit(ImGui::DragFloat3("position", p, 0.002f * scene_.extent()), "Move",
                [&] { s_.set(i, "position", {p[0], p[1], p[2]}); });
    if (l.type != Light::Type::Point) {
      float d[3] = {l.direction.x, l.direction.y, l.direction.z};
      widget_edit(ImGui::DragFloat3("direction", d, 0.005f, -1, 1), "Aim", [&] {
        if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > 0) s_.set(i, "direction", {d[0], d[1], d[2]});
      });
    }
    if (l.type == Light::Type::Spot) {
      float deg = l.cone_angle * 180.0f / float(M_PI), soft = l.softness;
      widget_edit(ImGui::DragFloat("cone angle", &deg, 0.2f, 0.1f, 90, "%.1f deg"), "Cone",
                  [&] { s_.set(i, "coneAngle", deg); });
      widget_edit(ImGui::SliderFloat("softness", &soft, 0, 1), "Softness", [&] { s_.set(i, "softness", soft); });
    }
    if (l.type == Light::Type::Rect) {
      float sz[2] = {length(l.rect_u), length(l.rect_v)};
      widget_edit(ImGui::DragFloat2("size", sz, 0.002f * scene_.extent(), 1e-6f, 1e6f), "Size",
                  [&] { s_.set(i, "size", {sz[0], sz[1]}); });
    }
    bool shadows = l.shadows;
    if (ImGui::Checkbox("shadows", &shadows)) guarded([&] { s_.set(i, "shadows", shadows); });
  }

  // ---- Environment ---------------------------------------------------------------------------------
  // The look (on/off, intensity, exposure, tint, rotation) is the session's: undoable, saved. PRT or
  // the preview, and another map, are the window's (a preview: not saved).
  // (Read and checked as a scene's map: its R, G and B, every texel finite and not negative.)
  Image read_environment_map(const std::string& path) { return detail::load_environment_map(path); }
  void use_environment_map(const Image& map, const std::string& path) {
    for (size_t i = 0; i < engine_->levels(); ++i) engine_->engine(i).set_environment_map(map);
    std::snprintf(env_file_, sizeof env_file_, "%s", path.c_str());
    env_changed_ = true;
  }
  void set_env_mode(EnvMode m) {
    env_mode_ = m;
    settings_.env_mode = m;
    env_changed_ = true;
  }
  void apply_environment_event(const Event& e) {
    if (!scene_.environment) throw Error(e.where() + ".environment: the scene has no environment");
    const nlohmann::json& v = e.values;
    // Everything checked (and the map read) before anything changes.
    std::optional<EnvMode> mode;
    if (v.contains("mode")) {
      mode = v["mode"].get<std::string>() == "prt" ? EnvMode::Prt : EnvMode::Irradiance;
      if (*mode == EnvMode::Prt && !engine_->engine(0).has_environment())
        throw Error(e.where() + ".environment.mode: prt: the transfer has no environment part (relight precompute "
                    "--env-order N)");
    }
    std::optional<Image> map;
    if (v.contains("file")) {
      try {
        map = read_environment_map(v["file"].get<std::string>());
      } catch (const Error& err) {
        throw Error(e.where() + ".environment.file: " + err.what());
      }
    }
    apply_model_event(s_, e);  // the look: the session's edit (one undo step)
    if (map) use_environment_map(*map, v["file"].get<std::string>());
    if (mode) set_env_mode(*mode);
  }
  void environment_section() {
    if (!scene_.environment || !s_.environment() || !ImGui::CollapsingHeader("Environment", ImGuiTreeNodeFlags_DefaultOpen))
      return;
    const SessionEnvironment e = *s_.environment();
    bool on = e.enabled;
    if (ImGui::Checkbox("on", &on)) guarded([&] { s_.set_environment({{"enabled", on}}); });
    int mode = env_mode_ == EnvMode::Prt ? 0 : 1;
    const char* modes[] = {"PRT (shadows, bounces)", "irradiance preview"};
    if (ImGui::Combo("mode", &mode, modes, 2)) {
      if (mode == 0 && !engine_->engine(0).has_environment())
        status_error_ = "PRT needs the transfer's environment part (relight precompute --env-order N)";
      else
        set_env_mode(mode == 0 ? EnvMode::Prt : EnvMode::Irradiance);
    }
    float v = e.intensity;
    widget_edit(ImGui::DragFloat("intensity##env", &v, 0.01f, 0, 1e6f, "%.3f"), "Environment intensity",
                [&] { s_.set_environment({{"intensity", std::max(0.0f, v)}}); });
    v = e.exposure;
    widget_edit(ImGui::DragFloat("exposure##env", &v, 0.05f, -20, 20, "%.2f stops"), "Environment exposure",
                [&] { s_.set_environment({{"exposure", v}}); });
    v = e.angle;
    const bool about_y = e.axis.x == 0 && e.axis.y == 1 && e.axis.z == 0;
    widget_edit(ImGui::DragFloat("rotation##env", &v, 0.5f, -3600, 3600, "%.1f deg"), "Turn environment", [&] {
      if (about_y) s_.set_environment({{"rotation", v}});
      else s_.set_environment({{"rotation", {{"axis", {e.axis.x, e.axis.y, e.axis.z}}, {"angle", v}}}});
    });
    if (!about_y) ImGui::Text("about the axis %.3f %.3f %.3f", e.axis.x, e.axis.y, e.axis.z);
    float tint[3] = {e.tint.x, e.tint.y, e.tint.z};
    widget_edit(ImGui::ColorEdit3("tint", tint, ImGuiColorEditFlags_Float | ImGuiColorEditFlags_HDR), "Environment tint",
                [&] {
                  s_.set_environment(
                      {{"tint", {std::max(0.0f, tint[0]), std::max(0.0f, tint[1]), std::max(0.0f, tint[2])}}});
                });
    ImGui::InputText("map", env_file_, sizeof env_file_);
    ImGui::SameLine();
    if (ImGui::Button("load##env")) guarded([&] { use_environment_map(read_environment_map(env_file_), env_file_); });
  }

  void compare_section() {
    if (!ImGui::CollapsingHeader("Snapshots and compare")) return;
    ImGui::SetNextItemWidth(120);
    ImGui::InputText("##snap", snapshot_name_, sizeof snapshot_name_);
    ImGui::SameLine();
    if (ImGui::Button("snapshot")) guarded([&] { take_snapshot(snapshot_name_); });
    if (ImGui::BeginCombo("compare", compare_.empty() ? "(live only)" : compare_.c_str())) {
      if (ImGui::Selectable("(live only)", compare_.empty())) set_compare("");
      for (const auto& [name, img] : compare_images_)
        if (ImGui::Selectable(name.c_str(), name == compare_)) guarded([&] { set_compare(name); });
      ImGui::EndCombo();
    }
    ImGui::InputText("EXR", compare_path_, sizeof compare_path_);
    ImGui::SameLine();
    if (ImGui::Button("load")) guarded([&] { set_compare(compare_path_); });
    if (!compare_.empty()) {
      if (ImGui::SliderFloat("wipe", &wipe_, 0, 1)) look_changed_ = true;
      ImGui::Text("relRMSE live vs %s: %.4f", compare_.c_str(), compare_rel_);
    }
  }

  void shot_section() {
    if (!ImGui::CollapsingHeader("Shot", ImGuiTreeNodeFlags_DefaultOpen)) return;
    const Shot* shot = s_.shot();
    int f = s_.frame();
    if (ImGui::SliderInt("frame", &f, shot->first, shot->last)) guarded([&] { s_.set_frame(f); });
    if (ImGui::Button("save keyframe")) guarded([&] { save(""); });
  }

  void status_bar() {
    const float W = float(win_->width()), H = float(win_->height());
    ImGui::SetNextWindowPos({0, H - kStatusH});
    ImGui::SetNextWindowSize({W, kStatusH});
    ImGui::Begin("status", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings);
    double err = 0;
    for (float e : error_) err += e;
    err /= std::max<size_t>(1, error_.size());
    ImGui::Text("%s | level: %s%s | frame %.1f ms (%.1f fps) | truncation est. %.2f%% | %s%s%s",
                engine_->engine(0).where().c_str(), engine_->level(level_).name().c_str(),
                refining_ ? ", refining" : "", last_ms_, last_ms_ > 0 ? 1000 / last_ms_ : 0.0, 100 * err,
                mode_ == Mode::Move ? "move" : mode_ == Mode::Place ? "place" : "aim", s_.dirty() ? " | unsaved" : "",
                status_error_.empty() ? "" : (" | " + status_error_).c_str());
    ImGui::End();
    // Pixel inspector: under the cursor, over the frame.
    ImGuiIO& io = ImGui::GetIO();
    const Vec2 m{io.MousePos.x, io.MousePos.y};
    // (Not while a light is dragged: the frame changes each frame, and on the device path each
    // inspection would read the whole frame back.)
    if (have_frame_ && !dragging_ && !io.WantCaptureMouse && over_frame(m)) {
      const Vec2 f = to_frame(m);
      const PixelInfo p = inspect(host(), t_.view, scene_, error_, int(f.x), int(f.y));
      ImGui::BeginTooltip();
      ImGui::Text("pixel %d, %d", p.x, p.y);
      ImGui::Text("beauty   %.4g %.4g %.4g", p.beauty.x, p.beauty.y, p.beauty.z);
      ImGui::Text("direct   %.4g %.4g %.4g", p.direct.x, p.direct.y, p.direct.z);
      ImGui::Text("indirect %.4g %.4g %.4g", p.indirect.x, p.indirect.y, p.indirect.z);
      ImGui::Text("albedo   %.3f %.3f %.3f", p.albedo.x, p.albedo.y, p.albedo.z);
      ImGui::Text("N        %.3f %.3f %.3f  Z %.4g", p.normal.x, p.normal.y, p.normal.z, p.depth);
      ImGui::Text("truncation error %.2f%%", 100 * p.error);
      if (p.surface) {
        const std::string mat = p.material < scene_.materials.size() ? scene_.materials[p.material].name : "?";
        ImGui::Text("P %.4g %.4g %.4g  material %s", p.position.x, p.position.y, p.position.z, mat.c_str());
      } else {
        ImGui::Text("background");
      }
      ImGui::EndTooltip();
    }
  }

  void close_dialog() {
    if (confirm_close_) {
      ImGui::OpenPopup("Unsaved edits");
      confirm_close_ = false;
    }
    if (ImGui::BeginPopupModal("Unsaved edits", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
      ImGui::Text("The rig has edits that are not saved.");
      if (ImGui::Button("save and close")) {
        guarded([&] {
          save("");
          win_->set_should_close(true);
        });
        ImGui::CloseCurrentPopup();
      }
      ImGui::SameLine();
      if (ImGui::Button("discard")) {
        discard_ = true;
        win_->set_should_close(true);
        ImGui::CloseCurrentPopup();
      }
      ImGui::SameLine();
      if (ImGui::Button("cancel")) ImGui::CloseCurrentPopup();
      ImGui::EndPopup();
    }
  }

  // ---- Gizmos ----------------------------------------------------------------------------------------
  void draw_overlay() {
    if (!gizmos_) return;
    ImDrawList* dl = ImGui::GetBackgroundDrawList();
    const Camera& cam = scene_.camera;
    auto at = [&](const Vec3& p) -> std::optional<ImVec2> {
      const auto f = project(cam, fw_, fh_, p);
      if (!f) return std::nullopt;
      const Vec2 w = to_window(*f);
      return ImVec2(w.x, w.y);
    };
    const float len = 0.12f * scene_.extent();
    for (size_t i = 0; i < s_.size(); ++i) {
      const Light& l = s_.light(i);
      const bool sel = s_.selection().count(i) > 0;
      const ImU32 col = gizmo_colour(l, sel, s_.lit(i));
      const auto c = at(l.position);
      if (!c) continue;
      switch (l.type) {
        case Light::Type::Spot: {
          if (const auto e = at(l.position + l.direction * len)) dl->AddLine(*c, *e, col, 1.5f);
          // The cone's rim at the aim line's end.
          Vec3 u = normalize(cross(std::fabs(l.direction.y) < 0.9f ? Vec3(0, 1, 0) : Vec3(1, 0, 0), l.direction));
          Vec3 v = cross(l.direction, u);
          const float r = len * std::tan(std::min(l.cone_angle, 1.5f));
          std::vector<ImVec2> rim;
          for (int k = 0; k <= 24; ++k) {
            const float a = 2 * float(M_PI) * k / 24;
            if (const auto q = at(l.position + l.direction * len + (u * std::cos(a) + v * std::sin(a)) * r)) rim.push_back(*q);
          }
          if (rim.size() > 2) dl->AddPolyline(rim.data(), int(rim.size()), col, 0, 1.0f);
          break;
        }
        case Light::Type::Rect: {
          const Vec3 h = l.rect_u * 0.5f, w = l.rect_v * 0.5f;
          const Vec3 corners[4] = {l.position - h - w, l.position + h - w, l.position + h + w, l.position - h + w};
          std::vector<ImVec2> pts;
          for (const Vec3& q : corners)
            if (const auto s = at(q)) pts.push_back(*s);
          if (pts.size() == 4) dl->AddPolyline(pts.data(), 4, col, ImDrawFlags_Closed, 1.5f);
          if (const auto e = at(l.position + l.direction * len * 0.5f)) dl->AddLine(*c, *e, col, 1.0f);
          break;
        }
        case Light::Type::Directional: {
          if (const auto e = at(l.position + l.direction * len)) {
            dl->AddLine(*c, *e, col, 2.0f);
            dl->AddCircleFilled(*e, 3, col);
          }
          break;
        }
        case Light::Type::Point: break;
      }
      // (A dark ring under the coloured one: a white light's marker shows on a white wall.)
      dl->AddCircle(*c, kGizmoRadius * 0.8f, IM_COL32(0, 0, 0, 200), 16, sel ? 4.5f : 3.5f);
      dl->AddCircle(*c, kGizmoRadius * 0.8f, col, 16, sel ? 2.5f : 1.5f);
      if (sel) dl->AddCircleFilled(*c, 3, col);
      dl->AddText(ImVec2(c->x + 11, c->y - 6), IM_COL32(0, 0, 0, 220), l.name.c_str());
      dl->AddText(ImVec2(c->x + 10, c->y - 7), col, l.name.c_str());
    }
    if (!compare_.empty()) {
      const Vec2 top = to_window({wipe_ * fw_, 0}), bottom = to_window({wipe_ * fw_, float(fh_)});
      dl->AddLine({top.x, top.y}, {bottom.x, bottom.y}, IM_COL32(255, 255, 255, 200), 1.0f);
    }
  }

  void finish_stats() {
    if (!o_.stats) return;
    std::string names;
    for (const auto& n : listed_) names += (names.empty() ? "" : ", ") + n;
    std::printf("view: lights panel: %s\n", names.c_str());
    auto line = [](const char* what, const std::vector<double>& v) {
      const double m = median(v);
      std::printf("view: %s frames: %zu, median %.2f ms (%.1f fps)\n", what, v.size(), m, m > 0 ? 1000 / m : 0.0);
    };
    std::printf("view: dragging level: %s\n", engine_->level(engine_->levels() - 1).name().c_str());
    line("dragging", stats_drag_ms_);
    line("refined", stats_idle_ms_);
    // What the artist sees: from one presented frame to the next while dragging (relighting,
    // the viewport's pixels, the panels, presenting), and where the viewport's pixels were made.
    if (!stats_present_ms_.empty()) {
      const double m = median(stats_present_ms_);
      std::printf("view: dragging, presented: median %.2f ms between frames (%.1f fps)\n", m, m > 0 ? 1000 / m : 0.0);
    }
    std::printf("view: the last frame's viewport pixels were made on the %s\n", device_pixels_ ? "device" : "host");
    if (!stats_settle_ms_.empty())
      std::printf("view: refined frame after a drag ends: median %.1f ms (of %zu drags)\n", median(stats_settle_ms_),
                  stats_settle_ms_.size());
    // With a progressive refine (rect lights), the first full-quality frame is its first pass.
    if (!stats_refined_ms_.empty())
      std::printf("view: refinement complete after a drag ends: median %.1f ms (of %zu drags), in %.0f frames\n",
                  median(stats_refined_ms_), stats_refined_ms_.size(), median(stats_refined_frames_));
    if (!stats_level_error_.empty())
      std::printf("view: dragging level against the refined frame: beauty relRMSE median %.4f (of %zu)\n",
                  median(stats_level_error_), stats_level_error_.size());
    std::fflush(stdout);
  }

  const Scene& scene_;
  const Transfer& t_;
  Session& s_;
  ViewOptions o_;
  DisplayOptions display_options_;
  int fw_ = 0, fh_ = 0;
  std::unique_ptr<Window> win_;
  std::unique_ptr<LeveledEngine> engine_;
  size_t level_ = 0;  // of the frame shown
  Image drag_last_;
  std::unique_ptr<Display> display_;
  std::vector<float> error_;
  // The environment (a scene with one): the session's look the frame was last set up with, PRT
  // or the irradiance preview, the map's file.
  FrameSettings settings_;
  std::optional<SessionEnvironment> last_env_;
  EnvMode env_mode_ = EnvMode::Prt;
  char env_file_[512] = "";
  bool env_changed_ = false;
  // The host frame (valid when host_valid_): the engine's own, not a copy (a 512x512 frame is
  // 20 MB; each new frame of that engine replaces it, and host() is asked again after each).
  mutable const Image* frame_ = nullptr;
  mutable bool host_valid_ = false;  // false: the frame is on the device only
  std::unique_ptr<gpu::GpuViewportDisplay> gpu_display_;
  const Display* gpu_display_for_ = nullptr;  // the display_ gpu_display_ was built for
  bool device_pixels_ = false;                // the viewport's pixels are gpu_display_->bgra()
  std::vector<Light> last_lights_;
  bool have_frame_ = false, look_changed_ = true, image_changed_ = true, raw_ = false, gizmos_ = true;
  std::vector<uint8_t> bgra_;
  Aov aov_ = Aov::Beauty;
  float exposure_ = 0;
  Placement place_;
  enum class Mode { Move, Place, Aim } mode_ = Mode::Move;
  float place_distance_ = 1;
  float dim_stops_ = -1;
  double last_ms_ = 0;
  // Dragging a light.
  bool dragging_ = false;
  bool warm_done_ = false;  // every variant warm_variants() expects is compiled (for this rig)
  bool said_warm_ = false;  // the first time it was, said on stderr
  float drag_depth_ = 1;
  Vec2 drag_offset_;
  bool mouse_down_ = false, mouse_moved_ = false;
  Vec2 mouse_from_;
  // Replay.
  std::vector<Event> events_;
  size_t next_ = 0;
  int drag_step_ = -1, wait_ = 0;
  std::string pending_screenshot_;
  int failures_ = 0;
  // Compare.
  std::map<std::string, Image> compare_images_;
  std::string compare_;
  float wipe_ = 0.5f;
  double compare_rel_ = -1;
  char snapshot_name_[64] = "A", compare_path_[512] = "";  // the panel's text fields
  // Closing.
  bool confirm_close_ = false, discard_ = false;
  std::string status_error_;
  // Stats.
  std::vector<double> stats_drag_ms_, stats_idle_ms_, stats_settle_ms_, stats_level_error_, stats_present_ms_,
      stats_refined_ms_, stats_refined_frames_;
  int refine_frames_ = 0;              // frames rendered since the last drag ended
  bool refining_ = false;              // the frame shown is a progressive refine's, passes to come
  bool level_error_pending_ = false;   // --stats: drag_last_ waits for the refined frame
  std::optional<Clock::time_point> last_present_;
  std::vector<std::string> listed_;  // the lights the panel listed in the last frame
  std::optional<Clock::time_point> settle_from_, refined_from_;
};

}  // namespace

int run_view(const Scene& scene, const Transfer& transfer, Session& session, const ViewOptions& options) {
  Viewer viewer(scene, transfer, session, options);
  return viewer.run();
}

}  // namespace relight::ui
